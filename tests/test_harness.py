"""Test harness (arm_rostools.testing): launch a live graph, wait, collect, always tear down.

The graph is two small ROS nodes from tests/ros_helpers: token_talker publishes JointState
with a per-run token in header.frame_id, relay republishes it with doubled positions.
"""

import re
import threading
import time
import uuid
from pathlib import Path

import pytest
from sensor_msgs.msg import JointState

from arm_rostools.launch import Graph, NodeSpec
from arm_rostools.testing import (
    GraphFailed,
    HarnessError,
    Topic,
    WaitTimeout,
    graph_fixture,
    launch_graph,
)

HELPERS = Path(__file__).parent / "ros_helpers"
JS = "/test/joint_states"
RELAYED = "/test/relayed"
TOPICS = [(JS, JointState), Topic(RELAYED, subscribers=False)]


def talker_relay(token: str, rate_hz: float = 100.0) -> Graph:
    return Graph(name=f"talker-relay-{token}", nodes=[
        NodeSpec("talker", script=str(HELPERS / "token_talker.py"),
                 parameters={"token": token, "rate_hz": rate_hz}),
        NodeSpec("relay", script=str(HELPERS / "relay.py")),
    ])


def gone(pid: int) -> bool:
    return not Path(f"/proc/{pid}").exists()


def eventually(get, expected, timeout=15.0):
    """Node names behind endpoints are discovered after the endpoints (sometimes ~3 s later,
    see arm_rostools.inspect.probe.DEFAULT_SPIN_TIME) and no event announces them: poll."""
    deadline = time.monotonic() + timeout
    while (value := get()) != expected and time.monotonic() < deadline:
        time.sleep(0.05)
    assert value == expected


def test_message_types_are_classes_or_names():
    """One lookup (arm_rostools.msgtypes) behind the harness; a bad name is a ValueError."""
    from arm_rostools.testing.collector import message_type

    assert message_type(JointState) is JointState
    assert message_type("sensor_msgs/msg/JointState") is JointState
    assert message_type("sensor_msgs/JointState") is JointState
    with pytest.raises(ValueError, match="'no_such_pkg/msg/X' is not installed"):
        message_type("no_such_pkg/msg/X")
    with pytest.raises(ValueError, match="malformed message type 'JointState'"):
        message_type("JointState")


def assert_talker_messages(msgs, token):
    assert msgs, "no messages"
    secs = [m.header.stamp.sec for m in msgs]
    assert secs == list(range(secs[0], secs[0] + len(secs))), "lost or reordered (reliable QoS)"
    for m in msgs:
        n = m.header.stamp.sec
        assert m.header.frame_id == token
        assert list(m.name) == [f"j{i}" for i in range(7)]
        assert list(m.position) == [n + 0.125 * i for i in range(7)]
        assert list(m.velocity) == [-float(n)] * 7


def assert_relayed_messages(msgs, token):
    assert msgs, "no messages"
    for m in msgs:
        n = m.header.stamp.sec
        assert m.header.frame_id == token
        assert list(m.position) == [2.0 * (n + 0.125 * i) for i in range(7)]
        assert list(m.velocity) == []


def run_and_collect(token: str, count: int = 30) -> dict:
    """One complete harness run; returns what the test checks afterwards."""
    with launch_graph(talker_relay(token), wait_for_topics=TOPICS, timeout=60) as g:
        # the wait guarantees: the talker publishes, the relay subscribes, the collector is
        # matched on both topics
        assert g.collector.publishers(JS) and g.collector.subscribers(JS)
        assert g.collector.matched_publishers(JS) == 1
        eventually(lambda: {i.node_name for i in g.collector.publishers(JS)}, {"talker"})
        eventually(lambda: {i.node_name for i in g.collector.subscribers(JS)}, {"relay"})
        js = g.collector.wait_for(JS, count, timeout=30)
        relayed = g.collector.wait_for(RELAYED, count, timeout=30)
        pids = dict(g.pids)
        assert sorted(g.processes_alive()) == sorted(pids.values())
    return {"handle": g, "js": js, "relayed": relayed, "pids": pids, "domain": g.domain_id}


