"""Graph descriptions in Python, with arguments, as ROS 2 launch files have them.

``arm launch TARGET [name:=value ...]`` takes, besides a YAML graph file, a Python launch
description: a ``.py`` file or an importable module (``pkg.launch.pipeline``) that defines
``generate_graph(**arguments) -> Graph``, the counterpart of ``generate_launch_description``.
Its keyword parameters are the launch arguments; ``name:=value`` on the command line sets one
(values arrive as text, as ROS 2 launch arguments do; the function converts them). A YAML file
takes no arguments.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ..errors import GraphError
from .graph import Graph

__all__ = ["ENTRY_POINT", "is_description", "load_description", "parse_arguments"]

#: The function a Python launch description defines.
ENTRY_POINT = "generate_graph"


def parse_arguments(items: Iterable[str]) -> dict[str, str]:
    """``["preset:=ectomorph", "tlam:=0.5"]`` → ``{"preset": "ectomorph", "tlam": "0.5"}``.

    Raises:
        GraphError: An item without ``:=``, an empty or repeated name.
    """
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition(":=")
        if not sep or not name.strip():
            raise GraphError(f"launch argument {item!r}: write NAME:=VALUE")
        name = name.strip()
        if name in out:
            raise GraphError(f"launch argument '{name}' given twice")
        out[name] = value
    return out


def is_description(target: str | os.PathLike) -> bool:
    """Whether ``target`` names a Python description (a ``.py`` file or a dotted module name)
    rather than a YAML graph file."""
    text = str(target)
    return text.endswith(".py") or (not text.endswith((".yaml", ".yml"))
                                    and not Path(text).exists() and "." in text
                                    and "/" not in text)


def _module(target: str):
    """The description's module: a ``.py`` file executed, or a dotted name imported."""
    if target.endswith(".py"):
        path = Path(target)
        if not path.is_file():
            raise GraphError(f"{target}: no such file")
        spec = importlib.util.spec_from_file_location(f"_arm_launch_{path.stem}", path)
        module = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(module)
        except Exception as exc:  # the user's file: say where, one line
            raise GraphError(f"{target}: {type(exc).__name__}: {exc}") from None
        return module
    try:
        return importlib.import_module(target)
    except ModuleNotFoundError as exc:
        raise GraphError(f"{target}: no such graph file or module ({exc})") from None


def load_description(target: str | os.PathLike, arguments: Mapping[str, str] | None = None
                     ) -> Graph:
    """The :class:`Graph` of ``target``: a YAML graph file (no ``arguments``), or a Python
    description's ``generate_graph(**arguments)`` (module docstring).

    Raises:
        GraphError: The file or module is missing, defines no ``generate_graph``, does not
            return a Graph, or an argument is unknown (the known ones are named) or refused by
            the description (its ``ValueError``, one line).
    """
    arguments = dict(arguments or {})
    text = str(target)
    if not is_description(text):
        if arguments:
            raise GraphError(f"{text}: a YAML graph takes no launch arguments (got "
                             f"{', '.join(arguments)})")
        return Graph.from_yaml(text)
    module = _module(text)
    generate = getattr(module, ENTRY_POINT, None)
    if not callable(generate):
        raise GraphError(f"{text}: defines no {ENTRY_POINT}(**arguments) function")
    params = inspect.signature(generate).parameters
    takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())
    known = [n for n, p in params.items() if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)]
    unknown = [n for n in arguments if n not in known]
    if unknown and not takes_any:
        raise GraphError(f"{text}: unknown launch argument '{unknown[0]}' (its arguments: "
                         f"{', '.join(known) or 'none'})")
    try:
        graph: Any = generate(**arguments)
    except (ValueError, TypeError) as exc:
        raise GraphError(f"{text}: {exc}") from None
    if not isinstance(graph, Graph):
        raise GraphError(f"{text}: {ENTRY_POINT}() returned {type(graph).__name__}, not a "
                         "Graph")
    graph.source = graph.source or text
    graph.validate()
    return graph


def describe_arguments(target: str) -> list[tuple[str, str]]:
    """(name, default) of a Python description's launch arguments, for ``--show-args``."""
    generate = getattr(_module(target), ENTRY_POINT, None)
    if not callable(generate):
        raise GraphError(f"{target}: defines no {ENTRY_POINT}(**arguments) function")
    return [(n, "" if p.default is inspect.Parameter.empty else repr(p.default))
            for n, p in inspect.signature(generate).parameters.items()
            if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)]
