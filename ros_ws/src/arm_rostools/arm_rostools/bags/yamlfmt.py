"""A tiny YAML emitter that formats like yaml-cpp's ``YAML::Dump`` (what rosbag2 writes).

Only what rosbag2 metadata needs: nested maps (insertion ordered), sequences, str, int, bool,
None. Block style, two-space indent, sequences inside maps indented by two, ``""`` for empty
strings, ``~`` for null/empty maps, no trailing newline.
"""

from __future__ import annotations

import re
from typing import Any

_PLAIN = re.compile(r"^[A-Za-z0-9_/][A-Za-z0-9_/.\-+ ]*$")
_RESERVED = {"~", "null", "Null", "NULL", "true", "True", "TRUE", "false", "False", "FALSE",
             "yes", "Yes", "YES", "no", "No", "NO", "on", "On", "ON", "off", "Off", "OFF", "y",
             "Y", "n", "N"}
_NUMBER = re.compile(r"^[-+]?(\d[\d_]*(\.\d*)?|\.\d+)([eE][-+]?\d+)?$|^0x[0-9a-fA-F]+$|^0o[0-7]+$")


def scalar(value: Any) -> str:
    if value is None:
        return "~"
    if value is True:
        return "true"
    if value is False:
        return "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    text = str(value)
    if text == "":
        return '""'
    if (_PLAIN.match(text) and text == text.strip() and text not in _RESERVED
            and not _NUMBER.match(text)):
        return text
    escaped = (text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
               .replace("\t", "\\t").replace("\r", "\\r"))
    return f'"{escaped}"'


def _is_block(value: Any) -> bool:
    return isinstance(value, (dict, list)) and len(value) > 0


def _emit(value: Any, indent: int, lines: list[str]) -> None:
    pad = " " * indent
    if isinstance(value, dict):
        for key, item in value.items():
            if _is_block(item):
                lines.append(f"{pad}{scalar(key)}:")
                _emit(item, indent + 2, lines)
            else:
                lines.append(f"{pad}{scalar(key)}: {_inline(item)}")
    elif isinstance(value, list):
        for item in value:
            if _is_block(item):
                sub: list[str] = []
                _emit(item, indent + 2, sub)
                first = sub[0][indent + 2:]
                lines.append(f"{pad}- {first}")
                lines.extend(sub[1:])
            else:
                lines.append(f"{pad}- {_inline(item)}")
    else:
        lines.append(pad + _inline(value))


def _inline(value: Any) -> str:
    if isinstance(value, dict):
        return "~"  # yaml-cpp: an empty map node is null
    if isinstance(value, list):
        return "[]"
    return scalar(value)


def dump(value: Any) -> str:
    """Block YAML text of ``value`` formatted like yaml-cpp (no trailing newline)."""
    if not _is_block(value):
        return _inline(value)
    lines: list[str] = []
    _emit(value, 0, lines)
    return "\n".join(lines)