@pytest.mark.ros
def test_graph_is_launched_collected_and_torn_down():
    token = uuid.uuid4().hex
    out = run_and_collect(token)
    assert_talker_messages(out["js"], token)
    assert_relayed_messages(out["relayed"], token)
    g = out["handle"]
    # nothing left behind: the node processes and their groups are gone, and reaped
    assert g.processes_alive() == []
    assert all(gone(pid) for pid in out["pids"].values())
    assert g.result is not None and g.result.ok
    assert g.collector.closed and not g.collector.context.ok()


@pytest.mark.ros
def test_two_runs_in_parallel_do_not_cross_talk():
    tokens = [uuid.uuid4().hex for _ in range(2)]
    results, errors = {}, []

    def worker(token):
        try:
            results[token] = run_and_collect(token, count=40)
        except BaseException as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(t,)) for t in tokens]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=180)
    assert not errors, errors
    assert results[tokens[0]]["domain"] != results[tokens[1]]["domain"]
    for token, out in results.items():
        # each run saw only its own talker: every message carries its own token
        assert {m.header.frame_id for m in out["js"] + out["relayed"]} == {token}
        assert_talker_messages(out["js"], token)
        assert_relayed_messages(out["relayed"], token)
        assert out["handle"].processes_alive() == []
        assert all(gone(pid) for pid in out["pids"].values())


@pytest.mark.ros
def test_teardown_happens_when_the_test_body_fails():
    with pytest.raises(ZeroDivisionError):
        with launch_graph(talker_relay("boom"), wait_for_topics=TOPICS, timeout=60) as g:
            pids = list(g.pids.values())
            assert all(not gone(pid) for pid in pids)
            raise ZeroDivisionError("the test body fails")
    assert g.processes_alive() == []
    assert all(gone(pid) for pid in pids)
    assert g.collector.closed


@pytest.mark.ros
def test_topic_that_never_appears_times_out_naming_it():
    # the talker's topic is waited for first, with a generous timeout: the short one below
    # then only ever runs out on the missing topic, however slowly the nodes start
    with launch_graph(talker_relay("t"), wait_for_topics=[(JS, JointState)], timeout=60) as g:
        with pytest.raises(WaitTimeout) as info:
            g.wait_for_topics([(JS, JointState), "/never/there"], timeout=2)
    assert g.processes_alive() == []
    message = str(info.value)
    assert "'/never/there': no publisher" in message
    assert "/test/joint_states" in message  # the topics that were seen are listed
    assert "'/test/joint_states'" not in message.split("(topics seen")[0]  # that one was ready


@pytest.mark.ros
def test_a_node_dying_during_the_wait_fails_fast_naming_it():
    graph = Graph(name="dies-early", nodes=[
        NodeSpec("talker", script=str(HELPERS / "token_talker.py")),
        NodeSpec("crasher", script=str(HELPERS / "crasher.py"),
                 parameters={"crash_after": 0.5, "exit_code": 4}),
    ])
    lines = []
    with pytest.raises(GraphFailed) as info:  # not WaitTimeout: the wait ends at the crash
        with launch_graph(graph, wait_for_topics=["/never/there"], timeout=120,
                          sink=lambda name, stream, line: lines.append(line)):
            pass
    message = str(info.value)
    assert "node 'crasher' died unexpectedly (exit code 4)" in message
    assert "crasher: crashing now" in message  # its last output is quoted
    pids = [int(m.group(1)) for m in map(re.compile(r"started '\w+' \(pid (\d+)\)").search,
                                           lines) if m]
    assert len(pids) == 2 and all(gone(pid) for pid in pids)


@pytest.mark.ros
def test_a_node_dying_during_the_test_aborts_waits():
    from std_msgs.msg import String

    graph = Graph(name="dies-later", nodes=[
        NodeSpec("talker", script=str(HELPERS / "token_talker.py")),
        # crashes when the test tells it to (not after a delay that start-up could outlast)
        NodeSpec("crasher", script=str(HELPERS / "crasher.py"),
                 parameters={"trigger_topic": "/test/crash", "crash_after": 0.0}),
    ])
    with launch_graph(graph, wait_for_topics=["/test/crasher", (JS, JointState)], timeout=60,
                      require_subscribers=False, check_exit=False) as g:
        assert g.collector.wait_for("/test/crasher", 1, timeout=30)[0].data == "alive"
        # the collector's own spin thread publishes the trigger until the crasher has it
        trigger = g.collector.node.create_publisher(String, "/test/crash", 10)
        g.collector.node.create_timer(0.05, lambda: trigger.publish(String(data="now")))
        with pytest.raises(GraphFailed, match="node 'crasher' died unexpectedly"):
            g.collector.wait_for(JS, count=10**9, timeout=120)  # ended by the crash
        assert g.result.failed_node == "crasher"
        assert g.result.exit_codes["crasher"] == 3
        assert g.processes_alive() == []  # the launcher stopped the talker already


