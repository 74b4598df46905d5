"""How a live run is going and how it ended: one ``poll()``, one exit-code policy.

``arm run`` (:mod:`arm_bringup.live`) starts the pipeline graph, waits until it is up, starts
the player, and follows the last stage's ``samples_processed`` until every input sample is
through. :class:`RunSupervisor` turns what it can see at one instant (the run monitor's
diagnostics, the node processes' exit codes, the graphs' results, the clock) into a
:class:`Verdict`; the caller acts on it (starts the input, stops it, ends the run) and polls
again. Nothing here sleeps or starts a process, so every branch is tested with fakes
(``tests/test_supervisor.py``).

The exit-code policy (:func:`judge_exit`), in the spirit of ros2/launch's ``OnProcessExit``
handlers, reads each node's ``on_exit`` as launched: a node launched to be ignored
(``on_exit="ignore"``, e.g. the Foxglove viewer) never fails a run, its exit is a warning of
the summary; a node that ends by itself (``"shutdown"``, the player) may end with code 0;
any other exit of a node before the end, or a non-zero code when the graph is stopped, fails
the run (but for the nodes a failure killed on purpose).
"""

from __future__ import annotations

import enum
import signal
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

from arm_rostools.launch import Graph, GraphResult, describe_exit


class MonitorView(Protocol):
    """What the supervisor reads of the stages' diagnostics (:class:`~.monitor.RunMonitor`)."""

    def processed(self, name: str) -> int: ...

    def dropped(self) -> int: ...

    def errors(self) -> list[tuple[str, str]]: ...


class GraphView(Protocol):
    """What the supervisor reads of a started graph (:class:`arm_rostools.launch.GraphRun`)."""

    @property
    def result(self) -> GraphResult | None: ...

    def exit_code(self, name: str) -> int | None: ...


class State(enum.Enum):
    STARTING = "starting"    # the pipeline graph is coming up; no input yet
    READY = "ready"          # the graph is up: start the input, then call input_started()
    TIMED_OUT = "timed out"  # the graph did not come up: the run never started
    RUNNING = "running"      # the input is playing, the last stage counting
    STOPPING = "stopping"    # a required node died and its graph stops the others: stop
                             # the input, keep polling until the graph has stopped
    DRAINING = "draining"    # every sample processed; the nodes that end by themselves
                             # (the player: its last samples acknowledged) are ending
    COMPLETE = "complete"    # every sample processed: stop the graphs, then conclude()
    FAILED = "failed"        # ``problems`` say why: stop the graphs, then conclude()


#: The states after which the caller stops polling.
FINAL = (State.TIMED_OUT, State.COMPLETE, State.FAILED)


@dataclass(frozen=True)
class Verdict:
    """One poll's answer: the state, the progress, and what went wrong so far."""

    state: State
    processed: int = 0
    dropped: int = 0
    #: Seconds from the last stage's first output to now (or to the end); None before it.
    streaming_s: float | None = None
    problems: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()

    @property
    def final(self) -> bool:
        return self.state in FINAL


@dataclass(frozen=True)
class Timeouts:
    """Seconds the supervisor waits for each thing before it gives up on it."""

    #: the pipeline graph coming up (the recorder's and the stages' subscriptions)
    ready: float = 60.0
    #: the last stage's ``samples_processed`` not moving while the input plays
    stall: float = 30.0
    #: a graph whose node died stopping its other nodes
    stop: float = 60.0
    #: the nodes that end by themselves ending after the last sample was processed
    drain: float = 30.0


def judge_exit(on_exit: str, code: int | None, *, running: bool,
               killed_on_purpose: bool = False) -> str | None:
    """The one exit-code policy: ``"problem"`` (the run fails), ``"warning"`` or None.

    Args:
        on_exit: The node's launch policy (``"fail"``, ``"shutdown"`` or ``"ignore"``).
        code: Its exit code (None: still running; negative: killed by that signal).
        running: Whether the run was still going (before the end) when it exited; after
            the end, the nodes are stopped on purpose and only a non-zero code counts.
        killed_on_purpose: It was SIGKILLed because another node failed (``fail_fast``).
    """
    if code is None or (killed_on_purpose and code == -signal.SIGKILL):
        return None
    ended_well = code == 0 and (not running or on_exit == "shutdown")
    if ended_well:
        return None
    return "warning" if on_exit == "ignore" else "problem"


