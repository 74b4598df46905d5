"""Bags written by arm_rostools.bags read back identically with our reader, mcap + mcap_ros2 and
rosbags, and follow rosbag2 Jazzy's layout (metadata.yaml v9, schemas, channel metadata)."""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

import pytest
import yaml
from builtin_interfaces.msg import Time
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from arm_rostools.bags import (
    BagCorruptError,
    BagError,
    BagExistsError,
    BagMissingError,
    BagReader,
    BagTruncatedError,
    BagWriter,
    UnknownTopicError,
    dump_profiles,
    make_profile,
    reindex,
    verify,
)
from arm_rostools.bags.mcap_io import MAGIC
from arm_rostools.cli import bag as cli_bag

SHARE = Path(sys.prefix) / "share"
T0 = 1_700_000_000_000_000_000
PROFILE = dump_profiles([make_profile(history="unknown", depth=0)])


# Trailing arrays are non-empty: rclpy's serialize_message leaves up to 4 bytes of alignment
# slack after a trailing empty sequence, which rosbags' deserializer rejects as "size mismatch"
# (the bytes are stored verbatim either way; mcap_ros2 and rclpy decode both).
def joint_state(i: int) -> bytes:
    msg = JointState(name=[f"j{k}" for k in range(7)], position=[i + 0.125 * k for k in range(7)],
                     velocity=[-float(i)] * 7, effort=[0.5] * 7)
    msg.header.stamp = Time(sec=i // 1000, nanosec=(i % 1000) * 1_000_000)
    return serialize_message(msg)


def trajectory(i: int) -> bytes:
    msg = JointTrajectory(joint_names=["collective"], points=[JointTrajectoryPoint(
        positions=[0.001 * i], velocities=[0.5], accelerations=[-0.25], effort=[0.0])])
    msg.header.stamp = Time(sec=i // 1000, nanosec=(i % 1000) * 1_000_000)
    return serialize_message(msg)


def matrix(i: int) -> bytes:
    msg = Float64MultiArray(data=[float(i + k) for k in range(36)])
    msg.layout.dim = [MultiArrayDimension(label="row", size=6, stride=36),
                      MultiArrayDimension(label="col", size=6, stride=6)]
    return serialize_message(msg)


TOPICS = [("/arm/joint_states", "sensor_msgs/msg/JointState", joint_state),
          ("/inceptor/collective", "trajectory_msgs/msg/JointTrajectory", trajectory),
          ("/arm/impedance/stiffness", "std_msgs/msg/Float64MultiArray", matrix)]


def write_bag(path: Path, n: int = 300, **kwargs) -> list[tuple[str, bytes, int, int]]:
    """Write n messages per topic (interleaved, 1 kHz); returns what was written."""
    written = []
    with BagWriter(path, **kwargs) as bag:
        for name, type_name, _ in TOPICS:
            bag.add_topic(name, type_name, PROFILE, None)
        for i in range(n):
            for k, (name, _, make) in enumerate(TOPICS):
                log = T0 + i * 1_000_000 + k * 1000
                pub = log - 20_000
                data = make(i)
                bag.write(name, data, log, pub)
                written.append((name, data, log, pub))
    return written


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory) -> tuple[Path, list]:
    path = tmp_path_factory.mktemp("bags") / "run"
    written = write_bag(path, chunk_size=16 * 1024, custom_metadata={"source": "synthetic"})
    return path, written


# -- round trip through three independent readers -----------------------------------------------

def test_our_reader_round_trip(small_bag):
    path, written = small_bag
    bag = BagReader(path)
    got = [(m.topic, m.data, m.log_time_ns, m.publish_time_ns) for m in bag.messages()]
    assert got == written  # written in log-time order already
    assert {t.name: t.count for t in bag.topics} == {name: 300 for name, _, _ in TOPICS}
    assert bag.custom_metadata == {"source": "synthetic"}
    assert bag.start_ns == T0 and bag.end_ns == written[-1][2]
    assert bag.duration_ns == written[-1][2] - T0
    only = list(bag.messages(["/inceptor/collective"]))
    assert [m.data for m in only] == [w[1] for w in written if w[0] == "/inceptor/collective"]
    assert all(m.type_name == "trajectory_msgs/msg/JointTrajectory" for m in only)


def test_mcap_and_mcap_ros2_read_it(small_bag):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path, written = small_bag
    with open(path / "run_0.mcap", "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        got = []
        decoded = []
        for _schema, channel, message, obj in reader.iter_decoded_messages(log_time_order=True):
            got.append((channel.topic, message.data, message.log_time, message.publish_time))
            decoded.append((channel.topic, obj))
    assert header.profile == "ros2"
    assert got == written
    # decoded content equals what was serialized
    js = [o for t, o in decoded if t == "/arm/joint_states"]
    assert list(js[7].position) == [7 + 0.125 * k for k in range(7)]
    traj = [o for t, o in decoded if t == "/inceptor/collective"]
    assert traj[5].points[0].positions == [0.005] and traj[5].joint_names == ["collective"]
    # Statistics, chunk and message indexes, one schema per type
    st = summary.statistics
    assert st.message_count == len(written) == 900
    assert st.message_start_time == T0 and st.message_end_time == written[-1][2]
    assert sorted(st.channel_message_counts.values()) == [300, 300, 300]
    assert st.chunk_count == len(summary.chunk_indexes) > 1
    assert all(ci.message_index_offsets for ci in summary.chunk_indexes)
    assert {s.name: s.encoding for s in summary.schemas.values()} == {
        t: "ros2msg" for _, t, _ in TOPICS}
    for channel in summary.channels.values():
        assert channel.message_encoding == "cdr"
        assert channel.metadata["offered_qos_profiles"] == PROFILE
        assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
    meta = [m for m in make_reader(open(path / "run_0.mcap", "rb")).iter_metadata()]
    assert [m.name for m in meta] == ["rosbag2"]
    serialized = yaml.safe_load(meta[0].metadata["serialized_metadata"])
    on_disk = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert serialized == on_disk


@pytest.mark.parametrize("target", ["dir", "mcap"])
def test_rosbags_reads_directory_and_bare_mcap(small_bag, target):
    from rosbags.rosbag2 import Reader

    path, written = small_bag
    with Reader(path if target == "dir" else path / "run_0.mcap") as reader:
        assert reader.message_count == len(written)
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts == {name: 300 for name, _, _ in TOPICS}
        got = [(c.topic, bytes(data), ts) for c, ts, data in reader.messages()]
        schemas = BagReader(path).schemas()
        for conn in reader.connections:
            assert conn.msgdef.data == schemas[conn.msgtype][1].decode()
            qos = conn.ext.offered_qos_profiles
            assert len(qos) == 1 and qos[0].depth == 0 and qos[0].reliability.name == "RELIABLE"
        if target == "dir":
            assert {c.digest for c in reader.connections} == {
                BagReader(path).topic(c.topic).type_hash for c in reader.connections}
    assert sorted(got, key=lambda g: g[2]) == [(n, d, log) for n, d, log, _ in written]


def test_rosbags_deserializes_with_bag_schemas(small_bag):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    path, _ = small_bag
    store = get_typestore(Stores.EMPTY)
    with Reader(path) as reader:
        for conn in reader.connections:
            store.register(get_types_from_msg(conn.msgdef.data, conn.msgtype))
        for conn, _, data in reader.messages():
            msg = store.deserialize_cdr(data, conn.msgtype)
            if conn.topic == "/arm/impedance/stiffness":
                assert len(msg.data) == 36 and msg.layout.dim[0].label == "row"


# -- rosbag2 layout ------------------------------------------------------------------------------

EXPECTED_METADATA = """\
rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 1000000
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  message_count: 3
  topics_with_message_count:
    - topic_metadata:
        name: /inceptor/collective
        type: trajectory_msgs/msg/JointTrajectory
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_179b33eba59d676f6d967ac71fe35e7ca2f64b2f3928f4a018cec115e213796e
      message_count: 2
    - topic_metadata:
        name: /clock
        type: rosgraph_msgs/msg/Clock
        serialization_format: cdr
        offered_qos_profiles: []
        type_description_hash: RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
      message_count: 1
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - tiny_0.mcap
  files:
    - path: tiny_0.mcap
      starting_time:
        nanoseconds_since_epoch: 1700000000000000000
      duration:
        nanoseconds: 1000000
      message_count: 3
  custom_data:
    source: "synthetic: not a real log"
  ros_distro: jazzy"""  # noqa: E501 (the type hashes, compared byte for byte)


def test_metadata_yaml_is_rosbag2_v9(tmp_path):
    from rosgraph_msgs.msg import Clock

    path = tmp_path / "tiny"
    with BagWriter(path, custom_metadata={"source": "synthetic: not a real log"}) as bag:
        bag.add_topic("/inceptor/collective", "trajectory_msgs/msg/JointTrajectory", PROFILE, None)
        bag.add_topic("/clock", "rosgraph_msgs/msg/Clock", None, None)
        bag.write("/inceptor/collective", trajectory(0), T0, T0 - 5)
        bag.write("/clock", serialize_message(Clock()), T0 + 500_000, T0 + 500_000)
        bag.write("/inceptor/collective", trajectory(1), T0 + 1_000_000, T0 + 999_000)
    text = (path / "metadata.yaml").read_text()
    hash_clock = [line for line in text.splitlines() if "RIHS01_692f" in line]
    assert hash_clock, "Clock type hash differs from this expected one: update the test"
    assert text == EXPECTED_METADATA
    assert sorted(p.name for p in path.iterdir()) == ["metadata.yaml", "tiny_0.mcap"]


def test_schema_text_is_rosbag2s_concatenation(small_bag):
    from mcap.reader import make_reader

    def msg(pkg, name):
        return (SHARE / pkg / "msg" / f"{name}.msg").read_text()

    sep = "\n" + "=" * 80 + "\n"
    expected = (msg("trajectory_msgs", "JointTrajectory")
                + sep + "MSG: std_msgs/Header\n" + msg("std_msgs", "Header")
                + sep + "MSG: builtin_interfaces/Time\n" + msg("builtin_interfaces", "Time")
                + sep + "MSG: trajectory_msgs/JointTrajectoryPoint\n"
                + msg("trajectory_msgs", "JointTrajectoryPoint")
                + sep + "MSG: builtin_interfaces/Duration\n"
                + msg("builtin_interfaces", "Duration"))
    path, _ = small_bag
    summary = make_reader(open(path / "run_0.mcap", "rb")).get_summary()
    schemas = {s.name: s for s in summary.schemas.values()}
    assert schemas["trajectory_msgs/msg/JointTrajectory"].data.decode() == expected
    # Float64MultiArray: each dependency once (MultiArrayDimension via MultiArrayLayout)
    text = schemas["std_msgs/msg/Float64MultiArray"].data.decode()
    assert [line for line in text.splitlines() if line.startswith("MSG: ")] == [
        "MSG: std_msgs/MultiArrayLayout", "MSG: std_msgs/MultiArrayDimension"]


def test_split_by_size_and_duration(tmp_path):
    from rosbags.rosbag2 import Reader

    by_size = tmp_path / "by_size"
    written = write_bag(by_size, n=400, chunk_size=8 * 1024, split_size_bytes=40 * 1024)
    meta = yaml.safe_load((by_size / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = meta["relative_file_paths"]
    assert len(files) >= 3 and files[:2] == ["by_size_0.mcap", "by_size_1.mcap"]
    assert [f["path"] for f in meta["files"]] == files
    assert sum(f["message_count"] for f in meta["files"]) == meta["message_count"] == len(written)
    bag = BagReader(by_size)
    assert [(m.topic, m.data, m.log_time_ns) for m in bag.messages()] == [
        (n, d, log) for n, d, log, _ in written]
    for entry, (_, st) in zip(meta["files"], bag.file_statistics()):
        assert entry["message_count"] == st.message_count
        assert entry["starting_time"]["nanoseconds_since_epoch"] == st.message_start_time
    with Reader(by_size) as reader:
        assert sum(1 for _ in reader.messages()) == len(written)
    assert verify(by_size).ok

    by_time = tmp_path / "by_time"
    write_bag(by_time, n=400, split_duration_s=0.1)
    meta = yaml.safe_load((by_time / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = meta["files"]
    assert len(files) == 4 and sum(f["message_count"] for f in files) == 1200
    assert all(f["duration"]["nanoseconds"] <= 100_000_000 for f in files)
    starts = [f["starting_time"]["nanoseconds_since_epoch"] for f in files]
    assert all(b - a > 100_000_000 for a, b in zip(starts, starts[1:]))


def test_metadata_counts_equal_mcap_statistics(small_bag):
    from mcap.reader import make_reader

    path, _ = small_bag
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    summary = make_reader(open(path / "run_0.mcap", "rb")).get_summary()
    st = summary.statistics
    assert meta["message_count"] == st.message_count
    assert meta["starting_time"]["nanoseconds_since_epoch"] == st.message_start_time
    assert meta["duration"]["nanoseconds"] == st.message_end_time - st.message_start_time
    by_topic = {c.topic: st.channel_message_counts[cid] for cid, c in summary.channels.items()}
    assert {t["topic_metadata"]["name"]: t["message_count"]
            for t in meta["topics_with_message_count"]} == by_topic


def test_verify_reports_ok_and_catches_tampering(small_bag, tmp_path):
    path, _ = small_bag
    report = verify(path)
    assert report.ok, report.problems
    assert report.decoded == report.messages == 900
    import shutil
    bad = tmp_path / "tampered"
    shutil.copytree(path, bad)
    text = (bad / "metadata.yaml").read_text().replace("message_count: 900", "message_count: 901")
    (bad / "metadata.yaml").write_text(text)
    report = verify(bad)
    assert not report.ok and "901" in report.problems[0]


def test_reindex_rebuilds_identical_metadata(small_bag, tmp_path):
    import shutil
    path, _ = small_bag
    copy = tmp_path / "run"
    shutil.copytree(path, copy)
    original = (copy / "metadata.yaml").read_text()
    (copy / "metadata.yaml").unlink()
    with pytest.raises(BagMissingError, match="reindex"):
        BagReader(copy)
    report = reindex(copy)
    assert [f.status for f in report.files] == ["ok"]
    assert (copy / "metadata.yaml").read_text() == original  # custom_data from the MCAP record


def test_a_plain_directory_is_not_a_bag_and_reindex_is_not_suggested(tmp_path, capsys):
    """A folder with no metadata.yaml and no .mcap file was never a bag: the error says so
    and does not send the user to reindex, which would find nothing; ``arm bag info`` of it
    is that line and exit 2."""
    from arm_bringup.cli.main import main

    plain = tmp_path / "plain"
    plain.mkdir()
    (plain / "notes.txt").write_text("not a bag")
    with pytest.raises(BagMissingError) as exc:
        BagReader(plain)
    assert "not a bag (no metadata.yaml and no .mcap file)" in str(exc.value)
    assert "reindex" not in str(exc.value) and str(plain) in str(exc.value)
    assert main(["bag", "info", str(plain)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "reindex" not in err


# -- bad input: one-line errors naming the file ---------------------------------------------------

def _one_line(exc: BagError, name: str) -> str:
    text = str(exc)
    assert "\n" not in text and name in text
    return text


def test_truncated_file_is_a_one_line_error(small_bag, tmp_path):
    import shutil
    path, _ = small_bag
    copy = tmp_path / "run"
    shutil.copytree(path, copy)
    mcap = copy / "run_0.mcap"
    mcap.write_bytes(mcap.read_bytes()[:-5000])
    with pytest.raises(BagTruncatedError) as info:
        BagReader(copy)
    assert "truncated" in _one_line(info.value, "run_0.mcap")
    with pytest.raises(BagTruncatedError):
        BagReader(mcap)


@pytest.mark.parametrize("content", [b"", b"this is not an mcap file at all\n" * 20,
                                     MAGIC + b"\x00" * 64])
def test_garbage_file_is_a_one_line_error(tmp_path, content):
    bad = tmp_path / "garbage.mcap"
    bad.write_bytes(content)
    with pytest.raises(BagCorruptError) as info:
        BagReader(bad)
    _one_line(info.value, "garbage.mcap")
    with pytest.raises(BagCorruptError) as info:
        reindex(bad)
    _one_line(info.value, "garbage.mcap")


def test_garbage_metadata_yaml(small_bag, tmp_path):
    import shutil
    path, _ = small_bag
    copy = tmp_path / "run"
    shutil.copytree(path, copy)
    (copy / "metadata.yaml").write_text("rosbag2_bagfile_information: [oops\n")
    with pytest.raises(BagCorruptError) as info:
        BagReader(copy)
    _one_line(info.value, "metadata.yaml")


def test_missing_bag_and_unknown_topic(small_bag, tmp_path):
    with pytest.raises(BagMissingError) as info:
        BagReader(tmp_path / "nope")
    _one_line(info.value, "nope")
    path, _ = small_bag
    with pytest.raises(UnknownTopicError) as info:
        list(BagReader(path).messages(["/no/such/topic"]))
    assert "/no/such/topic" in _one_line(info.value, "run")
    with BagWriter(tmp_path / "w") as bag:
        with pytest.raises(UnknownTopicError):
            bag.write("/undeclared", b"\x00\x01\x00\x00", T0, T0)
    with pytest.raises(BagExistsError):
        BagWriter(tmp_path / "w")


# -- CLI sub-commands ----------------------------------------------------------------------------

def _cli(argv: list[str]) -> tuple[int, str]:
    parser = argparse.ArgumentParser(prog="arm")
    cli_bag.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    out = io.StringIO()
    code = args.func(args, out=out)
    return code, out.getvalue()


def test_cli_bag_info_verify_reindex(small_bag):
    path, _ = small_bag
    code, text = _cli(["bag", "info", str(path)])
    assert code == 0
    lines = text.splitlines()
    assert lines[1] == "Files:             run_0.mcap"
    assert "Storage id:        mcap" in lines and "ROS Distro:        jazzy" in lines
    assert "Messages:          900" in lines
    assert lines[-3] == "Service:           0"
    assert lines[-1] == "Custom data:       source: synthetic"  # after rosbag2's fields
    assert ("Topic information: Topic: /arm/joint_states | Type: sensor_msgs/msg/JointState | "
            "Count: 300 | Serialization Format: cdr") in lines
    assert any(line.startswith("Duration:          0.299002000s") for line in lines)
    code, text = _cli(["bag", "verify", str(path)])
    assert code == 0 and "OK: 900/900" in text
    with pytest.raises(BagMissingError):
        _cli(["bag", "info", str(path.parent / "missing")])
