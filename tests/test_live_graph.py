"""The live graph (player -> IK -> dynamics -> recorder, separate processes) against the batch
path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import IMPEDANCE, bag_payloads, short_log
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory

from arm_bringup.batch import process
from arm_bringup.live import run
from arm_bringup.stages import PIPELINE
from arm_rostools.bags import BagReader, verify

pytestmark = pytest.mark.ros


def _kinematics(bag: Path) -> dict[int, np.ndarray]:
    out = {}
    for m in BagReader(bag).messages(["/arm/joint_kinematics"]):
        msg = deserialize_message(m.data, JointTrajectory)
        p = msg.points[0]
        out[msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec] = np.r_[
            p.positions, p.velocities, p.accelerations]
    return out


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("live")
    log = short_log(tmp, 300)  # 3 s at 100 Hz -> 2991 samples at 1 kHz
    out = process(log, tmp / "batch").output
    return log, _kinematics(out), out


@pytest.mark.parametrize("rate", [1.0, 1000.0])  # real time, and unthrottled
def test_live_graph_records_every_sample_and_equals_the_batch_path(batch, tmp_path, rate):
    log, expected, batch_bag = batch
    summary = run(log, tmp_path / "live", rate=rate)
    assert not summary.problems, summary.text()
    assert summary.per_sample == ["/inceptor/collective", "/arm/joint_states",
                                  "/arm/joint_kinematics", "/arm/joint_torques",
                                  "/arm/muscle_activations", "/arm/reserve_torques"]
    assert summary.per_sample == PIPELINE.per_sample_topics()
    for topic in summary.per_sample:
        assert summary.counts[topic] == summary.input_samples == len(expected)
    got = _kinematics(summary.output)
    assert got.keys() == expected.keys()
    worst = max(float(np.max(np.abs(got[k] - expected[k]))) for k in got)
    assert worst == 0.0, worst
    # stronger: the live nodes publish the very bytes the batch path writes
    assert bag_payloads(summary.output, summary.per_sample) == bag_payloads(batch_bag,
                                                                      summary.per_sample)
    # the 2.5 s frozen instant's impedance, the same bytes live and in batch
    live_impedance = bag_payloads(summary.output, IMPEDANCE)
    assert [len(live_impedance[t]) for t in IMPEDANCE] == [1] * len(IMPEDANCE)
    assert live_impedance == bag_payloads(batch_bag, IMPEDANCE)
    # the same custom metadata (provenance, preset, cockpit, stages, the input's import) but
    # which path wrote it
    live_md, batch_md = (dict(BagReader(b).custom_metadata) for b in (summary.output, batch_bag))
    assert live_md.pop("pipeline") == "live (arm run)"
    assert batch_md.pop("pipeline") == "batch (arm process)"
    assert live_md == batch_md and "SYNTHETIC" in live_md["provenance"]
    assert verify(summary.output).ok
    _decodes_in_rosbags(summary.output)


def test_a_renamed_log_with_a_bridge_watching_equals_the_batch_path(batch, tmp_path):
    """arm run with a column mapping (the log imported first, the bag played), the Foxglove
    bridge in the graph and a domain named: the same bytes as ``arm process`` of the
    standard log, in that domain, the bridge stopped with the graph, exit 0, and no folder
    the user did not name."""
    import socket

    log, _, batch_bag = batch
    lines = log.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("time,"))
    assert lines[header] == "time,collective_percent,airframe_z_m"
    renamed = tmp_path / "renamed.csv"
    renamed.write_text("\n".join([*lines[:header], "T_SEC,COLL_POS,Heave",
                                   *lines[header + 1:]]) + "\n")
    with socket.socket() as s:  # a free port for the bridge
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    from arm_rostools.ros_env import DomainLease

    with DomainLease() as probe:  # a free id, named as a user names one (--domain-id)
        domain = probe.domain_id
    summary = run(renamed, tmp_path / "live", rate=1000.0, foxglove_port=port,
                  columns={"time": "T_SEC", "collective_percent": "COLL_POS",
                           "airframe_z_m": "Heave"}, domain_id=domain)
    assert not summary.problems, summary.text()
    assert summary.domain_id == domain and f"(ROS_DOMAIN_ID {domain})" in summary.text()
    assert bag_payloads(summary.output, summary.per_sample) == bag_payloads(
        batch_bag, summary.per_sample)
    # the imported log lived in a temporary folder: only what the user named is written
    assert sorted(p.name for p in tmp_path.iterdir()) == ["live", "renamed.csv"]


def _decodes_in_rosbags(bag: Path) -> None:
    """The independent rosbags reader opens the bag and decodes every message."""
    from rosbags.highlevel import AnyReader

    with AnyReader([Path(bag)]) as reader:
        n = sum(1 for c, _, raw in reader.messages() if reader.deserialize(raw, c.msgtype))
    assert n == sum(t.count for t in BagReader(bag).topics)

