"""Message definitions (MCAP schemas) and type hashes, built the way rosbag2 builds them.

``message_definition("trajectory_msgs/msg/JointTrajectory")`` returns the ``ros2msg`` text that
rosbag2_storage_mcap's MessageDefinitionCache produces: the type's .msg file verbatim, then each
dependency once, depth-first in sorted order, each after a separator line of 80 ``=`` and
``MSG: pkg/Type``. Definitions are read from ``<prefix>/share/<pkg>/msg/<Type>.msg`` for each
prefix of ``AMENT_PREFIX_PATH`` and the running interpreter's ``sys.prefix`` (the PyPI ROS
wheels install the interface files there). If no .msg exists, the .idl files are used
(encoding ``ros2idl``), as rosbag2 does.
"""

from __future__ import annotations

import functools
import json
import os
import re
import sys
from pathlib import Path

SEPARATOR = "=" * 80
_TYPENAME = re.compile(r"^([a-zA-Z][a-zA-Z0-9_]*)/((?:msg|srv)/)?([a-zA-Z][a-zA-Z0-9_]*)$")
_MSG_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_IDL_INCLUDE = re.compile(r"(?:^|\n)#include\s+(?:\"|<)([a-zA-Z0-9_/]+)\.idl(?:\"|>)")
_PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
               "int32", "uint32", "int64", "uint64", "string"}
_MAX_DEPTH = 50


class DefinitionNotFound(LookupError):
    """No interface file for a type name under any share directory."""


def share_dirs() -> list[Path]:
    """Candidate ``share`` directories, in ament's order, then the interpreter's prefix."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    out: list[Path] = []
    for prefix in prefixes:
        share = Path(prefix) / "share"
        if share not in out:
            out.append(share)
    return out


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` -> (pkg, "msg", Type); ValueError if not a type name."""
    match = _TYPENAME.match(type_name)
    if not match:
        raise ValueError(f"not a ROS type name: '{type_name}' (expected pkg/msg/Type)")
    return match[1], (match[2] or "msg/").rstrip("/"), match[3]


@functools.cache
def _read_interface(type_name: str, extension: str) -> tuple[str, str]:
    package, namespace, name = split_type_name(type_name)
    for share in share_dirs():
        candidate = share / package / namespace / f"{name}{extension}"
        if candidate.is_file():
            return candidate.read_bytes().decode("utf-8"), package
    raise DefinitionNotFound(type_name)


def _dependencies(text: str, package: str, fmt: str) -> list[str]:
    deps: set[str] = set()
    if fmt == "msg":
        for match in _MSG_FIELD_TYPE.finditer(text):
            field_type = match[1]
            if field_type in _PRIMITIVES:
                continue
            deps.add(field_type if "/" in field_type else f"{package}/{field_type}")
    else:
        deps.update(m[1] for m in _IDL_INCLUDE.finditer(text))
    return sorted(deps)  # std::set<std::string> iteration order


def msg_dependencies(text: str, package: str) -> list[str]:
    """Types (``pkg/Type``) a .msg or .srv text refers to, in rosbag2's order."""
    return _dependencies(text, package, "msg")


def _full_text(root: str, fmt: str) -> str:
    seen: set[str] = set()
    extension = ".msg" if fmt == "msg" else ".idl"
    tag = "MSG: " if fmt == "msg" else "IDL: "

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise RecursionError(f"max recursion depth resolving definition of {root}")
        text, package = _read_interface(name, extension)
        result = text
        for dep in _dependencies(text, package, fmt):
            if dep not in seen:
                seen.add(dep)
                result += "\n" + SEPARATOR + "\n" + tag + dep + "\n" + append(dep, depth - 1)
        return result

    if fmt == "msg":
        return append(root, _MAX_DEPTH)
    return SEPARATOR + "\n" + tag + root + "\n" + append(root, _MAX_DEPTH)


@functools.cache
def message_definition(type_name: str) -> tuple[str, str]:
    """(schema encoding, schema text) for ``type_name``: ("ros2msg", text), or ("ros2idl",
    text) when no .msg file exists. Raises :class:`DefinitionNotFound` when neither exists."""
    split_type_name(type_name)
    try:
        return "ros2msg", _full_text(type_name, "msg")
    except DefinitionNotFound:
        pass
    return "ros2idl", _full_text(type_name, "idl")


@functools.cache
def type_hash(type_name: str) -> str:
    """``RIHS01_<sha256>`` of the type from its generated type-description JSON, or ""."""
    try:
        package, namespace, name = split_type_name(type_name)
    except ValueError:
        return ""
    full = f"{package}/{namespace}/{name}"
    for share in share_dirs():
        candidate = share / package / namespace / f"{name}.json"
        if candidate.is_file():
            try:
                data = json.loads(candidate.read_text("utf-8"))
            except (OSError, ValueError):
                continue
            for item in data.get("type_hashes", []):
                if item.get("type_name") == full:
                    return str(item.get("hash_string", ""))
    return ""
