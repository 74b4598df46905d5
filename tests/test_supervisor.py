"""The live run's supervisor, every branch with fakes: a fake clock, fake diagnostics and fake
graph runs (no ROS, no process, no sleep)."""

from __future__ import annotations

import signal
from dataclasses import dataclass, field

import pytest

from arm_bringup.supervisor import RunSupervisor, State, Timeouts, judge_exit
from arm_rostools.launch import Graph, GraphResult, NodeSpec

N = 100
LAST = "impedance: stage"
PER_SAMPLE = ["/in", "/out"]


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


@dataclass
class Monitor:
    done: int = 0
    drops: int = 0
    errs: list[tuple[str, str]] = field(default_factory=list)

    def processed(self, name: str) -> int:
        assert name == LAST  # the run follows the last stage only
        return self.done

    def dropped(self) -> int:
        return self.drops

    def errors(self) -> list[tuple[str, str]]:
        return list(self.errs)


@dataclass
class Run:
    """A started graph as the supervisor sees it."""

    codes: dict[str, int | None] = field(default_factory=dict)
    result: GraphResult | None = None

    def exit_code(self, name: str) -> int | None:
        return self.codes.get(name)


PIPELINE_GRAPH = Graph([NodeSpec("recorder", module="m", stop_last=True),
                        NodeSpec("arm_ik", module="m"), NodeSpec("arm_impedance", module="m"),
                        NodeSpec("foxglove", module="m", on_exit="ignore")], name="arm run")
PLAYER_GRAPH = Graph([NodeSpec("player", module="m", on_exit="shutdown")],
                     name="arm run player")


class Fixture:
    """A supervisor over a started pipeline graph, ready or not as ``up`` says."""

    def __init__(self, timeouts: Timeouts | None = None) -> None:
        self.clock, self.monitor, self.up = Clock(), Monitor(), False
        self.pipeline, self.player = Run(), Run()
        self.sup = RunSupervisor(N, LAST, self.monitor, ready=lambda: self.up,
                                 per_sample=PER_SAMPLE, last_stage_label="arm_impedance",
                                 clock=self.clock, timeouts=timeouts or Timeouts())
        self.sup.watch(PIPELINE_GRAPH, self.pipeline)

    def start(self):
        """Up, the player started, the first samples through."""
        self.up = True
        assert self.sup.poll().state is State.READY
        self.sup.input_started(PLAYER_GRAPH, self.player)
        self.clock.now += 1.0
        self.monitor.done = 10
        v = self.sup.poll()
        assert v.state is State.RUNNING and v.processed == 10
        return v

    def finish_playing(self):
        self.monitor.done = N
        self.player.codes["player"] = 0
        self.player.result = GraphResult(0, "node 'player' finished", exit_codes={"player": 0})


def _stopped(failed_node=None, **codes) -> GraphResult:
    base = {"recorder": 0, "arm_ik": 0, "arm_impedance": 0, "foxglove": 0}
    base.update(codes)
    return GraphResult(0, "run complete", failed_node, base)


PLAYER_DONE = GraphResult(0, "node 'player' finished", exit_codes={"player": 0})


def test_the_policy_table():
    # before the end: only a shutdown node may end, with 0; an ignored one is a warning
    assert judge_exit("fail", None, running=True) is None
    assert judge_exit("fail", 0, running=True) == "problem"
    assert judge_exit("shutdown", 0, running=True) is None
    assert judge_exit("shutdown", 2, running=True) == "problem"
    assert judge_exit("ignore", 1, running=True) == "warning"
    assert judge_exit("ignore", 0, running=True) == "warning"
    # after the end: a non-zero code, unless a failure killed the node on purpose
    assert judge_exit("fail", 0, running=False) is None
    assert judge_exit("fail", 1, running=False) == "problem"
    assert judge_exit("fail", -signal.SIGKILL, running=False) == "problem"
    assert judge_exit("fail", -signal.SIGKILL, running=False, killed_on_purpose=True) is None
    assert judge_exit("ignore", 1, running=False) == "warning"
    assert judge_exit("ignore", 0, running=False) is None


