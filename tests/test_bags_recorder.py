"""The recorder node in its own process: all N numbered messages in the bag after SIGINT or
SIGTERM, kill -9 recoverable by reindex, topic selection (list, regex, --all) with the
publishers' offered QoS stored, and sim-time logging; its command line (arm_rostools.cli.record).
Every run has its own ROS domain. The selection itself (arm_rostools.graph_query, shared with
the bridge and the inspection commands) is tested without ROS in test_graph_query.py."""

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
from std_msgs.msg import Float64MultiArray

from arm_rostools.bags import BagReader, reindex, verify
from arm_rostools.cdr import serialize
from arm_rostools.ros_env import DomainLease, ros_environment

# --------------------------------------------------------------------------- the node (processes)

# Publishes N numbered messages (header.stamp.sec = i for JointState; data = [i] * 36 for
# arrays, published as their canonical CDR bytes so a test can compare what was recorded byte
# for byte) on each topic of a JSON spec, at RATE Hz (0: as fast as possible), once every topic
# has its wanted number of subscribers; optionally publishes /clock (sim time 1000 s + i ms)
# first.
PUBLISHER = textwrap.dedent("""
    import json, sys, time
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from rosgraph_msgs.msg import Clock
    from arm_rostools.cdr import serialize
    spec, n, rate = json.loads(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
    clock = sys.argv[4] == "1"
    rclpy.init()
    node = rclpy.create_node("numbered_publisher")
    pubs = []
    for t in spec:
        qos = QoSProfile(depth=max(n, 10),
                         reliability=(ReliabilityPolicy.RELIABLE if t.get("reliable", True)
                                      else ReliabilityPolicy.BEST_EFFORT),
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
                m = serialize(Float64MultiArray(data=[float(i)] * 36))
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
        proc = subprocess.Popen([sys.executable, "-m", "arm_rostools.record", *args],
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


def _wait_for(condition, timeout: float) -> bool:
    """Until ``condition()`` (checked every 20 ms) or ``timeout`` [s]; returns it."""
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.02)
    return condition()


def _messages_in_complete_chunks(bag_dir) -> int:
    """Messages in the complete chunks of a bag being written (mcap's own stream reader; the
    open chunk is not in the file yet)."""
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk

    count = 0
    for path in sorted(bag_dir.glob("*.mcap")):
        with open(path, "rb") as fh:
            try:
                for record in StreamReader(fh, skip_magic=False, emit_chunks=True).records:
                    if isinstance(record, Chunk):
                        count += sum(isinstance(r, Message) for r in breakup_chunk(record))
            except Exception:  # noqa: BLE001 - the file ends inside a record: stop there
                pass
    return count


def js_numbers(bag: BagReader, topic: str) -> list[int]:
    return [deserialize_message(m.data, JointState).header.stamp.sec
            for m in bag.messages([topic])]


@pytest.mark.ros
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


@pytest.mark.ros
def test_kill_9_recorder_then_reindex(run, tmp_path):
    n = 1500
    out_dir = tmp_path / "rec"
    rec = run.recorder("/arm/joint_states", "-o", str(out_dir), "--chunk-size", "4096")
    run.publish([{"topic": "/arm/joint_states", "type": "js"}], n, rate=2000)
    per_chunk = 4096 // 100 + 1      # a message record here is about 100 bytes
    # every message is acknowledged (received); wait until the recorder has also written all
    # but the open chunk, then kill it mid-run
    assert _wait_for(lambda: _messages_in_complete_chunks(out_dir) >= n - per_chunk, 30.0), \
        f"the recorder wrote {_messages_in_complete_chunks(out_dir)} of {n} messages"
    rec.kill()
    rec.wait(timeout=10)
    assert not (out_dir / "metadata.yaml").exists()
    report = reindex(out_dir)
    assert report.files[0].status == "recovered"
    bag = BagReader(out_dir)
    got = js_numbers(bag, "/arm/joint_states")
    assert got == list(range(len(got)))                 # nothing lost before the cut
    assert n - per_chunk <= len(got) <= n               # at most the open chunk is missing
    assert verify(out_dir).ok


@pytest.mark.ros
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
    # Best effort: how many arrive depends on the machine's load (123 of 200 were seen on a
    # loaded 2-core CI machine), so the count is not asserted beyond "some". What is
    # load-independent: each recorded message is one that was sent, byte for byte, and they
    # are in the order sent (no duplicates, nothing invented or reordered).
    sent = {serialize(Float64MultiArray(data=[float(i)] * 36)): i for i in range(200)}
    recorded = [m.data for m in all_bag.messages(["/t/b/matrix"])]
    assert len(recorded) == matrix.count >= 1
    unknown = [d for d in recorded if d not in sent]
    assert not unknown, f"{len(unknown)} recorded message(s) were never sent"
    order = [sent[d] for d in recorded]
    assert order == sorted(set(order)), "best-effort messages recorded out of order or twice"
    # the reliable topic in the same bag is complete whatever the load
    assert js_numbers(all_bag, "/t/a/joints") == list(range(200))
    meta = yaml.safe_load((tmp_path / "all" / "metadata.yaml").read_text())
    stored = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
              for t in meta["rosbag2_bagfile_information"]["topics_with_message_count"]}
    assert stored["/t/b/matrix"][0]["reliability"] == "best_effort"
    assert verify(tmp_path / "all").ok


@pytest.mark.ros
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


@pytest.mark.ros
def test_bad_arguments_are_one_line_errors(run, tmp_path):
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "x").write_text("")
    for args in (["-o", str(tmp_path / "nothing")],
                 ["/x", "-o", str(tmp_path / "busy")],
                 ["--regex", "(", "-o", str(tmp_path / "re")]):
        result = subprocess.run([sys.executable, "-m", "arm_rostools.record", *args],
                                env=run.env, capture_output=True, text=True, timeout=60)
        assert result.returncode == 2, result.stderr
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("arm_recorder: error: "), result.stderr


def test_custom_data_file_entries_reach_metadata_and_bad_files_are_one_line(tmp_path):
    """``--custom-data-file``: a YAML mapping of strings (values across lines), overridden by
    ``--custom-data``; anything else is refused before recording."""
    import argparse

    from arm_rostools.bags.errors import BagError
    from arm_rostools.cli.record import _custom_data_file, add_record_arguments

    good = tmp_path / "custom.yaml"
    good.write_text("provenance: |\n  two\n  lines\nkey: a\n")
    assert _custom_data_file("out", str(good)) == {"provenance": "two\nlines\n", "key": "a"}
    parser = argparse.ArgumentParser()
    add_record_arguments(parser)
    args = parser.parse_args(["-o", "x", "--custom-data-file", str(good)])
    assert args.custom_data_file == str(good)
    for text in ("- a list\n", "key: 3\n", ": : :\n"):
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        with pytest.raises(BagError, match="custom-data-file"):
            _custom_data_file("out", str(bad))


def test_custom_data_items_override_the_file_and_must_be_key_value(tmp_path):
    """What ``arm record`` hands the library as ``custom_metadata``: the file's entries, then
    the ``--custom-data`` items over them (a value may hold ``=``)."""
    from arm_rostools.bags.errors import BagError
    from arm_rostools.cli.record import custom_metadata

    entries = tmp_path / "custom.yaml"
    entries.write_text("a: from file\nb: kept\n")
    assert custom_metadata("out", str(entries), ["a=given", "c=x=y"]) == {
        "a": "given", "b": "kept", "c": "x=y"}
    assert custom_metadata("out", None, []) == {}
    for bad in ("novalue", "=value"):
        with pytest.raises(BagError, match=f"--custom-data '{bad}' is not KEY=VALUE"):
            custom_metadata("out", None, [bad])
