"""Canonical CDR bytes of a serialized ROS 2 message: padding zeroed, no trailing bytes.

``rclpy.serialization.serialize_message`` returns the middleware's buffer as is: alignment
gaps and the tail of the buffer (rounded up to 8 bytes) hold whatever the allocator left
there. Two serializations of one message can therefore differ, and a tail of 4 or more bytes
makes strict readers (``rosbags``) reject the message as a size mismatch. :func:`canonical`
walks the message layout (from the Python class's ``SLOT_TYPES``, i.e. the .msg definition),
zeroes every alignment gap and cuts the buffer where the last field ends. The result decodes
to the same message in every reader and is byte-for-byte reproducible.

Plain CDR (XCDR1) rules, little- or big-endian: primitives aligned to their size (8 at most),
relative to the end of the 4-byte encapsulation header; strings and sequences are a uint32
length then the elements (strings NUL-terminated, length including the NUL).
"""

from __future__ import annotations

import struct
from functools import cache

from rclpy.serialization import serialize_message
from rosidl_parser import definition as d

from .errors import RosToolsError
from .msgtypes import message_class

_SIZES = {
    "boolean": 1, "octet": 1, "char": 1, "uint8": 1, "int8": 1, "int16": 2, "uint16": 2,
    "int32": 4, "uint32": 4, "int64": 8, "uint64": 8, "float": 4, "double": 8,
    "long double": 16, "wchar": 2,
}


class CdrLayoutError(RosToolsError, ValueError):
    """Serialized bytes do not fit the layout of the message type."""


# A message class's layout, compiled once into a flat tuple of operations (walking the rosidl
# definitions per message cost ~150 us for a JointTrajectory and ~3 ms for a MarkerArray).
# A nested message whose leaves all share one alignment (Point, Quaternion, Pose, ColorRGBA,
# Time, ...) has no gaps of its own: it is one fixed block, so a sequence of them is one skip.
_BASIC, _STRING, _NESTED, _SEQ_BASIC, _SEQ_STRING, _SEQ_NESTED, _FIXED, _SEQ_FIXED = range(8)


@cache
def _layout(msg_class) -> tuple[tuple, tuple[int, int] | None]:
    """``(plan, block)``: the operations per field of ``msg_class`` (opcodes above) and, when
    the whole message is one gapless block, its ``(alignment, size)``."""
    ops = []
    aligns: set[int] = set()
    size, fixed = 0, True
    for t in msg_class.SLOT_TYPES:
        if isinstance(t, d.Array):
            value, count, seq = t.value_type, t.size, False
        elif isinstance(t, d.AbstractSequence):
            value, count, seq = t.value_type, 0, True
        else:
            value, count, seq = t, 1, False
        if isinstance(value, d.BasicType):
            n = _SIZES[value.typename]
            ops.append((_SEQ_BASIC, min(n, 8), n) if seq else (_BASIC, min(n, 8), n * count))
            aligns.add(min(n, 8))
            size += n * count
            fixed = fixed and not seq
        elif isinstance(value, (d.AbstractString, d.AbstractWString)):
            width = 1 if isinstance(value, d.AbstractString) else 2
            ops.append((_SEQ_STRING, width) if seq else (_STRING, width, count))
            fixed = False
        elif isinstance(value, d.NamespacedType):
            nested = message_class("/".join((*value.namespaces, value.name)))
            block = _layout(nested)[1]
            if block is not None:
                ops.append((_SEQ_FIXED, block[0], block[1]) if seq
                           else (_FIXED, block[0], block[1] * count))
                aligns.add(block[0])
                size += block[1] * count
                fixed = fixed and not seq
            else:
                ops.append((_SEQ_NESTED, nested) if seq else (_NESTED, nested, count))
                fixed = False
        else:
            raise CdrLayoutError(f"unsupported field type {type(value).__name__}")
    if not ops:  # rosidl gives an empty message one uint8 (structure_needs_at_least_one_member)
        ops.append((_BASIC, 1, 1))
        aligns, size = {1}, 1
    block = (aligns.pop(), size) if fixed and len(aligns) == 1 else None
    return tuple(ops), block


def _align(buf: bytearray, pos: int, n: int, end: int) -> int:
    """``pos`` moved to the next multiple of ``n`` after the header, the gap zeroed."""
    to = pos + (-(pos - 4)) % n
    if to > end:
        raise CdrLayoutError("truncated message")
    if to != pos:
        buf[pos:to] = bytes(to - pos)
    return to


def _length(buf: bytearray, pos: int, end: int, u32: struct.Struct) -> tuple[int, int]:
    """A sequence or string length at ``pos`` (aligned to 4) and the position after it."""
    pos = _align(buf, pos, 4, end)
    if pos + 4 > end:
        raise CdrLayoutError("truncated message")
    return u32.unpack_from(buf, pos)[0], pos + 4


def _walk(buf: bytearray, pos: int, msg_class, u32: struct.Struct) -> int:
    """Zero the alignment gaps of one ``msg_class`` starting at ``pos``; returns its end.

    Alignment is relative to the end of the 4-byte encapsulation header."""
    end = len(buf)
    for op in _layout(msg_class)[0]:
        kind = op[0]
        if kind == _BASIC or kind == _FIXED:
            if op[2]:
                pos = _align(buf, pos, op[1], end) + op[2]
        elif kind == _SEQ_BASIC or kind == _SEQ_FIXED:
            n, pos = _length(buf, pos, end, u32)
            if n:
                pos = _align(buf, pos, op[1], end) + op[2] * n
        elif kind == _STRING or kind == _SEQ_STRING:
            if kind == _STRING:
                n = op[2]
            else:
                n, pos = _length(buf, pos, end, u32)
            for _ in range(n):
                chars, pos = _length(buf, pos, end, u32)
                pos += op[1] * chars
        else:
            if kind == _NESTED:
                n = op[2]
            else:
                n, pos = _length(buf, pos, end, u32)
            for _ in range(n):
                pos = _walk(buf, pos, op[1], u32)
        if pos > end:
            raise CdrLayoutError("truncated message")
    return pos


_U32 = {0: struct.Struct(">I"), 1: struct.Struct("<I")}


def canonical(data: bytes, msg_class) -> bytes:
    """``data`` (serialized ``msg_class``) with zeroed padding and no bytes after the last field.

    Raises CdrLayoutError if the bytes do not hold such a message."""
    if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
        raise CdrLayoutError("not plain CDR (bad encapsulation header)")
    buf = bytearray(data)
    return bytes(buf[:_walk(buf, 4, msg_class, _U32[data[1]])])


def serialize(msg) -> bytes:
    """Canonical serialized bytes of a message object (see the module docstring)."""
    return canonical(serialize_message(msg), type(msg))
