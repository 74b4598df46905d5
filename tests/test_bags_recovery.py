"""A bag whose writer process is killed (-9) mid-run is recovered by reindex: every message of
every complete chunk, nothing invented, a valid indexed bag that every reader opens."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import yaml
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from arm_rostools.bags import BagReader, BagTruncatedError, reindex, verify

WRITER = textwrap.dedent("""
    import sys, time
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from arm_rostools.bags import BagWriter
    bag = BagWriter(sys.argv[1], chunk_size=8 * 1024, custom_metadata={"run": "killed"})
    bag.add_topic("/arm/joint_states", "sensor_msgs/msg/JointState", None, None)
    i = 0
    while True:
        msg = JointState(name=["j0"], position=[float(i)], velocity=[0.0], effort=[0.0])
        msg.header.stamp.sec = i
        now = time.time_ns()
        bag.write("/arm/joint_states", serialize_message(msg), now, now - 1000)
        i += 1
        if i % 200 == 0:
            print(i, flush=True)
        time.sleep(0.0002)
""")


def complete_chunk_messages(path: Path) -> list[bytes]:
    """Messages inside complete Chunk records, read with mcap's own stream reader (independent
    of our scanner), stopping where the file is cut."""
    from mcap.records import Chunk, Message
    from mcap.stream_reader import StreamReader, breakup_chunk

    out: list[bytes] = []
    with open(path, "rb") as fh:
        try:
            for record in StreamReader(fh, skip_magic=False, emit_chunks=True).records:
                if isinstance(record, Chunk):
                    out.extend(r.data for r in breakup_chunk(record) if isinstance(r, Message))
        except Exception:  # the cut: EndOfFile / short read
            pass
    return out


def numbers(datas) -> list[int]:
    return [deserialize_message(d, JointState).header.stamp.sec for d in datas]


@pytest.mark.integration
def test_kill_9_writer_then_reindex(tmp_path):
    bag_dir = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(bag_dir)],
                            stdout=subprocess.PIPE, text=True)
    try:
        mcap = bag_dir / "killed_0.mcap"
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            if line and int(line) >= 1600 and mcap.exists() and mcap.stat().st_size > 40_000:
                break
        proc.kill()  # SIGKILL mid-run
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not (bag_dir / "metadata.yaml").exists()
    before = mcap.read_bytes()
    expected = complete_chunk_messages(mcap)
    assert len(expected) >= 1000
    with pytest.raises(BagTruncatedError):
        BagReader(mcap)

    report = reindex(bag_dir)

    [file_report] = report.files
    assert file_report.status == "recovered" and file_report.backup == "killed_0.mcap.bak"
    assert (bag_dir / "killed_0.mcap.bak").read_bytes() == before  # original kept
    bag = BagReader(bag_dir)
    got = [m.data for m in bag.messages()]
    assert got[:len(expected)] == expected            # every complete chunk, in order
    assert len(got) - len(expected) == file_report.salvaged  # + complete records of a cut chunk
    assert numbers(got) == list(range(len(got)))       # a gap-free prefix of what was written
    assert bag.topic("/arm/joint_states").count == len(got)
    assert verify(bag_dir).ok
    meta = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == len(got) == bag.message_count
    topic = meta["topics_with_message_count"][0]["topic_metadata"]
    assert topic["type_description_hash"].startswith("RIHS01_")

    from rosbags.rosbag2 import Reader
    with Reader(bag_dir) as reader:
        assert [bytes(d) for _, _, d in reader.messages()] == got

    # reindex again: nothing to recover, same result
    again = reindex(bag_dir)
    assert [f.status for f in again.files] == ["ok"] and again.message_count == len(got)


def test_cut_inside_a_chunk_salvages_complete_messages(tmp_path):
    """A file cut in the middle of an (uncompressed) chunk keeps that chunk's whole messages."""
    from rclpy.serialization import serialize_message

    from arm_rostools.bags import BagWriter

    src = tmp_path / "src"
    with BagWriter(src, chunk_size=1 << 20) as bag:  # one big chunk
        bag.add_topic("/x", "sensor_msgs/msg/JointState", None, None)
        for i in range(100):
            msg = JointState(name=["j"], position=[1.0], velocity=[1.0], effort=[1.0])
            msg.header.stamp.sec = i
            bag.write("/x", serialize_message(msg), 1_000 + i, 1_000 + i)
    data = (src / "src_0.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:len(data) // 2])
    report = reindex(cut, keep_backup=False)
    assert report.files[0].salvaged == report.message_count > 10
    got = numbers(m.data for m in BagReader(cut).messages())
    assert got == list(range(len(got)))
    assert not (tmp_path / "cut.mcap.bak").exists()
