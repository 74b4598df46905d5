"""Messages from what a user types: YAML values into a message or service request, as
``ros2 topic pub`` and ``ros2 service call`` fill them (``rosidl_runtime_py.set_message_fields``,
which is not in the wheels), and the interface type names they take.

``header: auto`` (a ``std_msgs/Header``) and ``stamp: now`` (a ``builtin_interfaces/Time``)
are filled with the current time at each publish, as ``ros2 topic pub`` does.
"""

from __future__ import annotations

import array
from collections.abc import Callable
from typing import Any

import yaml

from ..errors import InspectError, MessageTypeError
from ..msgtypes import message_class, split_type_name


def parse_values(text: str) -> dict:
    """The mapping of a YAML text of field values (``"{data: hi}"``, ``"data: hi"``)."""
    try:
        values = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        reason = " ".join(str(exc).split())
        raise InspectError(f"the values are not valid YAML: {reason}") from None
    if not isinstance(values, dict):
        raise InspectError(f"the values need to be a dictionary in YAML format (e.g. "
                           f"'{{data: 1}}'), got {text!r}")
    return values


def interface_class(type_name: str, kind: str) -> type:
    """The class of a message (``kind`` "msg") or service ("srv") type name; ``pkg/Name`` is
    read as ``pkg/<kind>/Name``, as ros2 does. :class:`InspectError` if unknown."""
    parts = str(type_name).split("/")
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    try:
        package, found, name = split_type_name("/".join(parts))
        cls = message_class(f"{package}/{found}/{name}")
    except MessageTypeError as exc:
        raise InspectError(f"unknown {_noun(kind)} type '{type_name}': {exc}") from None
    is_service = hasattr(cls, "Request") and hasattr(cls, "Response")
    if found != kind or is_service != (kind == "srv"):
        raise InspectError(f"'{type_name}' is not a {_noun(kind)} type (expected "
                           f"pkg/{kind}/Name)")
    return cls


def _noun(kind: str) -> str:
    return "service" if kind == "srv" else "message"


def fill_message(msg: Any, values: dict, *, expand_header_auto: bool = False,
                 expand_time_now: bool = False) -> list[Callable[[Any], None]]:
    """Set the fields of ``msg`` from ``values`` (nested mappings for nested messages, lists
    for sequences); return the setters of the ``auto``/``now`` stamps (each takes a
    ``builtin_interfaces/Time``). :class:`InspectError` naming the field on a bad value."""
    stamps: list[Callable[[Any], None]] = []
    try:
        _fill(msg, values, stamps, expand_header_auto, expand_time_now)
    except (AttributeError, TypeError, ValueError, AssertionError, OverflowError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise InspectError(f"failed to populate field: {reason}") from None
    return stamps


def _qualified(cls: type) -> str:
    return f"{cls.__module__}.{cls.__name__}"


def _fill(msg: Any, values: Any, stamps: list, header_auto: bool, time_now: bool) -> None:
    import numpy

    if not isinstance(values, dict):
        raise TypeError(f"value '{values}' is expected to be a dictionary but is a "
                        f"{type(values).__name__}")
    slot_types = dict(zip((s[1:] for s in msg.__slots__), msg.SLOT_TYPES))
    for name, given in values.items():
        if name not in slot_types:
            raise AttributeError(f"'{type(msg).__name__}' has no field '{name}'")
        current = getattr(msg, name)
        kind = type(current)
        if kind is array.array:
            value = array.array(current.typecode, given)
        elif kind is numpy.ndarray:
            value = numpy.array(given, dtype=current.dtype)
        elif type(given) is kind:
            value = given
        elif _qualified(kind) == "std_msgs.msg._header.Header" and given == "auto" \
                and header_auto:
            stamps.append(lambda now, header=current: setattr(header, "stamp", now))
            continue
        elif _qualified(kind) == "builtin_interfaces.msg._time.Time" and given == "now" \
                and time_now:
            stamps.append(lambda now, owner=msg, field=name: setattr(owner, field, now))
            continue
        else:
            try:
                value = kind(given)
            except TypeError:  # a nested message: a mapping of its fields
                value = kind()
                _fill(value, given, stamps, header_auto, time_now)
        element = getattr(slot_types[name], "value_type", None)
        if element is not None and hasattr(element, "namespaced_name"):
            element_cls = message_class("/".join(element.namespaced_name()))
            for i, item in enumerate(value):
                sub = element_cls()
                _fill(sub, item, stamps, header_auto, time_now)
                value[i] = sub
        setattr(msg, name, value)
