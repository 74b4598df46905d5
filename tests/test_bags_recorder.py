"""The recorder node in its own process: all N numbered messages in the bag after SIGINT or
SIGTERM, kill -9 recoverable by reindex, topic selection (list, regex, --all) with the
publishers' offered QoS stored, and sim-time logging. Every run has its own ROS domain."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
import time

import pytest
import yaml
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from arm_rostools.bags import BagReader, reindex, verify
from arm_rostools.ros_env import DomainLease, ros_environment

# Publishes N numbered messages (header.stamp.sec = i for JointState, data[0] = i for arrays)
# on each topic of a JSON spec, at RATE Hz (0: as fast as possible), once every topic has its
# wanted number of subscribers; optionally publishes /clock (sim time 1000 s + i ms) first.
PUBLISHER = textwrap.dedent("""
    import json, sys, time
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from rosgraph_msgs.msg import Clock
    spec, n, rate, clock = json.loads(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), sys.argv[4] == "1"
    rclpy.init()
    node = rclpy.create_node("numbered_publisher")
    pubs = []
    for t in spec:
        qos = QoSProfile(depth=max(n, 10),
                         reliability=ReliabilityPolicy.RELIABLE if t.get("reliable", True) else ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.VOLATILE)
        cls = JointState if t["type"] == "js" else Float64MultiArray
        pubs.append((node.create_publisher(cls, t["topic"], qos), cls, t.get("subs", 1)))
    clock_pub = node.create_publisher(Clock, "/clock", 10) if clock else None
    deadline = time.monotonic() + 30
    while any(p.get_subscription_count() < k for p, _, k in pubs):
        time.sleep(0.02)
        if time.monotonic() > deadline:
            print("no subscribers", file=sys.stderr); sys.exit(3)
    time.sleep(0.3)
    nxt = time.monotonic()
    for i in range(n):
        if clock_pub is not None:
            c = Clock(); c.clock.sec = 1000; c.clock.nanosec = i * 1_000_000
            clock_pub.publish(c)
            time.sleep(0.002)
        for pub, cls, _ in pubs:
            if cls is JointState:
                m = JointState(name=["j0"], position=[float(i)], velocity=[0.0], effort=[0.0])
                m.header.stamp.sec = i
            else:
                m = Float64MultiArray(data=[float(i)] * 36)
            pub.publish(m)
        if rate > 0:
            nxt += 1.0 / rate
            delay = nxt - time.monotonic()
            if delay > 0:
                time.sleep(delay)
    for pub, _, _ in pubs:
        pub.wait_for_all_acked(Duration(seconds=20))
    print("sent", n, flush=True)
    time.sleep(0.3)
    node.destroy_node()
    rclpy.shutdown()
