"""Graph launcher: start a set of ROS 2 nodes as separate processes, watch them, stop them.

A small, tested stand-in for ``launch``/``launch_ros`` (not available as wheels). A *graph* is a
list of nodes, each run as its own process, in its own process group, with the isolated ROS
environment of :func:`arm_rostools.ros_env.ros_environment` (one exclusive ``ROS_DOMAIN_ID``,
localhost-only discovery, the venv as ament prefix).

Graph file (YAML)
-----------------
::

    name: demo                      # optional, for messages
    env: {MY_VAR: "1"}              # optional, extra environment for every node
    nodes:
      - name: talker                # ROS node name (remapped with __node:=) and log prefix
        module: my_pkg.talker       # python -m my_pkg.talker
      - name: relay
        function: my_pkg.relay:main # import my_pkg.relay; sys.exit(main())
        namespace: /demo            # optional (__ns:=)
        args: [--verbose]           # command-line arguments before --ros-args
        parameters:                 # a mapping, or a list of mappings and params-file paths
          rate_hz: 100.0
          names: [a, b]
        remappings: {in: /talker/out}   # or a list of "from:=to"
        env: {TOKEN: abc}           # extra environment (null removes a variable)
        on_exit: fail               # fail (default) | shutdown | ignore
      - name: player
        executable: arm_player      # console script (entry point), optionally `package: pkg`
      - name: helper
        script: helpers/helper.py   # a Python file, relative to the graph file

Exactly one of ``module``, ``function``, ``executable``, ``script`` per node. Inline parameters
are written to a params file per node (``/**: ros__parameters: ...``) passed with
``--params-file``; parameter-file paths are passed as they are. Every node gets
``--ros-args -r __node:=NAME`` unless ``rename: false``. The same graph can be built in Python
with :class:`Graph` and :class:`NodeSpec`.

Running
-------
:meth:`Graph.start` returns a :class:`GraphRun`: every node's stdout/stderr lines are forwarded
with a ``[name]`` prefix, a monitor thread notices a node that exits while the graph runs and
applies its ``on_exit`` policy:

``fail``     (default) any exit, even code 0, is a failure: the other nodes are stopped and the
             result names the node (return code 1).
``shutdown`` the node finishing with code 0 is the normal end of the graph (return code 0);
             a non-zero code is a failure as for ``fail``.
``ignore``   the exit is logged and the rest keeps running.

Stopping sends SIGINT to every node's process group, then SIGTERM after ``sigint_timeout``,
then SIGKILL after ``sigterm_timeout``; the groups are swept with SIGKILL and every process is
reaped. Each node also watches a pipe from the launcher, so if the launcher itself is killed
(even with SIGKILL) the nodes interrupt themselves instead of living on. :func:`launch` is the
blocking runner behind ``arm launch``: Ctrl-C (or SIGTERM) stops all nodes; it returns 0, 1 (a
node died, named in the last line) or 130/143 (interrupted).
"""

from __future__ import annotations

import collections
import dataclasses
import importlib.metadata
import importlib.util
import os
import re
import runpy
import selectors
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Callable, Mapping

import yaml

from .errors import GraphError, LaunchError
from .ros_env import DomainLease, ros_environment

__all__ = [
    "NodeSpec", "Graph", "GraphRun", "GraphResult", "launch", "load_graph", "describe_exit",
    "EXIT_NODE_FAILED", "EXIT_INTERRUPTED", "EXIT_TERMINATED",
]

#: :func:`launch` return codes besides 0.
EXIT_NODE_FAILED = 1
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143

ON_EXIT_POLICIES = ("fail", "shutdown", "ignore")
EXECUTABLE_KINDS = ("module", "function", "executable", "script")
NODE_KEYS = {"name", *EXECUTABLE_KINDS, "package", "namespace", "args", "parameters",
             "remappings", "env", "on_exit", "rename"}
GRAPH_KEYS = {"name", "env", "nodes"}

#: Environment variable carrying the read end of the launcher's watch pipe into a node.
PARENT_FD_ENV = "ARM_LAUNCH_PARENT_FD"

_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_NS_RE = re.compile(r"^(/[A-Za-z_][A-Za-z0-9_]*)+$")
_MODULE_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
_TOPIC_RE = re.compile(r"^[~/A-Za-z_{}][A-Za-z0-9_/{}~]*$")

