"""The discovery daemon (`arm daemon`, `arm_rostools.daemon`): started by the first inspection
command of a domain, asked by the next ones without their discovery wait, one per domain,
stopped on request or when idle. Whether a command waited is read from the daemon's counters
(`arm daemon status`), never from timings."""

from __future__ import annotations

import io
import socket
import subprocess
import sys
import time
from types import SimpleNamespace

import pytest
from conftest import ros_node

from arm_rostools import daemon as dm
from arm_rostools import inspect as it
from arm_rostools.daemon import protocol
from arm_rostools.errors import InspectError
from arm_rostools.inspect.probe import DEFAULT_SPIN_TIME, SETTLE_EXTRA_S
from arm_rostools.qos_adapt import adapt_request_to_offers
from arm_rostools.ros_env import DomainLease, ros_environment

TOPIC = "/test/daemon_chatter"


def _arm(env, *args):
    return subprocess.run([sys.executable, "-m", "arm_bringup.cli", *args], env=env,
                          capture_output=True, text=True, timeout=60)


def _wait(predicate, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.1)


@pytest.fixture
def domain():
    """A leased domain whose daemon, if a test started one, is stopped afterwards."""
    with DomainLease() as lease:
        try:
            yield lease.domain_id
        finally:
            dm.stop_daemon(lease.domain_id)
            assert not dm.is_running(lease.domain_id)


# --------------------------------------------------------------------------------------------
# The wire (no ROS graph)


class _Info(SimpleNamespace):
    """A TopicEndpointInfo as rclpy gives it: attributes and a text."""

    def __str__(self) -> str:
        return "the text"


def test_endpoint_infos_cross_the_socket_with_their_text_and_qos():
    qos = SimpleNamespace(history=1, depth=7, reliability=2, durability=1, liveliness=1,
                          deadline=SimpleNamespace(nanoseconds=5), lifespan=6,
                          liveliness_lease_duration=SimpleNamespace(nanoseconds=8))
    info = _Info(node_name="talker", node_namespace="/ns", topic_type="std_msgs/msg/String",
                 topic_type_hash="RIHS01_ab", qos_profile=qos,
                 endpoint_type=SimpleNamespace(name="PUBLISHER"))
    wire = protocol.to_wire("get_publishers_info_by_topic", [info])
    (back,) = protocol.from_wire("get_publishers_info_by_topic",
                                 protocol.decode(protocol.encode({"r": wire}))["r"])
    assert str(back) == "the text" and back.node_name == "talker"
    assert (back.endpoint_type, back.topic_type_hash) == ("PUBLISHER", "RIHS01_ab")
    assert (back.qos_profile.depth, back.qos_profile.deadline_ns, back.qos_profile.lifespan_ns,
            back.qos_profile.liveliness_lease_duration_ns) == (7, 5, 6, 8)
    # what echo/hz/bw adapt their subscription to: best effort, transient local
    profile = adapt_request_to_offers([back], 10)
    assert (int(profile.reliability), int(profile.durability)) == (2, 1)
    assert protocol.from_wire("get_node_names_and_namespaces",
                              protocol.to_wire("get_node_names_and_namespaces",
                                               [("a", "/")])) == [("a", "/")]
    assert protocol.from_wire("get_topic_names_and_types",
                              protocol.to_wire("get_topic_names_and_types",
                                               [("/t", ["a/msg/B"])])) == [("/t", ["a/msg/B"])]
    assert protocol.from_wire("count_publishers", 3) == 3


def test_without_a_daemon_nothing_answers(tmp_path, monkeypatch):
    monkeypatch.setattr(protocol, "daemon_dir", lambda: tmp_path)
    assert dm.DaemonClient.connect(5) is None
    assert not dm.is_running(5) and dm.daemon_status(5) is None
    assert dm.stop_daemon(5) is False
    protocol.lock_path(5).touch()  # a lock file nobody holds: a daemon that has left
    assert not dm.is_running(5)
    tmp_path.chmod(0o755)  # others may enter: a socket there is not trusted, none is made
    protocol.socket_path(5).touch()
    assert dm.DaemonClient.connect(5) is None
    with pytest.raises(dm.DaemonError, match="not a directory of this user's alone"):
        dm.spawn_daemon(5)


# --------------------------------------------------------------------------------------------
# Live


