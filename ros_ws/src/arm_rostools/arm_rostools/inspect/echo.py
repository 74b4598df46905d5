"""What ``topic echo`` prints: a message as ros2's YAML, and selecting a field of it.

The YAML is ``rosidl_runtime_py.message_to_yaml``'s (rosidl_runtime_py is not in the wheels):
fields in .msg order, block style, sequences and strings longer than ``truncate_length`` cut
with ``...``. The deliberate differences from ros2cli are listed in
``docs/rostools/inspect.md``.
"""

from __future__ import annotations

import array
import sys
from collections import OrderedDict
from typing import Any

import yaml

from ..errors import InspectError

DEFAULT_TRUNCATE_LENGTH = 128


class _EchoDumper(yaml.Dumper):
    """yaml.Dumper that writes OrderedDicts as plain mappings in insertion order."""


def _represent_ordereddict(dumper, data):
    items = [(dumper.represent_data(k), dumper.represent_data(v)) for k, v in data.items()]
    return yaml.nodes.MappingNode("tag:yaml.org,2002:map", items)


_EchoDumper.add_representer(OrderedDict, _represent_ordereddict)


def _is_message(value: Any) -> bool:
    return hasattr(value, "__slots__") and hasattr(value, "get_fields_and_field_types")


def message_to_ordereddict(msg: Any, *, truncate_length: int | None = None,
                           no_arr: bool = False, no_str: bool = False) -> OrderedDict:
    """The message's fields in .msg order, sequences as lists (truncated as ros2 does)."""
    d = OrderedDict()
    for slot, field_type in zip(msg.__slots__, msg.SLOT_TYPES):
        d[slot[1:]] = _convert_value(getattr(msg, slot, None), field_type=field_type,
                                     truncate_length=truncate_length, no_arr=no_arr,
                                     no_str=no_str)
    return d


def _convert_value(value: Any, *, field_type: Any = None, truncate_length: int | None = None,
                   no_arr: bool = False, no_str: bool = False) -> Any:
    import numpy

    kw = dict(truncate_length=truncate_length, no_arr=no_arr, no_str=no_str)
    if isinstance(value, bytes):
        if truncate_length is not None and len(value) > truncate_length:
            return "".join(chr(c) for c in value[:truncate_length]) + "..."
        return "".join(chr(c) for c in value)
    if isinstance(value, str):
        if no_str:
            return f"<string length: <{len(value)}>>"
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + "..."
        return value
    if isinstance(value, (list, tuple, array.array, numpy.ndarray)):
        typename = tuple if isinstance(value, tuple) else list
        if no_arr and field_type is not None:
            return f"<sequence type: {_type_name(field_type)}, length: {len(value)}>"
        if truncate_length is not None and len(value) > truncate_length:
            return typename([_convert_value(v, **kw) for v in value[:truncate_length]]
                            + ["..."])
        return typename([_convert_value(v, **kw) for v in value])
    if isinstance(value, dict):
        return {_convert_value(k): _convert_value(v, **kw) for k, v in value.items()}
    if isinstance(value, numpy.number):
        return value.item()
    if isinstance(value, numpy.bool_):
        return bool(value)
    if isinstance(value, (bool, int, float)) or value is None:
        return value
    return message_to_ordereddict(value, **kw)


def _type_name(field_type: Any) -> str:
    inner = getattr(field_type, "value_type", field_type)
    return getattr(inner, "typename", None) or "/".join(getattr(inner, "namespaced_name",
                                                                lambda: [str(inner)])())


def message_to_yaml(msg: Any, *, truncate_length: int | None = None, no_arr: bool = False,
                    no_str: bool = False) -> str:
    """YAML of a message, as ``rosidl_runtime_py.message_to_yaml`` (block style)."""
    return yaml.dump(message_to_ordereddict(msg, truncate_length=truncate_length,
                                            no_arr=no_arr, no_str=no_str),
                     Dumper=_EchoDumper, allow_unicode=True, width=sys.maxsize,
                     default_flow_style=False)


def format_echo(value: Any, *, truncate_length: int | None = DEFAULT_TRUNCATE_LENGTH,
                no_arr: bool = False, no_str: bool = False) -> str:
    """What ``topic echo`` prints for one message (or selected field), ending with
    ``---\\n``."""
    if _is_message(value):
        return message_to_yaml(value, truncate_length=truncate_length, no_arr=no_arr,
                               no_str=no_str) + "---\n"
    converted = _convert_value(value, truncate_length=truncate_length)
    if isinstance(converted, (list, tuple)):
        return yaml.dump(list(converted), Dumper=_EchoDumper, allow_unicode=True,
                         width=sys.maxsize, default_flow_style=False) + "---\n"
    if isinstance(value, (bytes, array.array)) or type(value).__module__ == "numpy":
        value = converted
    return f"{value}\n---\n"


def parse_field(field: str | None) -> list[str] | None:
    """``"a.b.0"`` -> ``["a", "b", "0"]``; None stays None."""
    if field is None:
        return None
    parts = field.strip().split(".")
    if not field.strip() or not all(parts):
        raise InspectError(f"invalid field '{field}' (expected names separated by dots, e.g. "
                           "header.stamp.sec)")
    return parts


def select_field(msg: Any, path: list[str] | None, *, field: str | None = None) -> Any:
    """Follow ``path`` (attribute names; numeric parts index sequences) into ``msg``."""
    if not path:
        return msg
    value = msg
    for i, part in enumerate(path):
        try:
            if part.lstrip("-").isdigit() and not _is_message(value):
                value = value[int(part)]
            else:
                if not _is_message(value) or f"_{part}" not in value.__slots__:
                    raise AttributeError(part)
                value = getattr(value, part)
        except (AttributeError, IndexError, TypeError):
            where = ".".join(path[:i]) or "the message"
            what = type(value).__name__ if not _is_message(value) else \
                _msg_type_name(type(value))
            raise InspectError(f"invalid field '{field or '.'.join(path)}': {where} "
                               f"({what}) has no field or element '{part}'") from None
    return value


def _msg_type_name(cls: type) -> str:
    module = cls.__module__.split(".")
    return f"{module[0]}/msg/{cls.__name__}" if module else cls.__name__


def check_field(cls: type, path: list[str] | None, field: str) -> None:
    """Validate the attribute names of ``path`` against a default instance of ``cls``."""
    if not path:
        return
    value = cls()
    for _i, part in enumerate(path):
        if part.lstrip("-").isdigit():
            return  # an index: checked on each message (sequences are empty by default)
        select_field(value, [part], field=field)
        value = getattr(value, part)

