"""The ros2cli verbs `arm` adds (issue 22 item 3): `service list|call`, `param list|get|set`,
`topic info|bw|pub`, `node info`, `interface show`, and `bag info`'s custom data.

Formats and argument parsing without ROS; then against a live player (the shipped sample,
started paused, in a leased domain) through the discovery daemon and through a fresh node
(`--no-daemon`), in-process and as the `arm` processes a user runs. The daemon's own life is
`tests/test_inspect_daemon.py`.
"""

from __future__ import annotations

import io
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import SAMPLE, ros_node

from arm_bringup.cli.main import main
from arm_rostools import daemon as dm
from arm_rostools import inspect as it
from arm_rostools.bags import BagWriter
from arm_rostools.bags.schema import SEPARATOR, message_definition
from arm_rostools.errors import InspectError
from arm_rostools.inspect.interface import nested_type
from arm_rostools.ros_env import DomainLease, ros_environment

TRIGGER = "std_srvs/srv/Trigger"


# --------------------------------------------------------------------------------------------
# Messages from YAML (no ROS graph)


def test_fill_message_sets_nested_fields_sequences_and_arrays():
    from geometry_msgs.msg import PoseWithCovariance
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    msg = JointState()
    stamps = it.fill_message(msg, it.parse_values(
        "{header: {frame_id: base, stamp: {sec: 3}}, name: [a, b], position: [1, 2.5]}"))
    assert stamps == []
    assert (msg.header.frame_id, msg.header.stamp.sec) == ("base", 3)
    assert list(msg.name) == ["a", "b"] and list(msg.position) == [1.0, 2.5]
    pose = PoseWithCovariance()
    it.fill_message(pose, {"pose": {"position": {"x": 1}}, "covariance": [0.5] * 36})
    assert pose.pose.position.x == 1.0 and isinstance(pose.covariance, np.ndarray)
    assert pose.covariance.tolist() == [0.5] * 36
    traj = JointTrajectory()
    it.fill_message(traj, it.parse_values(
        "joint_names: [lever]\npoints: [{positions: [0.1]}, {positions: [0.2], "
        "time_from_start: {nanosec: 5}}]"))
    assert [list(p.positions) for p in traj.points] == [[0.1], [0.2]]
    assert traj.points[1].time_from_start.nanosec == 5


def test_fill_message_header_auto_and_stamp_now_are_set_at_each_publish():
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PointStamped
    from sensor_msgs.msg import TimeReference

    msg = PointStamped()
    stamps = it.fill_message(msg, {"header": "auto", "point": {"x": 2}},
                             expand_header_auto=True)
    assert len(stamps) == 1 and msg.point.x == 2.0
    stamps[0](Time(sec=7, nanosec=8))
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (7, 8)
    ref = TimeReference()
    (set_now,) = it.fill_message(ref, {"time_ref": "now"}, expand_time_now=True)
    set_now(Time(sec=9))
    assert ref.time_ref.sec == 9
    with pytest.raises(InspectError, match="failed to populate field"):
        it.fill_message(PointStamped(), {"header": "auto"})  # not expanded: not a mapping


def test_bad_values_and_types_are_one_line_errors():
    from std_msgs.msg import String

    with pytest.raises(InspectError, match="not valid YAML"):
        it.parse_values("{data: [")
    with pytest.raises(InspectError, match="need to be a dictionary"):
        it.parse_values("- 1")
    with pytest.raises(InspectError, match="failed to populate field: 'String' has no field "
                                           "'nope'"):
        it.fill_message(String(), {"nope": 1})
    assert it.interface_class("std_srvs/Trigger", "srv") is it.interface_class(TRIGGER, "srv")
    assert it.interface_class("std_msgs/String", "msg") is String
    for name, kind, match in (("std_msgs/msg/Nope", "msg", "unknown message type"),
                              ("std_srvs/srv/Nope", "srv", "unknown service type"),
                              ("std_msgs/msg/String", "srv", "not a service type"),
                              (TRIGGER, "msg", "not a message type"),
                              ("nonsense", "msg", "unknown message type")):
        with pytest.raises(InspectError, match=match) as info:
            it.interface_class(name, kind)
        assert "\n" not in str(info.value)


