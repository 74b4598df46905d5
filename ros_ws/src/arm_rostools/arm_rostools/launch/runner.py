"""A running graph: start the node processes, supervise them, stop them, report how it ended.

Each node is its own process group (so a node's children are stopped with it) and gets the
isolated ROS environment of :func:`arm_rostools.ros_env.ros_environment`. A monitor thread
reaps nodes as they exit and applies their ``on_exit`` policy; stopping escalates SIGINT ->
SIGTERM -> SIGKILL per group and then sweeps every group, so nothing outlives the run. The
policies and the stop sequence are described in ``docs/rostools/launch.md``.
"""

from __future__ import annotations

import collections
import dataclasses
import os
import shlex
import signal
import subprocess
import tempfile
import threading
import time
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import LaunchError
from ..ros_env import ros_environment
from .child import PARENT_FD_ENV
from .command import node_command
from .output import OutputSink, pump_output

if TYPE_CHECKING:
    from .graph import Graph, NodeSpec

#: :func:`~arm_rostools.launch.launch` return codes besides 0.
EXIT_NODE_FAILED = 1
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143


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
    ``failed_node`` names it) or what :func:`~arm_rostools.launch.launch` sets for an
    interrupt. ``exit_codes`` has every node's exit code (negative: killed by that signal);
    ``escalated`` the nodes that needed SIGTERM or SIGKILL.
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
    """One node process: what was started, its pid/group, its exit and its last lines.

    ``starttime`` (from /proc) tells our process from a later one that reuses the pid."""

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

    def __init__(self, graph: Graph, domain_id: int, *, base_env: Mapping[str, str] | None,
                 sink: OutputSink, sigint_timeout: float, sigterm_timeout: float,
                 fail_fast: bool = False) -> None:
        self.graph = graph
        self.fail_fast = fail_fast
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
                cmd = node_command(spec, Path(self._params_dir.name if self._params_dir else "."))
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
        self._io = threading.Thread(target=pump_output, args=(self._procs, self._sink),
                                    name=f"launch-io-{self.graph.name}", daemon=True)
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

    def _stop_first_wave(self, failed: bool = False) -> set[int]:
        """SIGINT (SIGKILL after a failure with ``fail_fast``: an rclpy node treats SIGTERM
        as SIGINT and takes its grace) to the nodes without ``stop_last`` and wait (up to
        ``sigint_timeout``) for them to exit, so that the ``stop_last`` ones outlive them;
        the pgids signalled."""
        first = [p for p in self._alive() if not p.spec.stop_last]
        if not first or len(first) == len(self._alive()) or self._hurry.is_set():
            return set()
        sig = signal.SIGKILL if failed and self.fail_fast else signal.SIGINT
        for p in first:
            _killpg(p.pgid, sig)
        deadline = time.monotonic() + self.sigint_timeout
        while any(p in self._alive() for p in first) and time.monotonic() < deadline:
            self._reap_exited()
            if self._hurry.is_set():
                break
            time.sleep(0.02)
        return {p.pgid for p in first}

    def _shutdown(self, result: GraphResult) -> None:
        interrupted = self._stop_first_wave(failed=result.failed_node is not None)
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
                if sig == signal.SIGINT and p.pgid in interrupted:
                    continue  # interrupted in the first wave: one SIGINT, then escalation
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

    def __enter__(self) -> GraphRun:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def _killpg(pgid: int, sig: int) -> None:
    try:
        os.killpg(pgid, sig)
    except (ProcessLookupError, PermissionError):
        pass

