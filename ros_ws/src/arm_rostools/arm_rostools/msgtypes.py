"""Message classes by type name: the one lookup every tool uses (rosidl_runtime_py is not in
the wheels).

Names are ``pkg/msg/Type`` (``pkg/Type`` is read as ``pkg/msg/Type``, as ``ros2 topic`` does),
``pkg/srv/Type_Event`` (service events, Iron and later), ``pkg/srv/Type_Request`` /
``_Response`` and ``pkg/action/...``. A class that is not installed is a
:class:`~arm_rostools.errors.MessageTypeError`; bag readers fall back to the schema embedded in
the bag for those (:mod:`arm_rostools.bags.decode`).
"""

from __future__ import annotations

import importlib
import re
import sys
from functools import cache

from .errors import MessageTypeError

_PART = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
INTERFACE_KINDS = ("msg", "srv", "action")


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``(package, kind, name)`` of ``pkg/kind/Name`` or ``pkg/Name`` (kind ``msg``)."""
    parts = str(type_name).split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or parts[1] not in INTERFACE_KINDS or not all(_PART.match(p) for p in parts):
        raise MessageTypeError(f"malformed message type '{type_name}' (expected pkg/msg/Type)")
    return parts[0], parts[1], parts[2]


def full_type_name(type_name: str) -> str:
    """``pkg/kind/Name`` of a type name (``pkg/Name`` -> ``pkg/msg/Name``)."""
    return "/".join(split_type_name(type_name))


@cache
def message_class(type_name: str) -> type:
    """The Python class of a message type name (see the module docstring)."""
    package, kind, name = split_type_name(type_name)
    try:
        return getattr(importlib.import_module(f"{package}.{kind}"), name)
    except (ImportError, AttributeError):
        raise MessageTypeError(f"message type '{type_name}' is not installed in this Python "
                               f"environment ({sys.prefix})") from None


def is_installed(type_name: str) -> bool:
    """Whether :func:`message_class` finds the type here."""
    try:
        message_class(type_name)
    except MessageTypeError:
        return False
    return True


def type_name_of(cls: type) -> str:
    """``pkg/kind/Name`` of a message class (the inverse of :func:`message_class`)."""
    package, kind = cls.__module__.split(".")[:2]
    return f"{package}/{kind}/{cls.__name__}"