def test_pub_qos_applies_ros2s_overrides():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy

    qos = it.PubQoS(reliability="best_effort", durability="transient_local", depth=3).to_rclpy()
    assert qos.reliability == ReliabilityPolicy.BEST_EFFORT
    assert qos.durability == DurabilityPolicy.TRANSIENT_LOCAL and qos.depth == 3
    default = it.PubQoS().to_rclpy()
    assert default.reliability == ReliabilityPolicy.RELIABLE and default.depth == 10
    assert it.PubQoS("sensor_data", history="keep_all").to_rclpy().history == \
        HistoryPolicy.KEEP_ALL
    from rclpy.qos import qos_profile_sensor_data
    assert qos_profile_sensor_data.history == HistoryPolicy.KEEP_LAST  # the preset untouched


# --------------------------------------------------------------------------------------------
# Formats (no ROS graph)


def test_bw_report_formats_like_ros2():
    stats = it.BwStats(window=3)
    assert stats.report(10) is None
    for k, size in enumerate((100, 200, 300, 400)):
        stats.add(k * 100_000_000, size)  # every 0.1 s; the window keeps the last three
    report = stats.report(500_000_000)
    assert (report.count, report.min_size, report.max_size, report.mean) == (3, 200, 400, 300.0)
    assert report.bytes_per_s == pytest.approx(900 / 0.4)
    assert report.format() == ("2.25 KB/s from 3 messages\n"
                               "\tMessage size mean: 0.30 KB min: 0.20 KB max: 0.40 KB")
    assert it.BwReport(999.0, 2, 10.0, 8, 12).format() == (
        "999 B/s from 2 messages\n\tMessage size mean: 10 B min: 8 B max: 12 B")
    assert it.BwReport(2.5e6, 5, 5e5, 4e5, 6e5).format().startswith("2.50 MB/s from 5 messages")
    with pytest.raises(InspectError):
        it.BwStats(window=0)


def test_param_get_lines_per_type():
    from rcl_interfaces.msg import ParameterValue

    cases = [(ParameterValue(type=3, double_value=2.0), "Double value is: 2.0\n"),
             (ParameterValue(type=2, integer_value=4), "Integer value is: 4\n"),
             (ParameterValue(type=1, bool_value=True), "Boolean value is: True\n"),
             (ParameterValue(type=4, string_value="x"), "String value is: x\n"),
             (ParameterValue(type=8, double_array_value=[1.0, 2.0]),
              "Double values are: [1.0, 2.0]\n"),
             (ParameterValue(type=9, string_array_value=["a"]), "String values are: ['a']\n"),
             (ParameterValue(type=0), "Parameter not set.\n")]
    for value, line in cases:
        assert it.format_get(value) == line
    assert it.format_get(ParameterValue(type=3, double_value=2.0), hide_type=True) == "2.0\n"


def _blocks(text: str) -> tuple[list[str], dict[int, list[str]]]:
    """Top-level lines, and the lines one tab deeper (tabs stripped) after each top line."""
    top, nested = [], {}
    for line in text.splitlines():
        if line.startswith("\t"):
            nested.setdefault(len(top) - 1, []).append(line[1:])
        else:
            top.append(line)
    return top, nested


def _without_comments(text: str) -> list[str]:
    return [line.split("#")[0].strip() if not line.startswith("#") else None
            for line in text.splitlines() if line.strip() and not line.startswith("#")]


