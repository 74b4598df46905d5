"""Canonical CDR of the pipeline's own per-sample messages, written and read directly.

The per-sample messages have fixed, simple layouts (a Header, string sequences, float64
sequences, a Duration). Building rclpy message objects, serializing them and canonicalising
the buffer (:func:`arm_rostools.cdr.serialize`) cost ~60-100 us per message, more than the
compiled IK sample itself; writing the same bytes with ``struct`` costs a few microseconds.
The bytes are identical (tests/test_codecs_wire.py checks them against ``cdr.serialize`` of the
message objects): little-endian plain CDR, padding zeroed, nothing after the last field.

:class:`Reader` parses only that canonical form of our own layouts and raises
:class:`WireFormatError` on anything else, so a codec can fall back to the full rclpy path
(which accepts every valid encoding and words the errors).
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from ..stamps import NS_PER_S, split_ns

#: Encapsulation header of little-endian plain CDR.
CDR_LE = b"\x00\x01\x00\x00"
_U32 = struct.Struct("<I")
_I32 = struct.Struct("<i")
_TIME = struct.Struct("<iI")
_ZEROS = bytes(8)


class WireFormatError(ValueError):
    """The bytes are not the canonical little-endian CDR of the expected layout."""


class Writer:
    """Appends CDR fields to a buffer; alignment is relative to the end of the 4-byte header."""

    __slots__ = ("buf",)

    def __init__(self, prefix: bytes = CDR_LE) -> None:
        self.buf = bytearray(prefix)

    @classmethod
    def stamped(cls, stamp_ns: int, frame_id: str, names: Sequence[str]) -> Writer:
        """A writer past a Header and a string sequence (a message's ``names``), the part
        after the stamp taken from a per-topic cache (:func:`_names_block`)."""
        return cls(CDR_LE + _TIME.pack(*split_ns(stamp_ns)) + _names_block(frame_id, tuple(names)))

    def _align(self, n: int) -> None:
        pad = -(len(self.buf) - 4) % n
        if pad:
            self.buf += _ZEROS[:pad]

    def u32(self, value: int) -> None:
        self._align(4)
        self.buf += _U32.pack(value)

    def time(self, stamp_ns: int) -> None:
        """builtin_interfaces/Time (or Duration): int32 sec, uint32 nanosec."""
        self._align(4)
        self.buf += _TIME.pack(*split_ns(stamp_ns))

    def string(self, text: str) -> None:
        data = text.encode("utf-8")
        self.u32(len(data) + 1)
        self.buf += data
        self.buf += b"\x00"

    def strings(self, items: Sequence[str]) -> None:
        self.u32(len(items))
        for item in items:
            self.string(item)

    def header(self, stamp_ns: int, frame_id: str) -> None:
        self.time(stamp_ns)
        self.string(frame_id)

    def i32(self, value: int) -> None:
        self._align(4)
        self.buf += _I32.pack(value)

    def u8(self, value: int) -> None:
        self.buf += bytes((value,))

    def block(self, values, dtype: str) -> None:
        """Fixed-size fields of one primitive type in a row (a Point, a Pose, a ColorRGBA):
        aligned once to the element size, no gaps between them."""
        arr = np.ascontiguousarray(values, dtype=dtype)
        self._align(arr.itemsize)
        self.buf += arr.tobytes()

    def sequence(self, values, dtype: str) -> None:
        """A sequence of one primitive type (``values`` (n,), e.g. float64 ``"<f8"``) or of
        fixed blocks of it ((n, k): Points, ColorRGBAs): the count, then the elements,
        aligned once to the element size (not at all when there are none)."""
        arr = np.ascontiguousarray(values, dtype=dtype)
        self.u32(arr.shape[0])
        if arr.shape[0]:
            self._align(arr.itemsize)
            self.buf += arr.tobytes()

    def bytes(self) -> bytes:
        return bytes(self.buf)


class Reader:
    """Reads the fields :class:`Writer` writes, checking the canonical form as it goes."""

    __slots__ = ("data", "pos")

    def __init__(self, data: bytes) -> None:
        self.data = memoryview(data)
        if bytes(self.data[:4]) != CDR_LE:
            raise WireFormatError("not little-endian plain CDR")
        self.pos = 4

    def _align(self, n: int) -> None:
        pad = -(self.pos - 4) % n
        if pad:
            if bytes(self.data[self.pos:self.pos + pad]) != _ZEROS[:pad]:
                raise WireFormatError("non-zero padding")
            self.pos += pad

    def _take(self, n: int) -> memoryview:
        end = self.pos + n
        if end > len(self.data):
            raise WireFormatError("truncated")
        out = self.data[self.pos:end]
        self.pos = end
        return out

    def u32(self) -> int:
        self._align(4)
        return _U32.unpack(self._take(4))[0]

    def time(self) -> int:
        """A Time/Duration as integer nanoseconds."""
        self._align(4)
        sec, nanosec = _TIME.unpack(self._take(8))
        if nanosec >= NS_PER_S:
            raise WireFormatError("nanosec out of range")
        return sec * NS_PER_S + nanosec

    def string(self) -> str:
        n = self.u32()
        raw = self._take(n)
        if n == 0 or raw[n - 1] != 0:
            raise WireFormatError("string without its terminating NUL")
        return bytes(raw[:n - 1]).decode("utf-8")

    def strings(self) -> list[str]:
        return [self.string() for _ in range(self.u32())]

    def doubles(self) -> np.ndarray:
        n = self.u32()
        if n == 0:
            return np.zeros(0)
        self._align(8)
        return np.frombuffer(self._take(8 * n), dtype="<f8").astype(np.float64)

    def header(self) -> tuple[int, str]:
        return self.time(), self.string()

    def end(self) -> None:
        """The canonical form ends exactly after the last field."""
        if self.pos != len(self.data):
            raise WireFormatError(f"{len(self.data) - self.pos} bytes after the last field")


def header_stamp(data: bytes) -> int | None:
    """The header stamp [ns] of a message that starts with a std_msgs/Header, read without
    parsing the rest (None if the bytes are not little-endian plain CDR or are too short);
    nothing else of the message is checked."""
    if len(data) < 12 or data[:4] != CDR_LE:
        return None
    sec, nanosec = _TIME.unpack_from(data, 4)
    if nanosec >= NS_PER_S:
        return None
    return sec * NS_PER_S + nanosec


@lru_cache(maxsize=64)
def _names_block(frame_id: str, names: tuple[str, ...]) -> bytes:
    """The bytes after the stamp up to the end of the name sequence: a Header's frame_id and
    a string sequence. Their alignment depends only on what precedes them, a fixed 8-byte
    stamp, so they are the same for every message of one topic."""
    w = Writer()
    w.time(0)
    w.string(frame_id)
    w.strings(names)
    return bytes(w.buf[12:])


@lru_cache(maxsize=64)
def _trajectory_layout(frame_id: str, names: tuple[str, ...]) -> TrajectoryLayout:
    return TrajectoryLayout(frame_id, names)


def joint_trajectory(stamp_ns: int, frame_id: str, names: Sequence[str], positions,
                     velocities, accelerations, effort=(), time_from_start_ns: int = 0) -> bytes:
    """trajectory_msgs/JointTrajectory with one point (the pipeline's layout, one value per
    name, no effort, zero time_from_start, from a template; anything else field by field)."""
    n = len(names)
    if (n and not len(effort) and not time_from_start_ns  # the layout aligns its sequences
            and len(positions) == len(velocities) == len(accelerations) == n):
        return _trajectory_layout(frame_id, tuple(names)).encode(stamp_ns, positions,
                                                                velocities, accelerations)
    w = Writer.stamped(stamp_ns, frame_id, names)
    w.u32(1)  # one point
    for values in (positions, velocities, accelerations, effort):
        w.sequence(values, "<f8")
    w.time(time_from_start_ns)
    return w.bytes()


def read_joint_trajectory(data: bytes):
    """(stamp_ns, frame_id, names, positions, velocities, accelerations, effort,
    time_from_start_ns) of a one-point JointTrajectory in canonical form."""
    r = Reader(data)
    stamp_ns, frame_id = r.header()
    names = r.strings()
    if r.u32() != 1:
        raise WireFormatError("not exactly one trajectory point")
    positions, velocities, accelerations, effort = r.doubles(), r.doubles(), r.doubles(), \
        r.doubles()
    start = r.time()
    r.end()
    return stamp_ns, frame_id, names, positions, velocities, accelerations, effort, start


class _Template:
    """A canonical message whose every byte but the stamp and its float64 value spans is
    fixed (a topic's names and value counts do not change): written into a copy of the
    template, read by comparing the fixed bytes and slicing the values."""

    def __init__(self, writer: Writer, spans: list[tuple[int, int]]) -> None:
        template = writer.bytes()
        #: (offset, count) of each float64 value sequence's elements.
        self.spans = spans
        self.size = len(template)
        edges = [12, *[e for o, n in spans for e in (o, o + 8 * n)], len(template)]
        self._fixed = [(a, b, template[a:b]) for a, b in zip(edges[::2], edges[1::2])]
        self._prefix = template[:4]
        self._template = template

    def _encode(self, stamp_ns: int, arrays) -> bytes:
        buf = bytearray(self._template)
        _TIME.pack_into(buf, 4, *split_ns(stamp_ns))
        for (offset, n), values in zip(self.spans, arrays):
            if n:
                data = np.ascontiguousarray(values, dtype="<f8")
                if data.shape != (n,):
                    raise WireFormatError(f"{data.shape} values for a layout of {n}")
                buf[offset:offset + 8 * n] = data.tobytes()
        return bytes(buf)

    def _read(self, data: bytes) -> tuple[int, list[np.ndarray]] | None:
        if len(data) != self.size or data[:4] != self._prefix:
            return None
        view = memoryview(data)
        for a, b, fixed in self._fixed:
            if view[a:b] != fixed:
                return None
        stamp = header_stamp(data)
        if stamp is None:
            return None
        return stamp, [np.frombuffer(data, "<f8", n, o).astype(np.float64)
                       for o, n in self.spans]


class TrajectoryLayout(_Template):
    """The canonical one-point JointTrajectory of known ``frame_id`` and ``names`` with
    positions, velocities and accelerations of one value per name, no effort and a zero
    ``time_from_start``: every byte but the stamp and the values is fixed, so a message is
    read by comparing those bytes and slicing the values (about 3 us instead of 40).

    :meth:`read` returns None for anything else; the caller then takes the general path.
    """

    def __init__(self, frame_id: str, names: Sequence[str]) -> None:
        n = len(names)
        w = Writer.stamped(0, frame_id, names)
        w.u32(1)
        spans = []
        for _ in range(3):
            w.u32(n)
            w._align(8)
            spans.append((len(w.buf), n))
            w.buf += bytes(8 * n)
        w.u32(0)  # effort
        w.time(0)  # time_from_start
        super().__init__(w, spans)

    def encode(self, stamp_ns: int, q, qd, qdd) -> bytes:
        """The message of this layout with ``stamp_ns`` and the values (n,) each: the same
        bytes as :func:`joint_trajectory`."""
        return self._encode(stamp_ns, (q, qd, qdd))

    def read(self, data: bytes) -> tuple[int, np.ndarray, np.ndarray, np.ndarray] | None:
        """(stamp_ns, positions, velocities, accelerations) of ``data``, or None if it does
        not have this layout."""
        found = self._read(data)
        return None if found is None else (found[0], *found[1])


class JointStateLayout(_Template):
    """The canonical sensor_msgs/JointState of known ``frame_id`` and ``names`` with
    ``lengths`` = (n position, n velocity, n effort) values: every byte but the stamp and the
    values is fixed, so :meth:`read` compares those bytes and slices the values (a few us
    instead of rclpy's ~60), returning None for anything else (then take the general path)."""

    def __init__(self, frame_id: str, names: Sequence[str], lengths: tuple[int, int, int]
                 ) -> None:
        w = Writer.stamped(0, frame_id, names)
        spans = []
        for n in lengths:
            w.u32(n)
            if n:
                w._align(8)
            spans.append((len(w.buf), n))
            w.buf += bytes(8 * n)
        super().__init__(w, spans)

    def encode(self, stamp_ns: int, position=(), velocity=(), effort=()) -> bytes:
        """The message of this layout: the same bytes as :func:`joint_state`."""
        return self._encode(stamp_ns, (position, velocity, effort))

    def read(self, data: bytes) -> tuple[int, list[np.ndarray]] | None:
        """(stamp_ns, [position, velocity, effort]) of ``data``, or None if it does not have
        this layout."""
        return self._read(data)


@lru_cache(maxsize=64)
def _state_layout(frame_id: str, names: tuple[str, ...], lengths: tuple[int, int, int]
                  ) -> JointStateLayout:
    return JointStateLayout(frame_id, names, lengths)


def joint_state(stamp_ns: int, frame_id: str, names: Sequence[str], position, velocity=(),
                effort=()) -> bytes:
    """sensor_msgs/JointState, from a template per topic layout (names and value counts):
    a few microseconds instead of a field-by-field write."""
    layout = _state_layout(frame_id, tuple(names), (len(position), len(velocity), len(effort)))
    return layout.encode(stamp_ns, position, velocity, effort)
