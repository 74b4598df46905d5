"""The batch path: arm import-log and arm process (no ROS graph)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import SAMPLE, short_log, unreachable_cockpit
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory

from arm_bringup.batch import (
    ProcessingError,
    import_to_bag,
    process,
)
from arm_bringup.logs import import_log
from arm_ik.cockpit import load_cockpit
from arm_pipeline.codecs.collective import decode as deserialize_collective
from arm_rostools.bags import BagReader, verify


def _arm(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "arm_bringup.cli", *args], capture_output=True,
                          text=True, timeout=300)


@pytest.mark.slow
def test_import_log_writes_the_trace_with_log_time_stamps(tmp_path):
    out, count = import_to_bag(SAMPLE, tmp_path / "sample")
    trace = import_log(SAMPLE)
    bag = BagReader(out)
    assert count == len(trace) == bag.topic("/inceptor/collective").count == 60001
    assert "SYNTHETIC" in bag.custom_metadata["provenance"]
    msgs = list(bag.messages(["/inceptor/collective"]))
    # the sample has the airframe's motion: its acceleration beside, one message per sample
    assert bag.topic("/airframe/acceleration").count == 60001
    for k in (0, 1, 12345, 60000):
        m = msgs[k]
        s = deserialize_collective(m.data)
        assert s.stamp_ns == m.log_time_ns == m.publish_time_ns == trace.stamps_ns[k]
        assert (s.angle, s.rate, s.acceleration) == (trace.angle[k], trace.rate[k],
                                                     trace.acceleration[k])
    assert verify(out).ok


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("process")
    log = short_log(tmp, 200)  # 2 s at 100 Hz -> ~2000 samples at 1 kHz
    summary = process(log, tmp / "run")
    return log, summary


@pytest.mark.integration
def test_process_writes_every_topic_and_verifies(short_run):
    log, summary = short_run
    bag = BagReader(summary.output)
    counts = {t.name: t.count for t in bag.topics}
    n = counts["/inceptor/collective"]
    assert n == len(import_log(log)) > 1900
    assert counts["/arm/joint_states"] == counts["/arm/joint_kinematics"] == n
    assert 0 < counts["/arm/muscles/markers"] < n and counts["/diagnostics"] >= 1
    assert counts == summary.counts
    report = verify(summary.output)
    assert report.ok, report.problems
    _decodes_in_rosbags(summary.output)


@pytest.mark.integration
def test_batch_joint_kinematics_hold_the_grip(short_run):
    """Decode the bag and check the hand against the lever, independently of the stage."""
    from arm_model import ArmModel

    _, summary = short_run
    bag = BagReader(summary.output)
    cockpit = load_cockpit("collective")
    model = cockpit.place(ArmModel.preset("collective_pilot", "left"))
    inputs = {m.log_time_ns: deserialize_collective(m.data)
              for m in bag.messages(["/inceptor/collective"])}
    checked = 0
    for m in bag.messages(["/arm/joint_kinematics"]):
        if checked > 40 and m.log_time_ns % 97 != 0:
            continue
        msg = deserialize_message(m.data, JointTrajectory)
        q = np.array(msg.points[0].positions)
        sample = inputs[m.log_time_ns]
        target = cockpit.grip_pose(sample.angle)
        p, r = model.hand_pose(q)
        assert np.allclose(p, target.position, atol=1e-9)
        assert np.allclose(r, target.rotation, atol=1e-9)
        qd = np.array(msg.points[0].velocities)
        assert np.allclose(model.hand_jacobian(q) @ qd,
                           cockpit.grip_twist(sample.angle, sample.rate), atol=1e-9)
        checked += 1
    assert checked > 40


@pytest.mark.integration
def test_existing_output_is_refused(short_run):
    log, summary = short_run
    r = _arm("process", str(log), "-o", str(summary.output))
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "already exists" in r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.integration
def test_unreachable_grip_fails_cleanly_and_keeps_the_partial_output(tmp_path):
    far = unreachable_cockpit(tmp_path)
    log = short_log(tmp_path, 20)
    r = _arm("process", str(log), "-o", str(tmp_path / "out"), "--cockpit", str(far))
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith("arm: error: ") and r.stderr.count("\n") == 1
    assert "beyond the arm's reach" in r.stderr and "partial output kept" in r.stderr
    assert not (tmp_path / "out").exists()
    partial = tmp_path / "out.partial" / "out"
    bag = BagReader(partial)
    diag = {t.name: t.count for t in bag.topics}
    assert diag["/diagnostics"] == 1 and diag["/arm/joint_kinematics"] == 0


@pytest.mark.integration
def test_missing_input_is_a_one_line_error(tmp_path):
    r = _arm("process", str(tmp_path / "nope.csv"), "-o", str(tmp_path / "o"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "nope.csv" in r.stderr


def test_processing_error_type():
    assert issubclass(ProcessingError, Exception)


def _decodes_in_rosbags(bag: Path) -> None:
    """The independent rosbags reader opens the bag and decodes every message."""
    from rosbags.highlevel import AnyReader

    with AnyReader([Path(bag)]) as reader:
        n = sum(1 for c, _, raw in reader.messages() if reader.deserialize(raw, c.msgtype))
    assert n == sum(t.count for t in BagReader(bag).topics)