def test_interface_show_is_the_bag_schema_definition_expanded_as_ros2_does():
    shown = it.show_interface("sensor_msgs/msg/JointState")
    encoding, schema = message_definition("sensor_msgs/msg/JointState")
    sections = schema.split("\n" + SEPARATOR + "\n")
    texts = {s.partition("\n")[0][len("MSG: "):]: s.partition("\n")[2] for s in sections[1:]}
    top, nested = _blocks(shown)
    assert encoding == "ros2msg"
    assert top == sections[0].splitlines()  # the type's own text, comments and all
    header = top.index("std_msgs/Header header")
    # the nested Header: its definition without comments or blank lines, Time one tab deeper
    header_lines, time_lines = _blocks("\n".join(nested[header]))
    assert header_lines == _without_comments(texts["std_msgs/Header"])
    assert time_lines[0] == _without_comments(texts["builtin_interfaces/Time"])
    assert set(nested) == {header}  # string[] and float64[] are not expanded
    assert "float64[] position" in it.show_interface("sensor_msgs/msg/JointState",
                                                     comments=False).splitlines()
    assert not any(line.lstrip("\t").startswith("#") for line in
                   it.show_interface("sensor_msgs/msg/JointState", comments=False).splitlines())
    assert "# Two-integer timestamp" in "\n".join(
        it.show_interface("sensor_msgs/msg/JointState", nested_comments=True).splitlines())


def test_interface_show_of_services_keeps_the_separator_and_trailing_comments():
    assert it.show_interface(TRIGGER) == (
        "---\nbool success   # indicate successful run of triggered service\n"
        "string message # informational, e.g. for error messages\n")
    assert it.show_interface(TRIGGER, comments=False) == "---\nbool success\nstring message\n"
    text = it.show_interface("rcl_interfaces/srv/SetParameters", comments=False)
    assert text.startswith("Parameter[] parameters\n\tstring name\n\tParameterValue value\n"
                           "\t\tuint8 type\n")
    assert "\n---\nSetParametersResult[] results\n\tbool successful\n\tstring reason\n" in text


def test_interface_show_of_an_action_from_the_share_directories(tmp_path, monkeypatch):
    share = tmp_path / "share" / "arm_test_actions" / "action"
    share.mkdir(parents=True)
    (share / "Lift.action").write_text("# lift the lever\nfloat64 angle # rad\n---\nbool done\n"
                                       "---\nstd_msgs/Header header\n")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    text = it.show_interface("arm_test_actions/action/Lift", comments=False)
    assert text.splitlines()[:5] == ["float64 angle", "---", "bool done", "---",
                                     "std_msgs/Header header"]
    assert text.splitlines()[5:7] == ["\tbuiltin_interfaces/Time stamp", "\t\tint32 sec"]


def test_nested_types_and_errors_of_interface_show():
    assert nested_type("Point[] points  # a comment", "geometry_msgs") == "geometry_msgs/msg/Point"
    assert nested_type("std_msgs/Header header", "x") == "std_msgs/msg/Header"
    for line in ("uint8 KIND=1", "string<=5 name", "int32[<=3] a", "# Point p", "---", ""):
        assert nested_type(line, "geometry_msgs") is None, line
    for name, match in (("sensor_msgs/JointState", "expected three parts"),
                        ("sensor_msgs/nope/JointState", "middle part"),
                        ("sensor_msgs/msg/Nope", "unknown interface type")):
        with pytest.raises(InspectError, match=match):
            it.show_interface(name)