OutputSink = Callable[[str, str, str], None]
"""``sink(node_name, stream, line)``; ``stream`` is ``"stdout"`` or ``"stderr"``; ``line`` has no
newline. Events of the launcher itself come with node name ``"launch"`` on ``"stderr"``."""

_print_lock = threading.Lock()


def default_sink(name: str, stream: str, line: str) -> None:
    """Print ``[name] line`` on our stdout or stderr (looked up at each call)."""
    out = sys.stdout if stream == "stdout" else sys.stderr
    with _print_lock:
        try:
            out.write(f"[{name}] {line}\n")
            out.flush()
        except (ValueError, OSError):  # closed stream (interpreter exit, pytest teardown)
            pass


# --------------------------------------------------------------------------------------------
# Graph description


@dataclasses.dataclass
class NodeSpec:
    """One node of a graph: what to run and how (see the module docstring for the YAML form).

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

    @property
    def kind(self) -> str:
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
    def from_yaml(cls, path: str | os.PathLike) -> "Graph":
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
                  base_dir: str | os.PathLike | None = None) -> "Graph":
        """Build from the parsed YAML structure (a mapping with ``nodes``) and validate."""
        if not isinstance(data, Mapping):
            raise GraphError(f"{source}: a graph is a mapping with a 'nodes' list, "
                             f"got {_yaml_type(data)}")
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
                raise GraphError(f"{source}: {label}: a node is a mapping, got {_yaml_type(item)}")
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
        self.env = _check_env(self.env, f"{src}: env")
        seen: set[str] = set()
        for node in self.nodes:
            if not isinstance(node, NodeSpec):
                raise GraphError(f"{src}: nodes must be NodeSpec objects, got {type(node).__name__}")
            _validate_node(node, src, self._base())
            if node.name in seen:
                raise GraphError(f"{src}: node '{node.name}': duplicate node name")
            seen.add(node.name)

    def _base(self) -> Path:
        return Path(self.base_dir) if self.base_dir is not None else Path.cwd()

    # -- running ----------------------------------------------------------------------------

    def command(self, node: NodeSpec | str, params_dir: str | os.PathLike) -> list[str]:
        """The argv that starts ``node`` (params files for inline parameters go to
        ``params_dir``)."""
        if isinstance(node, str):
            node = self.node(node)
        return _command(node, Path(params_dir))

    def node(self, name: str) -> NodeSpec:
        for node in self.nodes:
            if node.name == name:
                return node
        raise KeyError(name)

    def start(self, domain_id: int, *, env: Mapping[str, str] | None = None,
              sink: OutputSink | None = None, sigint_timeout: float = 10.0,
              sigterm_timeout: float = 5.0) -> "GraphRun":
        """Start every node in ``domain_id`` and return the running :class:`GraphRun`.

        ``env`` is the base environment (default: ours); ``sink`` receives every output line
        (default :func:`default_sink`). The caller owns the domain (see
        :class:`arm_rostools.ros_env.DomainLease`) and must call :meth:`GraphRun.stop`.
        """
        self.validate()
        run = GraphRun(self, domain_id, base_env=env, sink=sink or default_sink,
                       sigint_timeout=sigint_timeout, sigterm_timeout=sigterm_timeout)
        run._start()
        return run


def load_graph(graph: "Graph | str | os.PathLike") -> Graph:
    """A :class:`Graph` from a Graph or a graph file path."""
    return graph if isinstance(graph, Graph) else Graph.from_yaml(graph)


def _yaml_type(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return f"{type(value).__name__} {value!r}"


def _check_env(env: Any, where: str) -> dict[str, str | None]:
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
            raise GraphError(f"{where}: variable '{key}' must be a scalar, got {_yaml_type(value)}")
    return out


def _validate_node(node: NodeSpec, src: str, base: Path) -> None:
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
            raise GraphError(f"{where}: function '{target}' must look like 'package.module:function'")
        _check_top_level(mod, where)
    elif kind == "executable":
        if node.package is not None and (not isinstance(node.package, str) or not node.package):
            raise GraphError(f"{where}: 'package' must be a package name")
        if _resolve_executable(target, node.package) is None:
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
    node.env = _check_env(node.env, f"{where}: env")
    if node.on_exit not in ON_EXIT_POLICIES:
        raise GraphError(f"{where}: on_exit must be one of {', '.join(ON_EXIT_POLICIES)}, "
                         f"got {node.on_exit!r}")
    if not isinstance(node.rename, bool):
        raise GraphError(f"{where}: 'rename' must be true or false")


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
                             f"got {_yaml_type(item)}")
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
    raise GraphError(f"{where}: unsupported value {_yaml_type(value)}")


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


def _resolve_executable(name: str, package: str | None) -> tuple[str, str] | None:
    """``("function", "mod:func")`` for a console script, ``("path", file)`` for a file."""
    norm = (lambda s: re.sub(r"[-_.]+", "_", s).lower())
    try:
        eps = importlib.metadata.entry_points(group="console_scripts", name=name)
    except Exception:  # broken metadata of some distribution: fall back to files
        eps = []
    for ep in eps:
        dist = getattr(ep, "dist", None)
        if package is None or (dist is not None and norm(dist.name) == norm(package)) \
                or ep.value.split(".")[0].split(":")[0] == package:
            return ("function", ep.value.replace(" ", ""))
    candidates = []
    if package:
        candidates.append(Path(sys.prefix) / "lib" / package / name)
    which = shutil.which(name)
    if which and not package:
        candidates.append(Path(which))
    for path in candidates:
        if path.is_file() and os.access(path, os.X_OK):
            return ("path", str(path))
    return None


def _command(node: NodeSpec, params_dir: Path) -> list[str]:
    kind = node.kind
    target = getattr(node, kind)
    if kind == "executable":
        resolved = _resolve_executable(target, node.package)
        if resolved is None:
            raise LaunchError(f"node '{node.name}': executable '{target}' not found")
        how, value = resolved
        if how == "path":
            cmd = [value]
        else:
            cmd = _wrapper("function", value, display=target)
    elif kind == "script":
        cmd = _wrapper("script", str(target))
    else:
        cmd = _wrapper(kind, target)
    cmd += list(node.args)
    ros: list[str] = []
    if node.rename:
        ros += ["-r", f"__node:={node.name}"]
    if node.namespace is not None:
        ros += ["-r", f"__ns:={node.namespace}"]
    for src, dst in node.remappings:
        ros += ["-r", f"{src}:={dst}"]
    for i, item in enumerate(node.parameters):
        if isinstance(item, Path):
            ros += ["--params-file", str(item)]
        else:
            path = params_dir / f"{node.name}_{i}.params.yaml"
            path.write_text(yaml.safe_dump({"/**": {"ros__parameters": item}},
                                           default_flow_style=False, sort_keys=False),
                            encoding="utf-8")
            ros += ["--params-file", str(path)]
    if ros:
        cmd += ["--ros-args", *ros]
    return cmd


def _wrapper(kind: str, target: str, display: str | None = None) -> list[str]:
    cmd = [sys.executable, "-m", "arm_rostools.launcher", "--run-node", kind, target]
    if display:
        cmd += ["--argv0", display]
    return cmd


# --------------------------------------------------------------------------------------------
# Running graph


def describe_exit(code: int | None) -> str:
    """``"exit code 3"``, ``"killed by SIGSEGV"``, or ``"still running"``."""
    if code is None:
        return "still running"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


@dataclasses.dataclass
class GraphResult:
    """How a graph run ended.

    ``returncode`` is 0 (stopped on request, or a ``shutdown`` node finished), 1 (a node died;
    ``failed_node`` names it) or what :func:`launch` sets for an interrupt. ``exit_codes`` has
    every node's exit code (negative: killed by that signal); ``escalated`` the nodes that
    needed SIGTERM or SIGKILL.
    """

    returncode: int
    reason: str
    failed_node: str | None = None
    exit_codes: dict[str, int | None] = dataclasses.field(default_factory=dict)
    escalated: dict[str, str] = dataclasses.field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.returncode == 0


@dataclasses.dataclass
class _Proc:
    spec: NodeSpec
    popen: subprocess.Popen
    cmd: list[str]
    pid: int
    pgid: int
    starttime: str | None
    returncode: int | None = None
    during_stop: bool = False
    output: collections.deque = dataclasses.field(
        default_factory=lambda: collections.deque(maxlen=5000))


def _proc_stat(pid: int) -> list[str] | None:
    """Fields of /proc/PID/stat after the command name (state first), or None."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            raw = fh.read().decode("ascii", "replace")
    except OSError:
        return None
    return raw[raw.rfind(")") + 2:].split()


