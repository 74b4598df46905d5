"""Inspection tools (`arm topic list/echo/hz`, `arm node list`): formats and a live graph."""

import io
import subprocess
import sys
import uuid
from pathlib import Path

import pytest
import yaml
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String

from arm_rostools import inspect as it
from arm_rostools.errors import InspectError, RosToolsError, TopicNotFoundError
from arm_rostools.launch import Graph, NodeSpec
from arm_rostools.testing import Topic, graph_fixture

HELPERS = Path(__file__).parent / "ros_helpers"
JS = "/test/joint_states"
RELAYED = "/test/relayed"
RATE_HZ = 50.0
TOKEN = uuid.uuid4().hex


def joint_state(n: int, token: str = "tok") -> JointState:
    msg = JointState()
    msg.header.stamp.sec = n
    msg.header.frame_id = token
    msg.name = [f"j{i}" for i in range(2)]
    msg.position = [n + 0.125 * i for i in range(2)]
    return msg


# --------------------------------------------------------------------------------------------
# Formats (no ROS graph)


def test_echo_format_is_ros2_yaml():
    assert it.format_echo(joint_state(3)) == (
        "header:\n"
        "  stamp:\n"
        "    sec: 3\n"
        "    nanosec: 0\n"
        "  frame_id: tok\n"
        "name:\n"
        "- j0\n"
        "- j1\n"
        "position:\n"
        "- 3.0\n"
        "- 3.125\n"
        "velocity: []\n"
        "effort: []\n"
        "---\n")


def test_echo_format_nested_sequences_of_messages_and_quoting():
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label="rows", size=6, stride=36)]
    msg.data = [1e-05, -2.5]
    assert it.format_echo(msg) == (
        "layout:\n"
        "  dim:\n"
        "  - label: rows\n"
        "    size: 6\n"
        "    stride: 36\n"
        "  data_offset: 0\n"
        "data:\n"
        "- 1.0e-05\n"
        "- -2.5\n"
        "---\n")
    assert it.format_echo(String(data="yes")) == "data: 'yes'\n---\n"  # YAML-safe quoting


def test_echo_truncates_long_sequences_and_strings_like_ros2():
    msg = JointState()
    msg.position = [float(i) for i in range(200)]
    msg.header.frame_id = "x" * 300
    d = it.message_to_ordereddict(msg, truncate_length=128)
    assert d["position"] == [float(i) for i in range(128)] + ["..."]
    assert d["header"]["frame_id"] == "x" * 128 + "..."
    full = it.message_to_ordereddict(msg)
    assert len(full["position"]) == 200 and len(full["header"]["frame_id"]) == 300
    text = it.format_echo(msg, truncate_length=None, no_arr=True, no_str=True)
    assert "position: '<sequence type: double, length: 200>'" in text
    assert "frame_id: '<string length: <300>>'" in text


def test_field_selection():
    msg = joint_state(5, "abc")
    path = it.parse_field("header.frame_id")
    assert it.format_echo(it.select_field(msg, path)) == "abc\n---\n"
    assert it.format_echo(it.select_field(msg, it.parse_field("header.stamp.sec"))) == "5\n---\n"
    assert it.format_echo(it.select_field(msg, ["header", "stamp"])) == \
        "sec: 5\nnanosec: 0\n---\n"
    assert it.format_echo(it.select_field(msg, ["position"])) == "- 5.0\n- 5.125\n---\n"
    assert it.format_echo(it.select_field(msg, ["position", "1"])) == "5.125\n---\n"
    with pytest.raises(InspectError) as info:
        it.select_field(msg, ["header", "nope"], field="header.nope")
    assert str(info.value) == ("invalid field 'header.nope': header (std_msgs/msg/Header) has "
                               "no field or element 'nope'")
    with pytest.raises(InspectError, match="has no field or element '9'"):
        it.select_field(msg, ["position", "9"])
    with pytest.raises(InspectError, match="invalid field 'a..b'"):
        it.parse_field("a..b")
    it.check_field(JointState, ["position", "3"], "position.3")  # index: checked per message
    with pytest.raises(InspectError):
        it.check_field(JointState, ["stamp"], "stamp")