@pytest.mark.ros
def test_leaving_the_block_after_a_crash_raises():
    from std_msgs.msg import String

    graph = Graph(name="dies-in-body", nodes=[
        # crashes once the test body tells it to: a fixed delay raced start-up and discovery,
        # and under load the crash came during the wait, before the block was entered
        NodeSpec("crasher", script=str(HELPERS / "crasher.py"),
                 parameters={"trigger_topic": "/test/crash", "crash_after": 0.0}),
    ])
    with pytest.raises(GraphFailed, match="crasher"):
        with launch_graph(graph, wait_for_topics=["/test/crasher"], timeout=60,
                          require_subscribers=False) as g:
            trigger = g.collector.node.create_publisher(String, "/test/crash", 10)
            g.collector.node.create_timer(0.05, lambda: trigger.publish(String(data="now")))
            while g.result is None:
                g.run.wait(timeout=0.2)
    assert g.processes_alive() == []


@pytest.mark.ros
def test_wait_for_a_topic_that_is_not_collected_is_an_error():
    with launch_graph(talker_relay("x"), wait_for_topics=[Topic(JS, collect=False)],
                      timeout=60) as g:
        with pytest.raises(HarnessError, match="is not collected"):
            g.collector.wait_for(JS, 1, timeout=1)
        assert g.collector.messages(JS) == []


FIXTURE_TOKEN = uuid.uuid4().hex
launched = graph_fixture(lambda: talker_relay(FIXTURE_TOKEN), TOPICS, timeout=60)


@pytest.mark.ros
def test_pytest_fixture_factory(launched):
    msgs = launched.collector.wait_for(RELAYED, 5, timeout=30)
    assert_relayed_messages(msgs, FIXTURE_TOKEN)
    eventually(lambda: sorted(launched.collector.node_names()), ["/relay", "/talker"])


# --------------------------------------------------------------------------------------------
# The project's own nodes: trace player + MCAP recorder (issue 3, "Harness test")

COLLECTIVE = "/inceptor/collective"


def _collective_bag(path: Path, run: int, n: int = 400, period_ms: float = 5.0) -> list[bytes]:
    """A bag of ``n`` collective samples whose stamps and angles are unique to ``run``."""
    from arm_pipeline.codecs import collective
    from arm_rostools.bags import BagWriter, make_profile

    t0 = (1_700_000_000 + 1000 * run) * 1_000_000_000
    payloads = []
    with BagWriter(path) as writer:
        writer.add_topic(COLLECTIVE, collective.MSG_TYPE, [make_profile(depth=1000)])
        for k in range(n):
            stamp = t0 + int(k * period_ms * 1e6)
            data = collective.encode(collective.CollectiveSample(
                stamp, 0.25 + 0.01 * run + 1e-4 * k, 0.01 * k, -0.1 * run))
            writer.write(COLLECTIVE, data, stamp)
            payloads.append(data)
    return payloads


def player_recorder_run(tmp: Path, run: int) -> dict:
    from trajectory_msgs.msg import JointTrajectory

    payloads = _collective_bag(tmp / f"in_{run}", run)
    graph = Graph(name=f"replay-{run}", nodes=[
        # waits until the recorder and the collector are matched, plays at rate 1, exits 0:
        # the end of the graph
        NodeSpec("player", module="arm_rostools.play", on_exit="shutdown",
                 parameters={"bag": str(tmp / f"in_{run}"), "wait_for_subscribers": 2,
                             "wait_for_subscribers_timeout": 60.0}),
        # the recorder's command line takes no --ros-args: keep its own node name
        NodeSpec("recorder", module="arm_rostools.record", rename=False,
                 args=[COLLECTIVE, "-o", str(tmp / f"out_{run}")]),
    ])
    with launch_graph(graph, [Topic(COLLECTIVE, JointTrajectory, raw=True)], timeout=60) as g:
        eventually(lambda: {i.node_name for i in g.collector.subscribers(COLLECTIVE)},
                   {"arm_recorder"})
        got = g.collector.wait_for(COLLECTIVE, len(payloads), timeout=60)
        result = g.run.wait(timeout=60)  # the player finishing stops the recorder (SIGINT)
        pids = dict(g.pids)
    return {"handle": g, "payloads": payloads, "got": [bytes(m) for m in got],
            "result": result, "pids": pids, "out": tmp / f"out_{run}"}


