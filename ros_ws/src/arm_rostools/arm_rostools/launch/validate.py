"""Checking a graph description: the allowed keys, names, parameter values and remappings.

Kept apart from :mod:`.graph` so the data classes stay readable and every rule of the graph
format (``docs/rostools/launch.md``) sits in one place. Every problem is a one-line
:class:`~arm_rostools.errors.GraphError` ``FILE: node 'NAME': PROBLEM``, raised before any
process starts, so a typo in a graph file never leaves half a graph running.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import GraphError
from .command import resolve_executable

if TYPE_CHECKING:
    from .graph import NodeSpec

ON_EXIT_POLICIES = ("fail", "shutdown", "ignore")
EXECUTABLE_KINDS = ("module", "function", "executable", "script")
NODE_KEYS = {"name", *EXECUTABLE_KINDS, "package", "namespace", "args", "parameters",
             "remappings", "env", "on_exit", "rename", "stop_last"}
GRAPH_KEYS = {"name", "env", "nodes"}

_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_NS_RE = re.compile(r"^(/[A-Za-z_][A-Za-z0-9_]*)+$")
_MODULE_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
_TOPIC_RE = re.compile(r"^[~/A-Za-z_{}][A-Za-z0-9_/{}~]*$")


def yaml_type(value: Any) -> str:
    """How a parsed YAML value reads in an error message (``a list``, ``int 3``, ``null``)."""
    if value is None:
        return "null"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return f"{type(value).__name__} {value!r}"


def check_env(env: Any, where: str) -> dict[str, str | None]:
    """Normalize an ``env`` mapping: values become strings (YAML ``true`` -> ``"true"``),
    ``None`` stays (it removes the variable from the node's environment)."""
    if env is None:
        return {}
    if not isinstance(env, Mapping):
        raise GraphError(f"{where} must be a mapping of variable names to values")
    out: dict[str, str | None] = {}
    for key, value in env.items():
        if not isinstance(key, str) or not key or "=" in key:
            raise GraphError(f"{where}: invalid variable name {key!r}")
        if value is None:
            out[key] = None
        elif isinstance(value, (str, int, float, bool)):
            out[key] = ("true" if value else "false") if isinstance(value, bool) else str(value)
        else:
            raise GraphError(f"{where}: variable '{key}' must be a scalar, got {yaml_type(value)}")
    return out


def validate_node(node: NodeSpec, src: str, base: Path) -> None:
    """Check one node and normalize it in place (absolute script path, ``/``-rooted
    namespace, string args, parameter list, remapping pairs); ``base`` resolves relative
    paths."""
    if not isinstance(node.name, str) or not _NAME_RE.match(node.name):
        raise GraphError(f"{src}: node name {node.name!r} is not a valid ROS node name "
                         "(letters, digits, underscores; not starting with a digit)")
    where = f"{src}: node '{node.name}'"
    kinds = [k for k in EXECUTABLE_KINDS if getattr(node, k) is not None]
    if not kinds:
        raise GraphError(f"{where}: nothing to run: give one of {', '.join(EXECUTABLE_KINDS)}")
    if len(kinds) > 1:
        raise GraphError(f"{where}: give only one of {', '.join(EXECUTABLE_KINDS)} "
                         f"(got {' and '.join(kinds)})")
    kind = kinds[0]
    target = getattr(node, kind)
    if kind == "script":
        if not isinstance(target, (str, os.PathLike)) or not str(target):
            raise GraphError(f"{where}: 'script' must be a file path")
        path = Path(target)
        path = path if path.is_absolute() else base / path
        if not path.is_file():
            raise GraphError(f"{where}: script '{target}' not found (looked at {path})")
        node.script = str(path.resolve())
    elif not isinstance(target, str) or not target:
        raise GraphError(f"{where}: '{kind}' must be a non-empty string")
    elif kind == "module":
        if not _MODULE_RE.match(target):
            raise GraphError(f"{where}: '{target}' is not a Python module name")
        _check_top_level(target, where)
    elif kind == "function":
        mod, sep, func = target.partition(":")
        if not sep or not _MODULE_RE.match(mod) or not _MODULE_RE.match(func):
            raise GraphError(f"{where}: function '{target}' must look like "
                             "'package.module:function'")
        _check_top_level(mod, where)
    elif kind == "executable":
        if node.package is not None and (not isinstance(node.package, str) or not node.package):
            raise GraphError(f"{where}: 'package' must be a package name")
        if resolve_executable(target, node.package) is None:
            pkg = f" of package '{node.package}'" if node.package else ""
            raise GraphError(f"{where}: executable '{target}'{pkg} not found (no console script "
                             "entry point, no file in <prefix>/lib/<package> or on PATH)")
    if node.package is not None and kind != "executable":
        raise GraphError(f"{where}: 'package' only goes with 'executable'")

    if node.namespace is not None:
        ns = node.namespace
        if not isinstance(ns, str):
            raise GraphError(f"{where}: namespace must be a string")
        ns = ns if ns.startswith("/") else "/" + ns
        ns = ns.rstrip("/") or "/"
        if ns != "/" and not _NS_RE.match(ns):
            raise GraphError(f"{where}: namespace '{node.namespace}' is not a valid ROS namespace")
        node.namespace = ns

    args = node.args
    if isinstance(args, str):
        args = shlex.split(args)
    if not isinstance(args, (list, tuple)):
        raise GraphError(f"{where}: 'args' must be a list of strings")
    out_args = []
    for a in args:
        if isinstance(a, bool) or not isinstance(a, (str, int, float)):
            raise GraphError(f"{where}: argument {a!r} must be a string or a number")
        out_args.append(str(a))
    node.args = out_args

    node.parameters = _check_parameters(node.parameters, where, base)
    node.remappings = _check_remappings(node.remappings, where)
    node.env = check_env(node.env, f"{where}: env")
    if node.on_exit not in ON_EXIT_POLICIES:
        raise GraphError(f"{where}: on_exit must be one of {', '.join(ON_EXIT_POLICIES)}, "
                         f"got {node.on_exit!r}")
    if not isinstance(node.rename, bool):
        raise GraphError(f"{where}: 'rename' must be true or false")
    if not isinstance(node.stop_last, bool):
        raise GraphError(f"{where}: 'stop_last' must be true or false")


def _check_top_level(module: str, where: str) -> None:
    top = module.split(".")[0]
    try:
        found = importlib.util.find_spec(top) is not None
    except (ImportError, ValueError):
        found = False
    if not found:
        raise GraphError(f"{where}: Python package '{top}' not found (is it installed in "
                         f"{sys.prefix}?)")


def _check_parameters(params: Any, where: str, base: Path) -> list:
    """Normalize to a list of dicts (inline) and Paths (params files)."""
    if params is None:
        return []
    items = [params] if isinstance(params, Mapping) else params
    if not isinstance(items, (list, tuple)):
        raise GraphError(f"{where}: 'parameters' must be a mapping or a list of mappings and "
                         "params-file paths")
    out: list = []
    for item in items:
        if isinstance(item, Mapping):
            out.append({str(k): _check_param_value(v, f"{where}: parameter '{k}'", str(k))
                        for k, v in item.items()})
        elif isinstance(item, (str, os.PathLike)):
            path = Path(item)
            path = path if path.is_absolute() else base / path
            if not path.is_file():
                raise GraphError(f"{where}: params file '{item}' not found (looked at {path})")
            out.append(path)
        else:
            raise GraphError(f"{where}: 'parameters' entries must be mappings or file paths, "
                             f"got {yaml_type(item)}")
    return out


def _check_param_value(value: Any, where: str, name: str) -> Any:
    if not name or not all(_NAME_RE.match(part) for part in name.split(".")):
        raise GraphError(f"{where}: invalid parameter name")
    if isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, Mapping):  # nested parameter names a.b
        return {str(k): _check_param_value(v, f"{where}.{k}", str(k)) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        if not value:
            raise GraphError(f"{where}: an empty list has no ROS parameter type")
        kinds = {bool if isinstance(v, bool) else type(v) for v in value}
        if kinds <= {int, float} and float in kinds:
            return [float(v) for v in value]
        if len(kinds) == 1 and kinds <= {bool, int, float, str}:
            return list(value)
        raise GraphError(f"{where}: a list parameter needs elements of one type "
                         "(bool, integer, double or string)")
    raise GraphError(f"{where}: unsupported value {yaml_type(value)}")


def _check_remappings(remaps: Any, where: str) -> list[tuple[str, str]]:
    if remaps is None:
        return []
    if isinstance(remaps, Mapping):
        pairs = list(remaps.items())
    elif isinstance(remaps, (list, tuple)):
        pairs = []
        for item in remaps:
            if isinstance(item, str) and ":=" in item:
                pairs.append(tuple(item.split(":=", 1)))
            elif isinstance(item, (list, tuple)) and len(item) == 2:
                pairs.append(tuple(item))
            else:
                raise GraphError(f"{where}: remapping {item!r} must be 'from:=to' or [from, to]")
    else:
        raise GraphError(f"{where}: 'remappings' must be a mapping {{from: to}} or a list")
    out = []
    for src, dst in pairs:
        for name in (src, dst):
            if not isinstance(name, str) or not _TOPIC_RE.match(name):
                raise GraphError(f"{where}: invalid name {name!r} in remapping {src}:={dst}")
        out.append((src, dst))
    return out

