"""The graph description: :class:`NodeSpec`, :class:`Graph` and reading a YAML graph file.

A graph is data (what to run, with which parameters, remappings and exit policy); the rules
it must follow are checked by :mod:`.validate`, and :meth:`Graph.start` hands it to
:class:`~.runner.GraphRun`. The file format is documented, with examples, in
``docs/rostools/launch.md``.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from ..errors import GraphError
from .command import node_command
from .output import OutputSink, default_sink
from .runner import GraphRun
from .validate import EXECUTABLE_KINDS, GRAPH_KEYS, NODE_KEYS, check_env, validate_node, yaml_type


@dataclasses.dataclass
class NodeSpec:
    """One node of a graph: what to run and how (the YAML form is in docs/rostools/launch.md).

    Exactly one of ``module`` (``python -m``), ``function`` (``"pkg.mod:func"``),
    ``executable`` (a console script; ``package`` narrows the lookup) or ``script`` (a Python
    file) is set. ``parameters`` is a mapping or a list of mappings and params-file paths;
    ``remappings`` a mapping ``{from: to}`` or a list of ``"from:=to"``.
    """

    name: str
    module: str | None = None
    function: str | None = None
    executable: str | None = None
    script: str | os.PathLike | None = None
    package: str | None = None
    namespace: str | None = None
    args: list[str] = dataclasses.field(default_factory=list)
    parameters: Any = dataclasses.field(default_factory=list)
    remappings: Any = dataclasses.field(default_factory=dict)
    env: dict[str, str | None] = dataclasses.field(default_factory=dict)
    on_exit: str = "fail"
    rename: bool = True
    #: Stopped after the other nodes have exited (e.g. a recorder: the publishers' last
    #: samples reach it before it closes), instead of at the same time.
    stop_last: bool = False

    @property
    def kind(self) -> str:
        """Which of ``module``/``function``/``executable``/``script`` is set ("" if not
        exactly one: :mod:`.validate` reports that)."""
        kinds = [k for k in EXECUTABLE_KINDS if getattr(self, k) is not None]
        return kinds[0] if len(kinds) == 1 else ""


@dataclasses.dataclass
class Graph:
    """A set of nodes to start together. Build it in Python or with :meth:`from_yaml`.

    ``base_dir`` resolves relative ``script`` and params-file paths (the graph file's folder
    for :meth:`from_yaml`, else the current directory); ``source`` names the graph in errors.
    """

    nodes: list[NodeSpec]
    name: str = "graph"
    env: dict[str, str | None] = dataclasses.field(default_factory=dict)
    base_dir: Path | None = None
    source: str | None = None

    # -- construction ---------------------------------------------------------------------

    @classmethod
    def from_yaml(cls, path: str | os.PathLike) -> Graph:
        """Read and validate a graph file; every problem raises :class:`GraphError`."""
        path = Path(path)
        where = str(path)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise GraphError(f"{where}: no such file") from None
        except IsADirectoryError:
            raise GraphError(f"{where}: is a directory, not a graph file") from None
        except UnicodeDecodeError:
            raise GraphError(f"{where}: not UTF-8 text") from None
        except OSError as exc:
            raise GraphError(f"{where}: cannot read ({exc.strerror})") from None
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            at = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
            raise GraphError(f"{where}: {at}invalid YAML: {problem}") from None
        if data is None:
            raise GraphError(f"{where}: empty graph file")
        return cls.from_dict(data, source=where, base_dir=path.resolve().parent)

    @classmethod
    def from_dict(cls, data: Any, *, source: str = "<graph>",
                  base_dir: str | os.PathLike | None = None) -> Graph:
        """Build from the parsed YAML structure (a mapping with ``nodes``) and validate."""
        if not isinstance(data, Mapping):
            raise GraphError(f"{source}: a graph is a mapping with a 'nodes' list, "
                             f"got {yaml_type(data)}")
        unknown = sorted(set(map(str, data)) - GRAPH_KEYS)
        if unknown:
            raise GraphError(f"{source}: unknown key '{unknown[0]}' (allowed: "
                             f"{', '.join(sorted(GRAPH_KEYS))})")
        nodes = data.get("nodes")
        if not isinstance(nodes, list) or not nodes:
            raise GraphError(f"{source}: 'nodes' must be a non-empty list of nodes")
        specs = []
        for i, item in enumerate(nodes):
            label = f"node {i + 1}"
            if not isinstance(item, Mapping):
                raise GraphError(f"{source}: {label}: a node is a mapping, got {yaml_type(item)}")
            if isinstance(item.get("name"), str):
                label = f"node '{item['name']}'"
            bad = sorted(set(map(str, item)) - NODE_KEYS)
            if bad:
                raise GraphError(f"{source}: {label}: unknown key '{bad[0]}' (allowed: "
                                 f"{', '.join(sorted(NODE_KEYS))})")
            if "name" not in item:
                raise GraphError(f"{source}: {label}: missing 'name'")
            kwargs = {k: item[k] for k in item}
            for key, default in (("args", []), ("parameters", []), ("remappings", {}),
                                 ("env", {})):
                if kwargs.get(key, default) is None:
                    kwargs[key] = default
            specs.append(NodeSpec(**kwargs))
        env = data.get("env") or {}
        graph = cls(nodes=specs, name=str(data.get("name") or "graph"), env=env,
                    base_dir=Path(base_dir) if base_dir is not None else None, source=source)
        graph.validate()
        return graph

    # -- validation -------------------------------------------------------------------------

    def validate(self) -> None:
        """Check the description (normalizing fields in place); raise :class:`GraphError`."""
        src = self.source or "<graph>"
        if not isinstance(self.nodes, list) or not self.nodes:
            raise GraphError(f"{src}: a graph needs at least one node")
        self.env = check_env(self.env, f"{src}: env")
        seen: set[str] = set()
        for node in self.nodes:
            if not isinstance(node, NodeSpec):
                raise GraphError(f"{src}: nodes must be NodeSpec objects, "
                                 f"got {type(node).__name__}")
            validate_node(node, src, self._base())
            if node.name in seen:
                raise GraphError(f"{src}: node '{node.name}': duplicate node name")
            seen.add(node.name)

    def _base(self) -> Path:
        """The folder relative ``script`` and params-file paths are resolved against."""
        return Path(self.base_dir) if self.base_dir is not None else Path.cwd()

    # -- running ----------------------------------------------------------------------------

    def command(self, node: NodeSpec | str, params_dir: str | os.PathLike) -> list[str]:
        """The argv that starts ``node`` (params files for inline parameters go to
        ``params_dir``)."""
        if isinstance(node, str):
            node = self.node(node)
        return node_command(node, Path(params_dir))

    def node(self, name: str) -> NodeSpec:
        """The node called ``name`` (KeyError if there is none)."""
        for node in self.nodes:
            if node.name == name:
                return node
        raise KeyError(name)

    def start(self, domain_id: int, *, env: Mapping[str, str] | None = None,
              sink: OutputSink | None = None, sigint_timeout: float = 10.0,
              sigterm_timeout: float = 5.0, fail_fast: bool = False) -> GraphRun:
        """Start every node in ``domain_id`` and return the running :class:`GraphRun`.

        ``env`` is the base environment (default: ours); ``sink`` receives every output line
        (default :func:`default_sink`). The caller owns the domain (see
        :class:`arm_rostools.ros_env.DomainLease`) and must call :meth:`GraphRun.stop`.
        ``fail_fast``: when a node dies, the others without ``stop_last`` are killed at once
        instead of interrupted with a grace (their work is moot once the graph failed, and
        what they published is already with its subscribers or lost with the graph); the
        ``stop_last`` ones (a recorder) are still interrupted and finish cleanly.
        """
        self.validate()
        run = GraphRun(self, domain_id, base_env=env, sink=sink or default_sink,
                       sigint_timeout=sigint_timeout, sigterm_timeout=sigterm_timeout,
                       fail_fast=fail_fast)
        run._start()
        return run


def load_graph(graph: Graph | str | os.PathLike) -> Graph:
    """A :class:`Graph` from a Graph or a graph file path."""
    return graph if isinstance(graph, Graph) else Graph.from_yaml(graph)