def test_all_samples_through_drains_the_player_and_completes():
    f = Fixture()
    f.start()
    f.clock.now += 4.0
    f.monitor.done = N
    v = f.sup.poll()
    assert v.state is State.DRAINING and not v.final
    assert v.streaming_s == pytest.approx(4.0)
    f.clock.now += 2.0  # the player takes its last acknowledgements
    assert f.sup.poll().state is State.DRAINING
    f.finish_playing()
    v = f.sup.poll()
    assert v.state is State.COMPLETE and v.final and not v.problems
    # the run ended when the last sample was through, not when the player left
    assert v.streaming_s == pytest.approx(4.0) and f.sup.wall_s == pytest.approx(5.0)
    assert f.sup.poll() is v  # final: the same verdict again
    end = f.sup.conclude([PLAYER_DONE, _stopped()], {"/in": N, "/out": N})
    assert end.state is State.COMPLETE and not end.problems and not end.warnings


def test_a_player_that_does_not_leave_is_given_the_drain_timeout():
    f = Fixture(Timeouts(drain=30.0))
    f.start()
    f.monitor.done = N
    assert f.sup.poll().state is State.DRAINING
    f.clock.now += 30.5
    assert f.sup.poll().state is State.COMPLETE


def test_a_required_node_that_dies_stops_the_input_then_fails_naming_it():
    f = Fixture()
    f.start()
    f.pipeline.codes["arm_ik"] = -signal.SIGKILL  # the graph is still stopping the others
    v = f.sup.poll()
    assert v.state is State.STOPPING and not v.final
    f.pipeline.result = GraphResult(1, "node 'arm_ik' died unexpectedly (killed by SIGKILL)",
                                    failed_node="arm_ik")
    v = f.sup.poll()
    assert v.state is State.FAILED
    assert v.problems == ("node 'arm_ik' stopped: node 'arm_ik' died unexpectedly (killed by "
                          "SIGKILL)",)
    # fail_fast killed the other stage on purpose: not a second problem; the dead one is
    end = f.sup.conclude([GraphResult(0, "run complete", exit_codes={"player": -signal.SIGKILL}),
                          _stopped("arm_ik", arm_ik=-signal.SIGKILL,
                                   arm_impedance=-signal.SIGKILL)],
                         {"/in": N, "/out": 10})
    assert end.problems == (v.problems[0], "arm_ik exited with code -9",
                            "/out: 10 of 100 samples recorded")


def test_a_graph_that_does_not_stop_after_a_death_fails_after_the_stop_timeout():
    f = Fixture(Timeouts(stop=60.0, stall=1000.0))
    f.start()
    f.pipeline.codes["recorder"] = 1
    assert f.sup.poll().state is State.STOPPING
    f.clock.now += 61.0
    v = f.sup.poll()
    assert v.state is State.FAILED
    assert v.problems == ("node 'recorder' died (exit code 1) and graph 'arm run' did not "
                          "stop within 60 s",)


def test_a_player_that_fails_fails_the_run():
    f = Fixture()
    f.start()
    f.player.codes["player"] = 3
    assert f.sup.poll().state is State.STOPPING
    f.player.result = GraphResult(1, "node 'player' died unexpectedly (exit code 3)",
                                  failed_node="player", exit_codes={"player": 3})
    v = f.sup.poll()
    assert v.state is State.FAILED
    assert v.problems == ("node 'player' stopped: node 'player' died unexpectedly (exit code "
                          "3)",)


def test_a_stage_reporting_error_fails_the_run_at_once():
    f = Fixture()
    f.start()
    f.monitor.errs = [("arm_ik: inverse kinematics", "sample 12: beyond the arm's reach")]
    v = f.sup.poll()
    assert v.state is State.FAILED
    assert v.problems == ("arm_ik: sample 12: beyond the arm's reach",)


def test_an_ignored_node_dying_before_the_end_is_a_warning_not_a_failure():
    f = Fixture()
    f.start()
    f.pipeline.codes["foxglove"] = 1  # the viewer's port was taken, or it crashed
    v = f.sup.poll()
    assert v.state is State.RUNNING and not v.problems
    assert v.warnings == ("foxglove exited (exit code 1) at 10/100 samples (on_exit: ignore; "
                          "the run does not depend on it)",)
    f.finish_playing()
    assert f.sup.poll().state is State.COMPLETE
    end = f.sup.conclude([PLAYER_DONE, _stopped(foxglove=1)], {"/in": N, "/out": N})
    assert end.state is State.COMPLETE and not end.problems
    assert end.warnings == v.warnings  # one line per node: the first one