def test_cli_interface_show_and_its_errors(capsys, monkeypatch):
    assert main(["interface", "show", TRIGGER, "--no-comments"]) == 0
    assert capsys.readouterr().out == "---\nbool success\nstring message\n"
    monkeypatch.setattr(sys, "stdin", io.StringIO("std_srvs/srv/Trigger\n"))
    assert main(["interface", "show", "-"]) == 0
    assert capsys.readouterr().out == it.show_interface(TRIGGER)
    assert main(["interface", "show", "std_msgs/msg/Nope"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("arm: error: unknown interface type 'std_msgs/msg/Nope'")
    assert err.count("\n") == 1 and "Traceback" not in err


# --------------------------------------------------------------------------------------------
# `arm bag info`: the custom data


def test_bag_info_prints_the_custom_data_after_rosbag2s_fields(tmp_path, capsys):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    custom = {"preset": "collective_pilot", "provenance": "Liverpool HELIFLIGHT-R\nrun 3",
              "cockpit": "collective"}
    with BagWriter(tmp_path / "bag", custom_metadata=custom) as bag:
        bag.add_topic("/chatter", "std_msgs/msg/String")
        bag.write("/chatter", serialize_message(String(data="x")), 1_000_000_000)
    assert main(["bag", "info", str(tmp_path / "bag")]) == 0
    lines = capsys.readouterr().out.splitlines()
    start = lines.index("Custom data:       preset: collective_pilot")
    assert lines[start - 1].startswith("Service information:")  # after rosbag2's fields
    assert lines[start + 1:] == ["                   provenance: Liverpool HELIFLIGHT-R",
                                 "                     run 3",
                                 "                   cockpit: collective"]
    with BagWriter(tmp_path / "plain") as bag:
        bag.add_topic("/chatter", "std_msgs/msg/String")
    assert main(["bag", "info", str(tmp_path / "plain")]) == 0
    assert "Custom data" not in capsys.readouterr().out


# --------------------------------------------------------------------------------------------
# Arguments


def test_the_verbs_parse_ros2cli_arguments():
    from arm_bringup.cli.main import build_parser

    parser = build_parser()
    args = parser.parse_args(["topic", "pub", "/c", "std_msgs/msg/String", "{data: hi}", "-r",
                              "5", "--once", "--qos-reliability", "best_effort", "-n", "talker"])
    assert (args.topic, args.message_type, args.values, args.rate, args.once) == \
        ("/c", "std_msgs/msg/String", "{data: hi}", 5.0, True)
    assert (args.qos_reliability, args.node_name, args.qos_profile) == \
        ("best_effort", "talker", "default")
    assert parser.parse_args(["topic", "pub", "/c", "std_msgs/String"]).values == "{}"
    assert parser.parse_args(["topic", "pub", "/c", "std_msgs/String", "-t", "3"]).times == 3
    args = parser.parse_args(["service", "call", "/player/pause", TRIGGER])
    assert (args.service, args.service_type, args.values, args.rate) == \
        ("/player/pause", TRIGGER, "{}", None)
    args = parser.parse_args(["param", "set", "/player", "rate", "2.0"])
    assert (args.node, args.name, args.value) == ("/player", "rate", "2.0")
    assert parser.parse_args(["param", "list"]).node is None
    assert parser.parse_args(["service", "list", "-t", "--no-daemon"]).no_daemon
    assert parser.parse_args(["topic", "info", "/x", "-v"]).verbose
    assert parser.parse_args(["node", "info", "/player"]).node == "/player"
    assert parser.parse_args(["topic", "bw", "/x", "-w", "7"]).window == 7
    assert parser.parse_args(["daemon", "start", "--idle-timeout", "60"]).idle_timeout == 60.0


def test_bad_input_fails_before_any_ros_graph(capsys):
    for argv, message in (
            (["topic", "pub", "/c", "std_msgs/msg/Nope", "{}"],
             "unknown message type 'std_msgs/msg/Nope'"),
            (["topic", "pub", "/c", "std_msgs/msg/String", "{data: ["],
             "the values are not valid YAML"),
            (["topic", "pub", "/c", "std_msgs/msg/String", "{nope: 1}"],
             "failed to populate field: 'String' has no field 'nope'"),
            (["service", "call", "/x", "std_srvs/srv/Nope"],
             "unknown service type 'std_srvs/srv/Nope'"),
            (["service", "call", "/x", TRIGGER, "[1, 2]"], "the values need to be a dictionary")):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith(f"arm: error: {message}"), err
        assert err.count("\n") == 1 and "Traceback" not in err


# --------------------------------------------------------------------------------------------
# Against a live player


def _wait(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.1)


@pytest.fixture(scope="module")
def player():
    """A paused player of the sample (and the domain's daemon), in a leased domain."""
    with DomainLease() as lease:
        domain = lease.domain_id
        env = ros_environment(domain)
        proc = subprocess.Popen(
            [sys.executable, "-m", "arm_rostools.play", "--ros-args", "-p", f"bag:={SAMPLE}",
             "-p", "start_paused:=true", "-p", "loop:=true",
             "-p", "disable_keyboard_controls:=true", "-p", "status_hz:=0.0"],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            dm.start_daemon(domain)
            _wait(lambda: "/player/pause" in dict(it.service_list(
                domain_id=domain, daemon=True, out=io.StringIO())) or proc.poll() is not None,
                  60, "the player's services")
            assert proc.poll() is None, proc.communicate()[1]
            yield domain, env
        finally:
            dm.stop_daemon(domain)
            proc.terminate()
            proc.communicate(timeout=30)


def _arm(env, *args, timeout=60):
    return subprocess.run([sys.executable, "-m", "arm_bringup.cli", *args], env=env,
                          capture_output=True, text=True, timeout=timeout)


def _is_paused(domain) -> bool:
    out = io.StringIO()
    (response,) = it.service_call("/player/is_paused", TRIGGER, domain_id=domain, daemon=True,
                                  out=out)
    return response.success


@pytest.mark.ros
def test_service_list_shows_the_players_services(player):
    domain, _ = player
    out = io.StringIO()
    services = dict(it.service_list(domain_id=domain, show_types=True, daemon=True, out=out))
    for name in ("pause", "resume", "is_paused", "play_next", "toggle_paused", "stop"):
        assert services[f"/player/{name}"] == [TRIGGER]
        assert f"/player/{name} [{TRIGGER}]" in out.getvalue().splitlines()
    assert services["/player/get_parameters"] == ["rcl_interfaces/srv/GetParameters"]
    count = io.StringIO()
    it.service_list(domain_id=domain, count=True, daemon=True, out=count)
    assert count.getvalue() == f"{len(services)}\n"


@pytest.mark.ros
def test_service_call_pauses_and_resumes_the_player(player):
    domain, env = player
    assert _is_paused(domain)  # started paused
    res = _arm(env, "service", "call", "/player/resume", TRIGGER)
    assert res.returncode == 0, res.stderr
    assert res.stdout.endswith(
        "requester: making request: std_srvs.srv.Trigger_Request()\n\n"
        "response:\nstd_srvs.srv.Trigger_Response(success=True, message='playing')\n\n")
    assert not _is_paused(domain)
    out = io.StringIO()
    (response,) = it.service_call("player/pause", "std_srvs/Trigger", "{}", domain_id=domain,
                                  daemon=False, out=out)  # a fresh node's client
    assert (response.success, response.message) == (True, "paused")
    assert _is_paused(domain)


@pytest.mark.ros
def test_service_call_errors(player):
    domain, env = player
    res = _arm(env, "service", "call", "/player/pause", "std_srvs/srv/Empty")
    assert res.returncode == 2 and res.stderr == (
        "arm: error: service '/player/pause' has type std_srvs/srv/Trigger, not "
        "std_srvs/srv/Empty\n")
    res = _arm(env, "service", "call", "/player/nope", TRIGGER, "--timeout", "1")
    assert res.returncode == 2 and res.stderr == (
        f"arm: error: service '/player/nope' not available in ROS domain {domain} within 1 s "
        "(is the name right, and ROS_DOMAIN_ID the graph's?)\n")
    assert _is_paused(domain)


@pytest.mark.ros
def test_param_set_then_get_through_the_parameter_services(player):
    domain, env = player
    res = _arm(env, "param", "set", "/player", "rate", "2.0")
    assert (res.returncode, res.stdout, res.stderr) == (0, "Set parameter successful\n", "")
    res = _arm(env, "param", "get", "/player", "rate")
    assert (res.returncode, res.stdout) == (0, "Double value is: 2.0\n"), res.stderr
    out = io.StringIO()
    value = it.param_get("player", "rate", domain_id=domain, hide_type=True, daemon=False,
                         out=out)  # a fresh node's clients
    assert out.getvalue() == "2.0\n" and value.double_value == 2.0
    res = _arm(env, "param", "set", "/player", "rate", "-1.0")
    assert res.returncode == 1 and res.stdout == ""
    assert res.stderr == "Setting parameter failed: rate must be a positive number, got -1.0\n"
    assert it.param_set("/player", "rate", "1", domain_id=domain, daemon=True,
                        out=io.StringIO())  # an integer (the player takes it as 1.0)
    assert _arm(env, "param", "get", "/player", "rate").stdout == "Integer value is: 1\n"
    assert it.param_set("/player", "rate", "1.0", domain_id=domain, daemon=True,
                        out=io.StringIO())


@pytest.mark.ros
def test_param_list(player):
    domain, env = player
    res = _arm(env, "param", "list", "/player")
    assert res.returncode == 0, res.stderr
    names = res.stdout.splitlines()
    assert "  rate" in names and "  start_paused" in names and names == sorted(names)
    res = _arm(env, "param", "list", "--param-type", "--filter", "^ra")
    assert (res.returncode, res.stdout) == (0, "/player:\n  rate (type: double)\n"), res.stderr


@pytest.mark.ros
def test_param_of_a_node_not_in_the_graph(player):
    domain, env = player
    for args in (("param", "get", "/nope", "rate"), ("param", "set", "/nope", "rate", "1.0"),
                 ("param", "list", "/nope")):
        res = _arm(env, *args)
        assert res.returncode == 2, args
        assert res.stderr == f"arm: error: node '/nope' not found in ROS domain {domain}\n"


@pytest.mark.ros
def test_topic_info_counts_and_endpoints(player, monkeypatch):
    from trajectory_msgs.msg import JointTrajectory

    domain, env = player
    topic = "/inceptor/collective"
    out = io.StringIO()
    info = it.topic_info(topic, domain_id=domain, daemon=True, out=out)
    assert out.getvalue() == ("Type: trajectory_msgs/msg/JointTrajectory\n"
                              f"Publisher count: 1\nSubscription count: {info.subscriptions}\n")
    before = info.subscriptions
    with ros_node(domain, monkeypatch, "info_listener") as (node, ex):
        node.create_subscription(JointTrajectory, topic, lambda _m: None, 10)
        _wait(lambda: it.topic_info(topic, domain_id=domain, daemon=True,
                                    out=io.StringIO()).subscriptions == before + 1,
              30, "the listener in the daemon's graph")
        res = _arm(env, "topic", "info", topic, "-v")
        assert res.returncode == 0, res.stderr
        blocks = res.stdout.split("\n\n")
        assert blocks[:2] == ["Type: trajectory_msgs/msg/JointTrajectory", "Publisher count: 1"]
        assert blocks[2].startswith("Node name: player\nNode namespace: /\n"
                                    "Topic type: trajectory_msgs/msg/JointTrajectory\n")
        assert "Endpoint type: PUBLISHER" in blocks[2] and "  Reliability: RELIABLE" in blocks[2]
        assert blocks[3] == f"Subscription count: {before + 1}"
        assert any(b.startswith("Node name: info_listener\n") and
                   "Endpoint type: SUBSCRIPTION" in b for b in blocks[4:])
        probed = io.StringIO()
        it.topic_info(topic, domain_id=domain, daemon=False, out=probed)  # a fresh node
        assert probed.getvalue().splitlines()[:2] == out.getvalue().splitlines()[:2]
    res = _arm(env, "topic", "info", "/no/such/topic")
    assert res.returncode == 2
    assert res.stderr == f"arm: error: unknown topic '/no/such/topic' in ROS domain {domain}\n"


@pytest.mark.ros
def test_node_info_lists_the_players_endpoints(player):
    domain, env = player
    res = _arm(env, "node", "info", "/player")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    titles = ["  Subscribers:", "  Publishers:", "  Service Servers:", "  Service Clients:",
              "  Action Servers:", "  Action Clients:"]
    assert lines[0] == "/player" and [line for line in lines if line in titles] == titles
    publishers = lines[lines.index("  Publishers:") + 1:lines.index("  Service Servers:")]
    assert "    /inceptor/collective: trajectory_msgs/msg/JointTrajectory" in publishers
    servers = lines[lines.index("  Service Servers:") + 1:lines.index("  Service Clients:")]
    assert f"    /player/pause: {TRIGGER}" in servers
    assert lines[lines.index("  Action Servers:") + 1] == ""  # ros2 prints an empty section so
    out = io.StringIO()
    sections = it.node_info("player", domain_id=domain, daemon=False, out=out)  # a fresh node
    assert out.getvalue() == res.stdout
    assert ("/inceptor/collective", ["trajectory_msgs/msg/JointTrajectory"]) in \
        sections["Publishers"]
    res = _arm(env, "node", "info", "/nope")
    assert res.returncode == 2
    assert res.stderr == f"arm: error: unable to find node '/nope' in ROS domain {domain}\n"


@pytest.mark.ros
def test_topic_pub_is_received_with_the_values(player, monkeypatch):
    from sensor_msgs.msg import JointState

    domain, env = player
    got: list = []
    with ros_node(domain, monkeypatch, "pub_listener") as (node, ex):
        node.create_subscription(JointState, "/test/pub_states", got.append, 10)
        proc = subprocess.Popen(
            [sys.executable, "-m", "arm_bringup.cli", "topic", "pub", "/test/pub_states",
             "sensor_msgs/msg/JointState",
             "{header: auto, name: [shoulder, elbow], position: [0.25, -1.5]}", "-t", "3",
             "-r", "20"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            deadline = time.monotonic() + 30
            while len(got) < 3 and time.monotonic() < deadline:
                ex.spin_once(timeout_sec=0.05)
            out, err = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
    assert proc.returncode == 0, err
    assert len(got) == 3
    assert all(list(m.name) == ["shoulder", "elbow"] and list(m.position) == [0.25, -1.5]
               for m in got)
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in got]
    assert stamps[0] > 0 and stamps == sorted(set(stamps))  # header: auto, now at each publish
    lines = out.splitlines()
    assert "publisher: beginning loop" in lines
    assert sum(line.startswith("publishing #") for line in lines) == 3
    assert lines[-2].startswith("publishing #3: sensor_msgs.msg.JointState(header=")


@pytest.mark.ros
def test_topic_bw_measures_the_serialized_sizes(player):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    domain, env = player
    data = "x" * 300
    size = len(serialize_message(String(data=data)))
    size += -size % 4  # on the wire the payload is padded to 4 bytes (what ros2 bw counts)
    proc = subprocess.Popen(
        [sys.executable, "-m", "arm_bringup.cli", "topic", "pub", "/test/bw", "std_msgs/String",
         f"{{data: {data}}}", "-r", "50", "-p", "0"], env=env, stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE, text=True)
    try:
        out = io.StringIO()
        reports = it.topic_bw("/test/bw", domain_id=domain, window=20, duration=4.0,
                              daemon=True, out=out)
    finally:
        proc.terminate()
        proc.communicate(timeout=30)
    assert reports, out.getvalue()
    assert out.getvalue().startswith("Subscribed to [/test/bw]\n")
    last = reports[-1]
    assert (last.min_size, last.max_size, last.mean) == (size, size, float(size))
    assert 2 <= last.count <= 20 and last.bytes_per_s > 0
    assert out.getvalue().endswith(last.format() + "\n")


@pytest.mark.ros
def test_echo_finds_the_topic_from_the_daemon(player):
    domain, env = player
    proc = subprocess.Popen(
        [sys.executable, "-m", "arm_bringup.cli", "topic", "echo", "/inceptor/collective",
         "--once", "--field", "joint_names"], env=env, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    try:
        _wait(lambda: it.topic_info("/inceptor/collective", domain_id=domain, daemon=True,
                                    out=io.StringIO()).subscriptions >= 1, 30, "the echo")
        deadline = time.monotonic() + 30
        while proc.poll() is None and time.monotonic() < deadline:
            it.service_call("/player/play_next", TRIGGER, domain_id=domain, daemon=True,
                            out=io.StringIO())
            time.sleep(0.2)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert out == "- collective\n---\n"
    assert _is_paused(domain)