def test_hz_statistics_and_pacing_match_ros2():
    stats = it.HzStats(window=4)
    assert stats.report() is None and stats.stats() is None
    # intervals 10, 20, 10, 20, 30 ms; window 4 keeps the last four
    t = 1_000_000_000
    times = [t]
    for dt_ms in (10, 20, 10, 20, 30):
        times.append(times[-1] + dt_ms * 1_000_000)
    for x in times:
        stats.add(x)
    rep = stats.stats()
    assert rep.window == 4
    assert rep.rate == pytest.approx(1 / 0.020)
    assert (rep.min_delta, rep.max_delta) == pytest.approx((0.010, 0.030))
    assert rep.std_dev == pytest.approx(0.0070710678, rel=1e-6)  # population std dev
    assert rep.format() == ("average rate: 50.000\n\tmin: 0.010s max: 0.030s "
                            "std dev: 0.00707s window: 4")
    # pacing: the first call arms the 1 s timer; the next report comes 1 s of messages later
    assert stats.report() is None
    stats.add(times[-1] + 500_000_000)
    assert stats.report() is None
    stats.add(times[-1] + 1_000_000_000)
    assert stats.report() is not None
    with pytest.raises(InspectError):
        it.HzStats(window=0)


def test_domain_from_environment(monkeypatch):
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    assert it.domain_from_env() == 0
    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    assert it.domain_from_env() == 42
    monkeypatch.setenv("ROS_DOMAIN_ID", "x")
    with pytest.raises(InspectError, match="ROS_DOMAIN_ID='x' is not an integer"):
        it.domain_from_env()


def test_hidden_names():
    assert it.is_hidden("/_private/x") and it.is_hidden("/a/_b")
    assert not it.is_hidden("/a/b_c")


# --------------------------------------------------------------------------------------------
# Against a live talker

graph = graph_fixture(
    lambda: Graph(name="inspect", nodes=[
        NodeSpec("talker", script=str(HELPERS / "token_talker.py"),
                 parameters={"token": TOKEN, "rate_hz": RATE_HZ}),
        NodeSpec("relay", script=str(HELPERS / "relay.py")),
    ]),
    [(JS, JointState), Topic(RELAYED, collect=False, subscribers=False)],
    scope="module", timeout=60)


@pytest.mark.ros
def test_topic_list(graph):
    out = io.StringIO()
    topics = it.topic_list(domain_id=graph.domain_id, show_types=True, out=out)
    lines = out.getvalue().splitlines()
    assert f"{JS} [sensor_msgs/msg/JointState]" in lines
    assert f"{RELAYED} [sensor_msgs/msg/JointState]" in lines
    assert lines == sorted(lines)
    assert dict(topics)[JS] == ["sensor_msgs/msg/JointState"]


@pytest.mark.ros
def test_node_list_shows_graph_nodes_not_hidden_ones(graph):
    out = io.StringIO()
    nodes = it.node_list(domain_id=graph.domain_id, out=out)
    # the harness collector (_arm_test_collector_...) and our own probe are hidden
    assert nodes == ["/relay", "/talker"]
    assert out.getvalue() == "/relay\n/talker\n"
    hidden = it.node_list(domain_id=graph.domain_id, include_hidden=True, out=io.StringIO())
    assert any(n.startswith("/_arm_test_collector_") for n in hidden)


@pytest.mark.ros
def test_echo_once_prints_a_message_as_yaml(graph):
    out = io.StringIO()
    assert it.topic_echo(JS, domain_id=graph.domain_id, once=True, out=out) == 1
    text = out.getvalue()
    assert text.endswith("\n---\n") and text.count("---") == 1
    msg = yaml.safe_load(text[:-len("---\n")])
    n = msg["header"]["stamp"]["sec"]
    assert msg["header"] == {"stamp": {"sec": n, "nanosec": 0}, "frame_id": TOKEN}
    assert msg["name"] == [f"j{i}" for i in range(7)]
    assert msg["position"] == [n + 0.125 * i for i in range(7)]
    assert msg["velocity"] == [-float(n)] * 7 and msg["effort"] == []