def test_an_ignored_node_crashing_as_the_run_stops_is_a_warning_not_a_failure():
    """The Foxglove bridge exiting 1 when its last client disconnects, at the end."""
    f = Fixture()
    f.start()
    f.finish_playing()
    assert f.sup.poll().state is State.COMPLETE
    end = f.sup.conclude([PLAYER_DONE, _stopped(foxglove=1)], {"/in": N, "/out": N})
    assert end.state is State.COMPLETE and not end.problems
    assert end.warnings == ("foxglove exited with code 1 while the run stopped (on_exit: "
                            "ignore; the run does not depend on it)",)


def test_a_required_node_with_a_bad_code_at_the_stop_fails_a_complete_run():
    f = Fixture()
    f.start()
    f.finish_playing()
    assert f.sup.poll().state is State.COMPLETE
    end = f.sup.conclude([PLAYER_DONE, _stopped(recorder=-signal.SIGSEGV)], {"/in": N, "/out": N})
    assert end.state is State.FAILED and end.problems == ("recorder exited with code -11",)


def test_stalled_progress_fails_after_the_stall_timeout():
    f = Fixture(Timeouts(stall=30.0))
    f.start()
    f.clock.now += 29.0
    assert f.sup.poll().state is State.RUNNING
    f.monitor.done = 20  # progress moves the stall clock
    f.clock.now += 29.0
    assert f.sup.poll().state is State.RUNNING
    f.clock.now += 30.5
    v = f.sup.poll()
    assert v.state is State.FAILED
    assert v.problems == ("no progress for 30 s at 20/100 samples processed by arm_impedance",)


def test_the_stall_clock_starts_with_the_input():
    """A slow start-up is the ready timeout's business, not the stall's."""
    f = Fixture(Timeouts(stall=30.0, ready=60.0))
    f.clock.now += 50.0
    assert f.sup.poll().state is State.STARTING
    f.up = True
    assert f.sup.poll().state is State.READY
    f.sup.input_started(PLAYER_GRAPH, f.player)
    assert f.sup.poll().state is State.RUNNING


def test_a_graph_that_does_not_come_up_times_out():
    f = Fixture(Timeouts(ready=60.0))
    assert f.sup.poll().state is State.STARTING
    f.clock.now += 60.5
    v = f.sup.poll()
    assert v.state is State.TIMED_OUT and v.final
    assert v.problems == ("the pipeline did not come up within 60 s (recorder and stage "
                          "subscriptions not discovered)",)


def test_a_node_dying_during_start_up_fails_before_any_input():
    f = Fixture()
    f.pipeline.result = GraphResult(1, "node 'recorder' died unexpectedly (exit code 2)",
                                    failed_node="recorder")
    v = f.sup.poll()
    assert v.state is State.FAILED and v.streaming_s is None
    assert v.problems == ("node 'recorder' stopped: node 'recorder' died unexpectedly (exit "
                          "code 2)",)


def test_an_interrupted_run_fails_saying_how_far_it_got():
    f = Fixture()
    f.start()
    f.sup.interrupt()
    v = f.sup.poll()
    assert v.state is State.FAILED and v.problems == ("interrupted at 10/100 samples",)


def test_samples_lost_or_no_bag_fail_a_complete_run():
    f = Fixture()
    f.start()
    f.finish_playing()
    assert f.sup.poll().state is State.COMPLETE
    lost = f.sup.conclude([PLAYER_DONE, _stopped()], {"/in": N, "/out": N - 1})
    assert lost.state is State.FAILED and lost.problems == ("/out: 99 of 100 samples recorded",)
    f2 = Fixture()
    f2.start()
    f2.finish_playing()
    f2.sup.poll()
    none = f2.sup.conclude([PLAYER_DONE, _stopped()], None, bag="runs/x")
    assert none.problems == ("runs/x: no finished bag (recorder did not close it)",)


def test_progress_and_drops_are_reported_while_running():
    f = Fixture()
    f.start()
    f.clock.now += 2.0
    f.monitor.done, f.monitor.drops = 50, 3
    v = f.sup.poll()
    assert (v.processed, v.dropped, v.streaming_s) == (50, 3, pytest.approx(2.0))