class GraphRun:
    """A started graph. Create with :meth:`Graph.start`; always finish with :meth:`stop`."""

    def __init__(self, graph: Graph, domain_id: int, *, base_env, sink: OutputSink,
                 sigint_timeout: float, sigterm_timeout: float) -> None:
        self.graph = graph
        self.domain_id = int(domain_id)
        self.sigint_timeout = float(sigint_timeout)
        self.sigterm_timeout = float(sigterm_timeout)
        self._base_env = base_env
        self._sink = sink
        self._procs: list[_Proc] = []
        self._lock = threading.RLock()
        self._stop_requested = threading.Event()
        self._hurry = threading.Event()
        self._done = threading.Event()
        self._result: GraphResult | None = None
        self._stop_reason = "stopped on request"
        self._monitor: threading.Thread | None = None
        self._io: threading.Thread | None = None
        self._params_dir: tempfile.TemporaryDirectory | None = None
        self._watch_w: int | None = None
        self.events: list[str] = []

    # -- public -----------------------------------------------------------------------------

    @property
    def pids(self) -> dict[str, int]:
        """Node name -> process id (also after the processes ended)."""
        return {p.spec.name: p.pid for p in self._procs}

    @property
    def running(self) -> bool:
        return not self._done.is_set()

    @property
    def result(self) -> GraphResult | None:
        """The :class:`GraphResult` once the run ended, else None."""
        return self._result if self._done.is_set() else None

    def exit_code(self, name: str) -> int | None:
        return self._proc(name).returncode

    def output(self, name: str, stream: str | None = None) -> list[str]:
        """Lines a node printed so far (``stream`` ``"stdout"``/``"stderr"``, default both)."""
        proc = self._proc(name)
        return [line for s, line in list(proc.output) if stream is None or s == stream]

    def wait(self, timeout: float | None = None) -> GraphResult | None:
        """Block until the run ends by itself (a node exits per its policy); None on timeout."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while not self._done.is_set():
            left = 0.2 if deadline is None else min(0.2, deadline - time.monotonic())
            if left <= 0:
                return None
            self._done.wait(left)
        return self._finish()

    def stop(self, reason: str = "stopped on request") -> GraphResult:
        """Stop every node (SIGINT, SIGTERM, SIGKILL), reap them; idempotent."""
        with self._lock:
            if not self._done.is_set() and not self._stop_requested.is_set():
                self._stop_reason = reason
            self._stop_requested.set()
        while not self._done.wait(0.2):
            pass
        return self._finish()

    def kill(self) -> GraphResult:
        """Like :meth:`stop`, but straight to SIGKILL."""
        self._hurry.set()
        return self.stop("killed on request")

    def processes_alive(self) -> list[int]:
        """PIDs of our node processes, or of anything in their process groups, that still
        exist. Empty after :meth:`stop`. Zombies count when they are ours to reap (a node not
        yet reaped); an orphaned grandchild that died and waits for init's reaping does not."""
        pgids = {p.pgid for p in self._procs}
        me = os.getpid()

        def counts(fields: list[str] | None) -> bool:
            return fields is not None and (fields[0] != "Z" or int(fields[1]) == me)

        alive = set()
        for p in self._procs:
            fields = _proc_stat(p.pid)
            if counts(fields) and (p.starttime is None or fields[19] == p.starttime):
                alive.add(p.pid)
        if pgids:
            for entry in os.scandir("/proc"):
                if not entry.name.isdigit():
                    continue
                fields = _proc_stat(int(entry.name))
                if counts(fields) and int(fields[2]) in pgids:
                    alive.add(int(entry.name))
        return sorted(alive)

    # -- internals --------------------------------------------------------------------------

    def _proc(self, name: str) -> _Proc:
        for p in self._procs:
            if p.spec.name == name:
                return p
        raise KeyError(f"no node '{name}' in graph '{self.graph.name}'")

    def _event(self, message: str) -> None:
        self.events.append(message)
        self._sink("launch", "stderr", message)

    def _start(self) -> None:
        env = ros_environment(self.domain_id, None if self._base_env is None
                              else dict(self._base_env))
        if any(isinstance(item, dict) for spec in self.graph.nodes for item in spec.parameters):
            # inline parameters -> params files; removed when the run ends (a launcher killed
            # with SIGKILL leaves this small directory behind)
            self._params_dir = tempfile.TemporaryDirectory(prefix="arm_launch_")
        read_fd, self._watch_w = os.pipe()
        try:
            for spec in self.graph.nodes:
                node_env = dict(env)
                for extra in (self.graph.env, spec.env):
                    for key, value in extra.items():
                        if value is None:
                            node_env.pop(key, None)
                        else:
                            node_env[key] = value
                node_env[PARENT_FD_ENV] = str(read_fd)
                cmd = _command(spec, Path(self._params_dir.name if self._params_dir else "."))
                try:
                    popen = subprocess.Popen(
                        cmd, env=node_env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                        stderr=subprocess.PIPE, process_group=0, pass_fds=(read_fd,))
                except OSError as exc:
                    raise LaunchError(f"{self.graph.source or self.graph.name}: node "
                                      f"'{spec.name}': cannot start {cmd[0]}: "
                                      f"{exc.strerror or exc}") from None
                fields = _proc_stat(popen.pid)
                self._procs.append(_Proc(spec, popen, cmd, popen.pid, popen.pid,
                                         fields[19] if fields else None))
                self._event(f"started '{spec.name}' (pid {popen.pid}): {shlex.join(cmd)}")
        except BaseException:
            os.close(read_fd)
            self._emergency_kill()
            raise
        os.close(read_fd)
        self._io = threading.Thread(target=self._io_loop, name=f"launch-io-{self.graph.name}",
                                    daemon=True)
        self._io.start()
        self._monitor = threading.Thread(target=self._monitor_loop,
                                         name=f"launch-monitor-{self.graph.name}", daemon=True)
        self._monitor.start()

    def _emergency_kill(self) -> None:
        for p in self._procs:
            _killpg(p.pgid, signal.SIGKILL)
            p.popen.wait()
            p.returncode = p.popen.returncode
            for pipe in (p.popen.stdout, p.popen.stderr):
                pipe.close()
        self._cleanup()
        self._result = GraphResult(EXIT_NODE_FAILED, "start failed", None,
                                   {p.spec.name: p.returncode for p in self._procs})
        self._done.set()

    def _cleanup(self) -> None:
        if self._watch_w is not None:
            os.close(self._watch_w)
            self._watch_w = None
        if self._params_dir is not None:
            self._params_dir.cleanup()
            self._params_dir = None

    def _io_loop(self) -> None:
        sel = selectors.DefaultSelector()
        partial: dict[int, bytes] = {}
        for p in self._procs:
            for stream, pipe in (("stdout", p.popen.stdout), ("stderr", p.popen.stderr)):
                os.set_blocking(pipe.fileno(), False)
                sel.register(pipe, selectors.EVENT_READ, (p, stream))
                partial[pipe.fileno()] = b""
        while sel.get_map():
            for key, _ in sel.select(timeout=0.5):
                proc, stream = key.data
                fd = key.fd
                try:
                    chunk = os.read(fd, 65536)
                except BlockingIOError:
                    continue
                except OSError:
                    chunk = b""
                if chunk:
                    data = partial[fd] + chunk
                    *lines, partial[fd] = data.split(b"\n")
                else:
                    lines = [partial[fd]] if partial[fd] else []
                    sel.unregister(key.fileobj)
                    key.fileobj.close()
                for raw in lines:
                    line = raw.decode("utf-8", "replace").rstrip("\r")
                    proc.output.append((stream, line))
                    self._sink(proc.spec.name, stream, line)
        sel.close()

    def _reap_exited(self) -> list[_Proc]:
        """Reap the nodes that exited; sweep their process groups first (no leftovers)."""
        exited = []
        with self._lock:
            for p in self._procs:
                if p.returncode is not None:
                    continue
                try:
                    info = os.waitid(os.P_PID, p.pid, os.WEXITED | os.WNOHANG | os.WNOWAIT)
                except ChildProcessError:
                    info = True
                if info is None:
                    continue
                # The leader is a zombie: its pid (= the group id) cannot be reused yet, so the
                # group can be swept safely before reaping.
                _killpg(p.pgid, signal.SIGKILL)
                p.returncode = p.popen.wait()
                p.during_stop = self._stop_requested.is_set()
                exited.append(p)
        return exited

    def _alive(self) -> list[_Proc]:
        return [p for p in self._procs if p.returncode is None]

    def _monitor_loop(self) -> None:
        result: GraphResult | None = None
        try:
            while True:
                for p in self._reap_exited():
                    if p.during_stop:
                        continue
                    how = describe_exit(p.returncode)
                    policy = p.spec.on_exit
                    if policy == "ignore":
                        self._event(f"node '{p.spec.name}' exited ({how}); on_exit: ignore")
                        continue
                    if result is not None:
                        continue
                    if policy == "shutdown" and p.returncode == 0:
                        self._event(f"node '{p.spec.name}' finished; stopping the graph")
                        result = GraphResult(0, f"node '{p.spec.name}' finished")
                    else:
                        self._event(f"node '{p.spec.name}' died unexpectedly ({how}); "
                                    "stopping the other nodes")
                        result = GraphResult(EXIT_NODE_FAILED,
                                             f"node '{p.spec.name}' died unexpectedly ({how})",
                                             failed_node=p.spec.name)
                if result is not None or self._stop_requested.is_set():
                    self._stop_requested.set()
                    if result is None:
                        result = GraphResult(0, self._stop_reason)
                    self._shutdown(result)
                    break
                if not self._alive():
                    codes = [p.returncode for p in self._procs]
                    ok = all(c == 0 for c in codes)
                    result = GraphResult(0 if ok else EXIT_NODE_FAILED,
                                         "every node exited" if ok else
                                         "every node exited, not all with code 0")
                    break
                self._stop_requested.wait(0.05)
        except BaseException as exc:  # never leave processes behind because of a bug here
            self._hurry.set()
            result = GraphResult(EXIT_NODE_FAILED, f"launcher error: {exc!r}")
            self._shutdown(result)
        finally:
            if self._io is not None:
                self._io.join(timeout=5.0)
            self._cleanup()
            assert result is not None
            result.exit_codes = {p.spec.name: p.returncode for p in self._procs}
            self._result = result
            self._done.set()

    def _shutdown(self, result: GraphResult) -> None:
        stages = [(signal.SIGINT, self.sigint_timeout), (signal.SIGTERM, self.sigterm_timeout),
                  (signal.SIGKILL, 10.0)]
        for sig, timeout in stages:
            alive = self._alive()
            if not alive:
                break
            if self._hurry.is_set() and sig != signal.SIGKILL:
                continue
            if sig != signal.SIGINT:
                names = ", ".join(f"'{p.spec.name}'" for p in alive)
                self._event(f"{names} still running; sending {sig.name}")
                for p in alive:
                    result.escalated[p.spec.name] = sig.name
            for p in alive:
                _killpg(p.pgid, sig)
            deadline = time.monotonic() + timeout
            while self._alive() and time.monotonic() < deadline:
                self._reap_exited()
                if self._hurry.is_set() and sig != signal.SIGKILL:
                    break
                time.sleep(0.02)
        self._reap_exited()
        for p in self._procs:  # sweep leftovers of nodes that had already exited
            _killpg(p.pgid, signal.SIGKILL)
        for p in self._procs:
            if p.during_stop and p.returncode not in (0, -signal.SIGINT, -signal.SIGTERM,
                                                      -signal.SIGKILL, 130, 143):
                self._event(f"node '{p.spec.name}' exited with {describe_exit(p.returncode)} "
                            "while stopping")

    def _finish(self) -> GraphResult:
        if self._monitor is not None and self._monitor is not threading.current_thread():
            self._monitor.join()
        assert self._result is not None
        return self._result

    def __enter__(self) -> "GraphRun":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def _killpg(pgid: int, sig: int) -> None:
    try:
        os.killpg(pgid, sig)
    except (ProcessLookupError, PermissionError):
        pass