@pytest.mark.ros
def test_echo_field_and_count(graph):
    out = io.StringIO()
    it.topic_echo(RELAYED, domain_id=graph.domain_id, field="header.frame_id", count=3, out=out)
    assert out.getvalue() == f"{TOKEN}\n---\n" * 3
    out = io.StringIO()
    it.topic_echo("test/relayed", domain_id=graph.domain_id, field="position.1", once=True,
                  out=out)
    value = float(out.getvalue().split("\n")[0])
    assert value == 2.0 * (int(value / 2.0 - 0.125) + 0.125)  # 2 * (n + 0.125)
    with pytest.raises(InspectError, match="invalid field 'header.nope'"):
        it.topic_echo(RELAYED, domain_id=graph.domain_id, field="header.nope", once=True,
                      out=io.StringIO())


@pytest.mark.ros
def test_hz_reports_the_publishing_rate(graph):
    """The talker's timer runs at 50 Hz. The measured receive rate is a property of this
    shared machine's scheduling, not of our code, so the band is wide (+-30 %): it catches a
    wrong formula or unit (a factor 2, 1000, an inverted interval), not timing jitter."""
    out = io.StringIO()
    reports = it.topic_hz(JS, domain_id=graph.domain_id, window=50, duration=4.5, out=out)
    assert len(reports) >= 2
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("average rate: ") and lines[1].startswith("\tmin: ")
    last = reports[-1]
    assert 0.7 * RATE_HZ <= last.rate <= 1.3 * RATE_HZ, last
    assert last.window == 50
    assert last.min_delta <= 1.0 / last.rate <= last.max_delta


@pytest.mark.ros
def test_unknown_topic_is_a_one_line_error(graph):
    with pytest.raises(TopicNotFoundError) as info:
        it.topic_echo("/no/such/topic", domain_id=graph.domain_id, timeout=1.0,
                      out=io.StringIO())
    assert isinstance(info.value, RosToolsError)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("topic '/no/such/topic' not found: no publisher seen in ROS "
                              f"domain {graph.domain_id} within 1 s")
    with pytest.raises(InspectError, match="invalid topic name 'a b'"):
        it.topic_hz("a b", domain_id=graph.domain_id, timeout=1.0, out=io.StringIO())


def _cli(graph, *args, timeout=60):
    return subprocess.run([sys.executable, "-m", "arm_bringup.cli", *args],
                          env=graph.env, capture_output=True, text=True, timeout=timeout)


@pytest.mark.ros
def test_cli_joins_the_domain_from_the_environment(graph):
    """The CLI as a user runs it: ROS_DOMAIN_ID in the environment, separate process."""
    res = _cli(graph, "topic", "echo", JS, "--once", "--field", "header.frame_id")
    assert res.returncode == 0, res.stderr
    assert res.stdout == f"{TOKEN}\n---\n"
    res = _cli(graph, "topic", "echo", "/no/such/topic", "--timeout", "1")
    assert res.returncode == 2
    assert res.stdout == ""
    assert res.stderr == (f"arm: error: topic '/no/such/topic' not found: no publisher seen "
                          f"in ROS domain {graph.domain_id} within 1 s (localhost discovery; "
                          "is ROS_DOMAIN_ID the one the graph printed?)\n")
    res = _cli(graph, "topic", "hz", JS, "--window", "0")
    assert res.returncode == 2 and "must be a positive integer" in res.stderr


def test_register_adds_topic_and_node_commands():
    import argparse

    from arm_rostools.cli import node as cli_node
    from arm_rostools.cli import topic as cli_topic

    parser = argparse.ArgumentParser(prog="arm")
    sub = parser.add_subparsers(dest="command")
    cli_topic.register(sub)
    cli_node.register(sub)
    args = parser.parse_args(["topic", "echo", "/x", "--once", "--field", "a.b"])
    assert args.func is cli_topic.cmd_topic_echo and args.once and args.field == "a.b"
    args = parser.parse_args(["topic", "hz", "/x", "--window", "10"])
    assert args.func is cli_topic.cmd_topic_hz and args.window == 10
    assert parser.parse_args(["topic", "list", "-t"]).show_types
    assert parser.parse_args(["node", "list"]).func is cli_node.cmd_node_list
    assert parser.parse_args(["node", "list", "--spin-time", "1"]).spin_time == 1.0