@pytest.mark.ros
def test_the_first_command_starts_the_daemon_and_the_next_asks_it(domain, monkeypatch):
    env = ros_environment(domain)
    from std_msgs.msg import String

    with ros_node(domain, monkeypatch, "daemon_talker") as (node, _ex):
        node.create_publisher(String, TOPIC, 10)
        assert not dm.is_running(domain)
        first = _arm(env, "topic", "list")
        assert first.returncode == 0, first.stderr
        assert TOPIC in first.stdout.splitlines()  # found by the command's own probe
        assert dm.is_running(domain)  # ... which started the daemon for the next commands
        _wait(lambda: (s := dm.daemon_status(domain)) is not None
              and s.uptime_s >= DEFAULT_SPIN_TIME + SETTLE_EXTRA_S, 30, "a settled daemon")
        before = dm.daemon_status(domain)
        second = _arm(env, "topic", "list")
        after = dm.daemon_status(domain)
        assert second.returncode == 0 and second.stdout == first.stdout
        # answered by the daemon (one query more), without waiting for discovery
        assert (after.answered, after.waited) == (before.answered + 1, before.waited)
        probed = _arm(env, "topic", "list", "--no-daemon")
        assert probed.stdout == first.stdout
        assert dm.daemon_status(domain).answered == after.answered  # not asked
        nodes = _arm(env, "node", "list", "--all")
        assert "/daemon_talker" in nodes.stdout.splitlines()
        assert not any(n.startswith("/_arm_daemon") for n in nodes.stdout.splitlines())
    status = _arm(env, "daemon", "status")
    assert status.stdout.startswith("The daemon is running\n")
    assert f"  ROS domain: {domain}\n" in status.stdout
    assert f"  pid: {after.pid}\n" in status.stdout
    assert _arm(env, "daemon", "stop").stdout == "The daemon has been stopped\n"
    assert _arm(env, "daemon", "stop").stdout == "The daemon is not running\n"
    assert _arm(env, "daemon", "status").stdout == "The daemon is not running\n"
    assert _arm(env, "daemon", "start").stdout == "The daemon has been started\n"
    assert _arm(env, "daemon", "start").stdout == "The daemon is already running\n"


@pytest.mark.ros
def test_a_young_daemon_answers_once_its_view_is_settled(domain, monkeypatch):
    from std_msgs.msg import String

    with ros_node(domain, monkeypatch, "young_talker") as (node, _ex):
        node.create_publisher(String, TOPIC, 10)
        assert dm.start_daemon(domain)
        with dm.DaemonClient.connect(domain) as client:
            graph = client.graph(spin_time=1.0)
            names = [n for n, _ in graph.get_node_names_and_namespaces()]
            assert graph.waited_s > 0.0 and client.status().waited == 1
            assert "young_talker" in names
            assert TOPIC in dict(graph.get_topic_names_and_types())
            assert client.status().waited == 1  # settled now: no second wait
            with pytest.raises(dm.DaemonError, match="node '/nope' is not in the graph"):
                graph.call("get_publisher_names_and_types_by_node", "nope", "/")
            with pytest.raises(dm.DaemonError, match="unknown request"):
                client.request({"op": "nope"})
        with it.GraphSession(domain, daemon=True) as session:
            assert session.source == "daemon"
            with pytest.raises(InspectError, match="node '/nope' is not in the graph"):
                session.call("get_service_names_and_types_by_node", "nope", "/")


@pytest.mark.ros
def test_one_daemon_per_domain_and_a_stale_socket_is_replaced(domain):
    from arm_rostools.daemon.server import AlreadyRunning, GraphDaemon

    protocol.ensure_dir()
    stale = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    protocol.socket_path(domain).unlink(missing_ok=True)
    stale.bind(str(protocol.socket_path(domain)))
    stale.close()  # the file stays: a daemon killed with SIGKILL leaves one
    assert protocol.socket_path(domain).exists()
    assert dm.DaemonClient.connect(domain) is None
    assert dm.start_daemon(domain) is True
    pid = dm.daemon_status(domain).pid
    with pytest.raises(AlreadyRunning):
        GraphDaemon(domain)
    assert dm.spawn_daemon(domain) is False and dm.start_daemon(domain) is False
    assert dm.daemon_status(domain).pid == pid


@pytest.mark.ros
def test_the_daemon_leaves_when_idle(domain):
    assert dm.start_daemon(domain, idle_timeout=1.0)
    _wait(lambda: not dm.is_running(domain), 30, "the idle daemon to leave")
    assert not protocol.socket_path(domain).exists()
    assert "shutting down" in protocol.log_path(domain).read_text().splitlines()[-1]


@pytest.mark.ros
def test_library_calls_use_no_daemon_unless_asked(domain):
    assert it.topic_list(domain_id=domain, spin_time=0.2, out=io.StringIO()) is not None
    assert not dm.is_running(domain)