# --------------------------------------------------------------------------------------------
# Blocking runner


def launch(graph: "Graph | str | os.PathLike", *, domain_id: int | None = None,
           sink: OutputSink | None = None, sigint_timeout: float = 10.0,
           sigterm_timeout: float = 5.0, env: Mapping[str, str] | None = None) -> int:
    """Run a graph until a node ends it or the user interrupts; return the exit status.

    ``domain_id`` None leases a free domain (:class:`DomainLease`) for the run and announces
    it. Ctrl-C (SIGINT) or SIGTERM stop every node; a second Ctrl-C goes straight to SIGKILL.
    Returns 0, :data:`EXIT_NODE_FAILED` (1, a node died: the last ``[launch]`` line names it),
    :data:`EXIT_INTERRUPTED` (130) or :data:`EXIT_TERMINATED` (143).
    """
    graph = load_graph(graph)
    sink = sink or default_sink
    lease = DomainLease() if domain_id is None else None
    domain = lease.domain_id if lease is not None else int(domain_id)
    main_thread = threading.current_thread() is threading.main_thread()
    terminated = False
    old_term = None
    interrupted_by: int | None = None

    old_int = None

    def on_term(signum, frame):  # noqa: ARG001 - signal API
        nonlocal terminated
        terminated = True
        raise KeyboardInterrupt

    run = None
    try:
        if main_thread:
            old_term = signal.signal(signal.SIGTERM, on_term)
            # Also when started with SIGINT ignored (a background job of a script).
            old_int = signal.signal(signal.SIGINT, signal.default_int_handler)
        sink("launch", "stderr", f"graph '{graph.name}': {len(graph.nodes)} node(s), "
                                 f"ROS_DOMAIN_ID={domain} (localhost discovery)")
        run = graph.start(domain, env=env, sink=sink, sigint_timeout=sigint_timeout,
                          sigterm_timeout=sigterm_timeout)
        try:
            result = run.wait()
        except KeyboardInterrupt:
            interrupted_by = EXIT_TERMINATED if terminated else EXIT_INTERRUPTED
            sink("launch", "stderr", "terminated: stopping every node" if terminated
                 else "interrupted: stopping every node (Ctrl-C again to kill)")
            try:
                result = run.stop("interrupted")
            except KeyboardInterrupt:
                result = run.kill()
        if interrupted_by is not None:
            result.returncode = interrupted_by
        if result.failed_node is not None:
            sink("launch", "stderr", f"graph '{graph.name}' failed: {result.reason}")
        else:
            sink("launch", "stderr", f"graph '{graph.name}' stopped: {result.reason}")
        return result.returncode
    finally:
        if run is not None:
            try:
                run.stop()
            except KeyboardInterrupt:
                run.kill()
        if main_thread and old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        if main_thread and old_int is not None:
            signal.signal(signal.SIGINT, old_int)
        if lease is not None:
            lease.release()