@pytest.mark.ros
def test_player_and_recorder_twice_in_parallel(tmp_path):
    from arm_rostools.bags import BagReader

    outs, errors = {}, []

    def worker(run):
        try:
            outs[run] = player_recorder_run(tmp_path, run)
        except BaseException as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(run,)) for run in (1, 2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=240)
    assert not errors, errors
    assert outs[1]["handle"].domain_id != outs[2]["handle"].domain_id
    assert not set(outs[1]["payloads"]) & set(outs[2]["payloads"])  # distinguishable runs
    for _run, out in outs.items():
        assert out["result"] is not None, "the player did not finish"
        assert out["result"].ok and out["result"].reason == "node 'player' finished"
        assert out["result"].escalated == {}  # the recorder finished on SIGINT
        # the collector saw exactly this run's samples, in order, byte-identical
        assert out["got"] == out["payloads"]
        # and so did the recorder
        with BagReader(out["out"]) as bag:
            recorded = [m.data for m in bag.messages()]
        assert recorded == out["payloads"]
        assert out["handle"].processes_alive() == []
        assert all(gone(pid) for pid in out["pids"].values())


@pytest.mark.ros
def test_yaml_graph_with_namespace_remappings_and_parameters(tmp_path):
    """A graph file: parameters reach the node, remappings and namespaces apply."""
    token = uuid.uuid4().hex
    path = tmp_path / "graph.yaml"
    path.write_text(f"""\
name: remapped
nodes:
  - name: speaker
    namespace: /lab
    script: {HELPERS / 'token_talker.py'}
    parameters: {{token: "{token}", rate_hz: 40.0}}
    remappings: {{/test/joint_states: /lab/js}}
  - name: relay
    script: {HELPERS / 'relay.py'}
    remappings: ["/test/joint_states:=/lab/js", "/test/relayed:=/lab/relayed"]
""")
    with launch_graph(path, [("/lab/js", JointState), Topic("/lab/relayed", JointState,
                                                           subscribers=False)],
                      timeout=60) as g:
        relayed = g.collector.wait_for("/lab/relayed", 10, timeout=30)
        js = g.collector.wait_for("/lab/js", 10, timeout=30)
        eventually(lambda: sorted(g.collector.node_names()), ["/lab/speaker", "/relay"])
        assert any(f"token={token!r} rate_hz=40.0" in line for line in g.output("speaker"))
    assert_talker_messages(js, token)
    assert_relayed_messages(relayed, token)
    assert g.processes_alive() == []


def test_a_topic_that_delivered_before_the_graph_ended_counts_as_ready():
    """A short replay can finish (and end its graph) before the harness polls: the messages
    the collector already holds prove the topic was ready; a topic that delivered nothing
    is still reported."""
    from types import SimpleNamespace

    from arm_rostools.testing.harness import LaunchedGraph

    class FakeCollector:
        def __init__(self, counts):
            self.counts = counts

        def subscribe(self, *args, **kwargs):
            pass

        def subscribed(self, name):
            return True

        def count(self, name):
            return self.counts.get(name, 0)

        def publishers(self, name):
            return []  # the publisher is gone with its graph

        def subscribers(self, name):
            return []

    ended = SimpleNamespace(result=SimpleNamespace(reason="node 'player' finished",
                                                   failed_node=None),
                            graph=SimpleNamespace(name="replay"))
    g = LaunchedGraph(ended, FakeCollector({"/a": 3}), 7, require_subscribers=False)
    g.wait_for_topics([Topic("/a", "std_msgs/msg/String")], timeout=1.0)  # no exception
    g = LaunchedGraph(ended, FakeCollector({}), 7, require_subscribers=False)
    with pytest.raises(GraphFailed, match="before these topics were ready: /a"):
        g.wait_for_topics([Topic("/a", "std_msgs/msg/String")], timeout=1.0)