""")


class Run:
    """A recorder process and publishers in one leased domain."""

    def __init__(self, env: dict[str, str]) -> None:
        self.env = env
        self.procs: list[subprocess.Popen] = []

    def recorder(self, *args: str) -> subprocess.Popen:
        proc = subprocess.Popen([sys.executable, "-m", "arm_rostools.recorder", *args],
                                env=self.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
        self.procs.append(proc)
        line = proc.stdout.readline()
        assert line.startswith("Recording to"), (line, proc.stderr.read() if proc.poll() else "")
        return proc

    def publish(self, spec: list[dict], n: int, rate: float, clock: bool = False) -> None:
        result = subprocess.run([sys.executable, "-c", PUBLISHER, json.dumps(spec), str(n),
                                 str(rate), "1" if clock else "0"], env=self.env,
                                capture_output=True, text=True, timeout=120)
        assert result.returncode == 0 and f"sent {n}" in result.stdout, result.stderr

    def close(self) -> None:
        for proc in self.procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=10)


@pytest.fixture
def run():
    with DomainLease() as lease:
        r = Run(ros_environment(lease.domain_id))
        try:
            yield r
        finally:
            r.close()


def stop(proc: subprocess.Popen, sig: int) -> str:
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    return out


def js_numbers(bag: BagReader, topic: str) -> list[int]:
    return [deserialize_message(m.data, JointState).header.stamp.sec
            for m in bag.messages([topic])]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_finishes_a_complete_bag(run, tmp_path, sig):
    n = 1500
    out_dir = tmp_path / "rec"
    rec = run.recorder("/arm/joint_states", "-o", str(out_dir))
    run.publish([{"topic": "/arm/joint_states", "type": "js"}], n, rate=1000)
    summary = stop(rec, sig)
    assert f"recorded {n} messages" in summary and "/arm/joint_states" in summary
    bag = BagReader(out_dir)
    assert js_numbers(bag, "/arm/joint_states") == list(range(n))  # all N, in order
    messages = list(bag.messages())
    assert all(m.publish_time_ns > 0 for m in messages)
    assert all(0 <= m.log_time_ns - m.publish_time_ns < 5_000_000_000 for m in messages)
    info = bag.topic("/arm/joint_states")
    assert info.count == n and info.type_hash.startswith("RIHS01_")
    assert info.offered_qos_profiles[0]["reliability"] == "reliable"
    report = verify(out_dir)
    assert report.ok, report.problems


def test_kill_9_recorder_then_reindex(run, tmp_path):
    n = 1500
    out_dir = tmp_path / "rec"
    rec = run.recorder("/arm/joint_states", "-o", str(out_dir), "--chunk-size", "4096")
    run.publish([{"topic": "/arm/joint_states", "type": "js"}], n, rate=2000)
    time.sleep(0.3)
    rec.kill()
    rec.wait(timeout=10)
    assert not (out_dir / "metadata.yaml").exists()
    report = reindex(out_dir)
    assert report.files[0].status == "recovered"
    bag = BagReader(out_dir)
    got = js_numbers(bag, "/arm/joint_states")
    per_chunk = 4096 // 100 + 1      # a message record here is about 100 bytes
    assert got == list(range(len(got)))                 # nothing lost before the cut
    assert n - per_chunk <= len(got) <= n               # at most the open chunk is missing
    assert verify(out_dir).ok


def test_selection_regex_all_and_offered_qos(run, tmp_path):
    spec = [{"topic": "/t/a/joints", "type": "js", "subs": 2},
            {"topic": "/t/b/matrix", "type": "arr", "reliable": False, "subs": 1},
            {"topic": "/t/c/_hidden", "type": "js", "subs": 0}]
    by_regex = run.recorder("--regex", "/t/a/.*", "-o", str(tmp_path / "regex"))
    by_all = run.recorder("--all", "-o", str(tmp_path / "all"))
    run.publish(spec, 200, rate=500)
    stop(by_regex, signal.SIGINT)
    stop(by_all, signal.SIGINT)

    regex_bag = BagReader(tmp_path / "regex")
    assert [t.name for t in regex_bag.topics] == ["/t/a/joints"]
    assert js_numbers(regex_bag, "/t/a/joints") == list(range(200))

    all_bag = BagReader(tmp_path / "all")
    names = {t.name for t in all_bag.topics}
    assert {"/t/a/joints", "/t/b/matrix"} <= names and "/t/c/_hidden" not in names
    matrix = all_bag.topic("/t/b/matrix")
    assert matrix.type == "std_msgs/msg/Float64MultiArray"
    [offered] = matrix.offered_qos_profiles
    assert offered["reliability"] == "best_effort" and offered["durability"] == "volatile"
    assert matrix.count > 150  # best effort over loopback: (nearly) all
    meta = yaml.safe_load((tmp_path / "all" / "metadata.yaml").read_text())
    stored = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
              for t in meta["rosbag2_bagfile_information"]["topics_with_message_count"]}
    assert stored["/t/b/matrix"][0]["reliability"] == "best_effort"
    assert verify(tmp_path / "all").ok


def test_use_sim_time_logs_at_clock_time(run, tmp_path):
    out_dir = tmp_path / "sim"
    rec = run.recorder("/arm/joint_states", "-o", str(out_dir), "--use-sim-time")
    run.publish([{"topic": "/arm/joint_states", "type": "js"}], 100, rate=100, clock=True)
    stop(rec, signal.SIGTERM)
    bag = BagReader(out_dir)
    messages = list(bag.messages(["/arm/joint_states"]))
    assert len(messages) == 100
    logs = [m.log_time_ns for m in messages]
    assert all(1000 * 10**9 <= t < 1001 * 10**9 for t in logs)   # /clock, not wall time
    assert logs == sorted(logs)
    assert all(m.publish_time_ns > 1_600_000_000 * 10**9 for m in messages)  # source time


def test_bad_arguments_are_one_line_errors(run, tmp_path):
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "x").write_text("")
    for args in (["-o", str(tmp_path / "nothing")],
                 ["/x", "-o", str(tmp_path / "busy")],
                 ["--regex", "(", "-o", str(tmp_path / "re")]):
        result = subprocess.run([sys.executable, "-m", "arm_rostools.recorder", *args],
                                env=run.env, capture_output=True, text=True, timeout=60)
        assert result.returncode == 2, result.stderr
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("arm_recorder: error: "), result.stderr
