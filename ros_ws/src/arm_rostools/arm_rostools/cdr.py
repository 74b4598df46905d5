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

from rosidl_parser import definition as d
from rclpy.serialization import serialize_message

from .errors import RosToolsError
from .msgtypes import message_class

_SIZES = {
    "boolean": 1, "octet": 1, "char": 1, "uint8": 1, "int8": 1, "int16": 2, "uint16": 2,
    "int32": 4, "uint32": 4, "int64": 8, "uint64": 8, "float": 4, "double": 8,
    "long double": 16, "wchar": 2,
}


class CdrLayoutError(RosToolsError, ValueError):
    """Serialized bytes do not fit the layout of the message type."""


class _Walker:
    def __init__(self, data: bytes) -> None:
        if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
            raise CdrLayoutError("not plain CDR (bad encapsulation header)")
        self.buf = bytearray(data)
        self.fmt_u32 = "<I" if data[1] == 1 else ">I"
        self.pos = 4

    def align(self, n: int) -> None:
        end = self.pos + (-(self.pos - 4)) % n
        if end > len(self.buf):
            raise CdrLayoutError("truncated message")
        self.buf[self.pos:end] = bytes(end - self.pos)
        self.pos = end

    def skip(self, n: int) -> None:
        self.pos += n
        if self.pos > len(self.buf):
            raise CdrLayoutError("truncated message")

    def u32(self) -> int:
        self.align(4)
        self.skip(4)
        return struct.unpack_from(self.fmt_u32, self.buf, self.pos - 4)[0]

    def basic(self, typename: str, count: int = 1) -> None:
        size = _SIZES[typename]
        if count:
            self.align(min(size, 8))
            self.skip(size * count)

    def element(self, t, count: int = 1) -> None:
        if isinstance(t, d.BasicType):
            self.basic(t.typename, count)
        elif isinstance(t, (d.AbstractString, d.AbstractWString)):
            width = 1 if isinstance(t, d.AbstractString) else 2
            for _ in range(count):
                self.skip(width * self.u32())
        elif isinstance(t, d.NamespacedType):
            cls = message_class("/".join((*t.namespaces, t.name)))
            for _ in range(count):
                self.message(cls)
        else:
            raise CdrLayoutError(f"unsupported field type {type(t).__name__}")

    def field(self, t) -> None:
        if isinstance(t, d.Array):
            self.element(t.value_type, t.size)
        elif isinstance(t, d.AbstractSequence):
            self.element(t.value_type, self.u32())
        else:
            self.element(t)

    def message(self, cls) -> None:
        for t in cls.SLOT_TYPES:
            self.field(t)


def canonical(data: bytes, msg_class) -> bytes:
    """``data`` (serialized ``msg_class``) with zeroed padding and no bytes after the last field.

    Raises CdrLayoutError if the bytes do not hold such a message."""
    w = _Walker(bytes(data))
    w.message(msg_class)
    return bytes(w.buf[:w.pos])


def serialize(msg) -> bytes:
    """Canonical serialized bytes of a message object (see the module docstring)."""
    return canonical(serialize_message(msg), type(msg))