@dataclass
class _Watched:
    graph: Graph
    view: GraphView


@dataclass
class _Progress:
    """What the supervisor remembers between polls."""

    last_processed: int = -1
    last_change: float = 0.0
    first_output: float | None = None
    ended: float | None = None
    stopping_since: float | None = None
    drain_since: float | None = None
    warnings: dict[str, str] = field(default_factory=dict)  # per node, the first one


class RunSupervisor:
    """Follows one live run; see the module docstring.

    Args:
        samples: Input samples the run must process.
        last_stage: ``diagnostic_name`` of the last stage (the run follows its
            ``samples_processed``); ``last_stage_label`` names it in messages.
        monitor: The stages' diagnostics.
        ready: Whether the pipeline graph is up (its subscriptions discovered).
        per_sample: Topics with one message per input sample (checked by :meth:`conclude`).
        clock: Monotonic seconds (injected: the tests' clock is a fake).
        timeouts: See :class:`Timeouts`.
    """

    def __init__(self, samples: int, last_stage: str, monitor: MonitorView, *,
                 ready: Callable[[], bool], per_sample: Sequence[str] = (),
                 last_stage_label: str | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 timeouts: Timeouts = Timeouts()) -> None:
        self.samples = int(samples)
        self.last_stage = last_stage
        self.label = last_stage_label or last_stage
        self.monitor = monitor
        self.per_sample = list(per_sample)
        self.timeouts = timeouts
        self._ready = ready
        self._clock = clock
        self._graphs: list[_Watched] = []
        self._input_started = False
        self._interrupted = False
        self.started = clock()
        self._p = _Progress(last_change=self.started)
        self._last: Verdict = Verdict(State.STARTING)

    # -- what the caller tells the supervisor ------------------------------------------------

    def watch(self, graph: Graph, view: GraphView) -> None:
        """Supervise the nodes of a started graph."""
        self._graphs.append(_Watched(graph, view))

    def input_started(self, graph: Graph, view: GraphView) -> None:
        """The input graph (the player) was started after :attr:`State.READY`."""
        self.watch(graph, view)
        self._input_started = True
        self._p.last_change = self._clock()  # the stall clock starts with the input

    def interrupt(self) -> None:
        """The user interrupted the run (Ctrl-C): the next poll fails it."""
        self._interrupted = True

    # -- the verdict -------------------------------------------------------------------------

    @property
    def wall_s(self) -> float:
        """Seconds from the supervisor's start to the end of the run (or to now)."""
        return (self._p.ended if self._p.ended is not None else self._clock()) - self.started

    def poll(self) -> Verdict:
        """The run's state now. After a final state it returns that verdict again."""
        if self._last.final:
            return self._last
        now = self._clock()
        processed = self.monitor.processed(self.last_stage)
        if processed and self._p.first_output is None:
            self._p.first_output = now
        self._note_ignored_exits(processed)
        state, problems = self._decide(now, processed)
        if (state in FINAL or state is State.DRAINING) and self._p.ended is None:
            self._p.ended = now  # the run's wall and streaming times end here
        self._last = Verdict(state, processed, self.monitor.dropped(), self._streaming(now),
                             tuple(problems), tuple(self._p.warnings.values()))
        return self._last

    def conclude(self, results: Sequence[GraphResult], counts: Mapping[str, int] | None,
                 bag: str = "the run's bag") -> Verdict:
        """The run's final verdict, once its graphs are stopped: the last poll's problems,
        the exit codes judged by :func:`judge_exit`, and the recorded bag's per-sample
        counts (``counts`` None: ``bag`` was not finished)."""
        last = self._last
        problems = list(last.problems)
        failed = bool(problems) or last.state is not State.COMPLETE
        failed_nodes = {r.failed_node for r in results}
        policies = {n.name: n.on_exit for w in self._graphs for n in w.graph.nodes}
        for result in results:
            for name, code in result.exit_codes.items():
                verdict = judge_exit(policies.get(name, "fail"), code, running=False,
                                     killed_on_purpose=failed and name not in failed_nodes)
                if verdict == "problem":
                    problems.append(f"{name} exited with code {code}")
                elif verdict == "warning":
                    self._warn(name, f"{name} exited with code {code} while the run stopped "
                                     "(on_exit: ignore; the run does not depend on it)")
        if counts is None:
            problems.append(f"{bag}: no finished bag (recorder did not close it)")
        else:
            for topic in self.per_sample:
                if counts.get(topic, 0) != self.samples:
                    problems.append(f"{topic}: {counts.get(topic, 0)} of {self.samples} "
                                    "samples recorded")
        state = State.FAILED if problems else State.COMPLETE
        self._last = Verdict(state, last.processed, last.dropped, last.streaming_s,
                             tuple(problems), tuple(self._p.warnings.values()))
        return self._last

    # -- internals ---------------------------------------------------------------------------

    def _decide(self, now: float, processed: int) -> tuple[State, list[str]]:
        """The state and its problems, the checks in order of precedence."""
        if self._interrupted:
            return State.FAILED, [f"interrupted at {processed}/{self.samples} samples"]
        errors = self.monitor.errors()
        if errors:
            return State.FAILED, [f"{name.split(':')[0]}: {message}" for name, message in errors]
        if processed >= self.samples and self._input_started:
            return self._drain(now), []
        died = self._required_death(now)
        if died is not None:
            return died
        if not self._input_started:
            if self._ready():
                return State.READY, []
            if now - self.started > self.timeouts.ready:
                return State.TIMED_OUT, [
                    f"the pipeline did not come up within {self.timeouts.ready:g} s (recorder "
                    "and stage subscriptions not discovered)"]
            return State.STARTING, []
        if processed != self._p.last_processed:
            self._p.last_processed, self._p.last_change = processed, now
        elif now - self._p.last_change > self.timeouts.stall:
            return State.FAILED, [f"no progress for {self.timeouts.stall:g} s at "
                                  f"{processed}/{self.samples} samples processed by "
                                  f"{self.label}"]
        return State.RUNNING, []

    def _required_death(self, now: float) -> tuple[State, list[str]] | None:
        """FAILED when a graph ended badly, STOPPING while a graph whose required node died
        stops its other nodes, None when every required node runs (or ended as it should)."""
        for w in self._graphs:
            result = w.view.result
            if result is not None and not result.ok:
                who = (f"node '{result.failed_node}'" if result.failed_node
                       else f"graph '{w.graph.name}'")
                return State.FAILED, [f"{who} stopped: {result.reason}"]
        for w in self._graphs:
            if w.view.result is not None:
                continue  # ended as designed (the player finished)
            for node in w.graph.nodes:
                code = w.view.exit_code(node.name)
                if judge_exit(node.on_exit, code, running=True) != "problem":
                    continue
                if self._p.stopping_since is None:
                    self._p.stopping_since = now
                if now - self._p.stopping_since > self.timeouts.stop:
                    return State.FAILED, [
                        f"node '{node.name}' died ({describe_exit(code)}) and graph "
                        f"'{w.graph.name}' did not stop within {self.timeouts.stop:g} s"]
                return State.STOPPING, []
        return None

    def _drain(self, now: float) -> State:
        """DRAINING until the nodes that end by themselves have ended (or the drain timeout
        passed), then COMPLETE. Whatever they end with is judged by :meth:`conclude`."""
        if self._p.drain_since is None:
            self._p.drain_since = now
        still = [n for w in self._graphs for n in w.graph.nodes
                 if n.on_exit == "shutdown" and w.view.exit_code(n.name) is None]
        if still and now - self._p.drain_since <= self.timeouts.drain:
            return State.DRAINING
        return State.COMPLETE

    def _note_ignored_exits(self, processed: int) -> None:
        """A warning for each ignored node that exited before the end."""
        for w in self._graphs:
            for node in w.graph.nodes:
                if node.on_exit != "ignore" or node.name in self._p.warnings:
                    continue
                code = w.view.exit_code(node.name)
                if judge_exit(node.on_exit, code, running=True) == "warning":
                    self._warn(node.name, f"{node.name} exited ({describe_exit(code)}) at "
                                          f"{processed}/{self.samples} samples (on_exit: "
                                          "ignore; the run does not depend on it)")

    def _warn(self, node: str, message: str) -> None:
        self._p.warnings.setdefault(node, message)

    def _streaming(self, now: float) -> float | None:
        if self._p.first_output is None:
            return None
        return (self._p.ended if self._p.ended is not None else now) - self._p.first_output