# --------------------------------------------------------------------------------------------
# Node process entry (``python -m arm_rostools.launcher --run-node KIND TARGET [ARGS]``)


def _watch_parent(fd: int) -> None:
    """Block until the launcher's end of the watch pipe closes, then interrupt ourselves."""
    try:
        while os.read(fd, 1):
            pass
    except OSError:
        pass
    # Our process group: this node and anything it started (the launcher made us its leader).
    for sig, pause in ((signal.SIGINT, 10.0), (signal.SIGTERM, 5.0), (signal.SIGKILL, 0.0)):
        try:
            os.killpg(os.getpgid(0), sig)
        except OSError:
            os.kill(os.getpid(), sig)
        time.sleep(pause)
    os._exit(1)


def _run_node(argv: list[str]) -> int:
    if len(argv) < 2:
        print("usage: python -m arm_rostools.launcher --run-node KIND TARGET [ARGS...]",
              file=sys.stderr)
        return 2
    kind, target, *args = argv
    argv0 = target
    if args[:1] == ["--argv0"] and len(args) >= 2:
        argv0, args = args[1], args[2:]
    fd = os.environ.pop(PARENT_FD_ENV, None)
    if fd is not None and fd.isdigit():
        threading.Thread(target=_watch_parent, args=(int(fd),), name="launch-parent-watch",
                         daemon=True).start()
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if kind == "module":
        sys.argv = [target, *args]
        runpy.run_module(target, run_name="__main__", alter_sys=True)
        return 0
    if kind == "script":
        path = os.path.abspath(target)
        sys.argv = [path, *args]
        sys.path[0] = os.path.dirname(path)
        runpy.run_path(path, run_name="__main__")
        return 0
    if kind == "function":
        mod_name, _, attr = target.partition(":")
        obj: Any = importlib.import_module(mod_name)
        for part in attr.split("."):
            obj = getattr(obj, part)
        sys.argv = [argv0, *args]
        rv = obj()
        if rv is None or isinstance(rv, int):
            return int(rv or 0)
        print(rv, file=sys.stderr)
        return 1
    print(f"arm_rostools.launcher: unknown node kind '{kind}'", file=sys.stderr)
    return 2


if __name__ == "__main__":
    if sys.argv[1:2] == ["--run-node"]:
        sys.exit(_run_node(sys.argv[2:]))
    from .cli.launch import main as _cli_main

    sys.exit(_cli_main(sys.argv[1:]))
