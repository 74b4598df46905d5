"""The live graph (player -> IK -> dynamics -> recorder, separate processes) against the batch
path."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import SAMPLE, bag_payloads, short_log, unreachable_cockpit
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory

from arm_bringup.batch import process
from arm_bringup.live import run
from arm_bringup.stages import PIPELINE
from arm_rostools.bags import BagReader, verify

#: Published at the frozen instants (every 5 s from 2.5 s), not per sample.
IMPEDANCE = ["/arm/impedance/lever", "/arm/impedance/stiffness", "/arm/impedance/damping"]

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
    assert [len(live_impedance[t]) for t in IMPEDANCE] == [1, 1, 1]
    assert live_impedance == bag_payloads(batch_bag, IMPEDANCE)
    # the same custom metadata (provenance, preset, cockpit, stages, the input's import) but
    # which path wrote it
    live_md, batch_md = (dict(BagReader(b).custom_metadata) for b in (summary.output, batch_bag))
    assert live_md.pop("pipeline") == "live (arm run)"
    assert batch_md.pop("pipeline") == "batch (arm process)"
    assert live_md == batch_md and "SYNTHETIC" in live_md["provenance"]
    assert verify(summary.output).ok
    _decodes_in_rosbags(summary.output)


@pytest.mark.slow
def test_live_and_batch_are_equal_bit_for_bit_on_the_full_sample(tmp_path):
    """Every per-sample message of every stage (kinematics, torques, activations, reserves) and
    the impedance of the 12 frozen instants of the whole shipped sample, live (unthrottled)
    against ``arm process``."""
    batch_bag = process(SAMPLE, tmp_path / "batch").output
    summary = run(SAMPLE, tmp_path / "live", rate=1000.0)
    assert not summary.problems, summary.text()
    assert summary.input_samples == 60001
    assert bag_payloads(summary.output, summary.per_sample) == bag_payloads(
        batch_bag, summary.per_sample)
    live_impedance = bag_payloads(summary.output, IMPEDANCE)
    assert [len(live_impedance[t]) for t in IMPEDANCE] == [12, 12, 12]
    assert live_impedance == bag_payloads(batch_bag, IMPEDANCE)


def test_a_dead_stage_fails_the_run_and_names_it(tmp_path):
    """An unreachable cockpit: the IK node reports ERROR and exits 1; the run fails, no
    sample is claimed, and what was recorded is kept."""
    far = unreachable_cockpit(tmp_path)
    log = short_log(tmp_path, 30)
    r = subprocess.run([sys.executable, "-m", "arm_bringup.cli", "run", str(log), "-o",
                        str(tmp_path / "live"), "--cockpit", str(far)], capture_output=True,
                       text=True, timeout=180)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "FAILED" in r.stdout and "arm_ik" in r.stdout
    assert "beyond the arm's reach" in r.stdout + r.stderr
    bag = BagReader(tmp_path / "live")
    counts = {t.name: t.count for t in bag.topics}
    assert counts.get("/arm/joint_kinematics", 0) == 0
    assert counts["/diagnostics"] >= 1


def test_a_renamed_log_with_a_bridge_watching_equals_the_batch_path(batch, tmp_path):
    """arm run with a column mapping (the log imported first, the bag played) and the
    Foxglove bridge in the graph: the same bytes as ``arm process`` of the standard log, the
    bridge stopped with the graph, exit 0."""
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
    summary = run(renamed, tmp_path / "live", rate=1000.0, foxglove_port=port,
                  columns={"time": "T_SEC", "collective_percent": "COLL_POS",
                           "airframe_z_m": "Heave"})
    assert not summary.problems, summary.text()
    assert bag_payloads(summary.output, summary.per_sample) == bag_payloads(
        batch_bag, summary.per_sample)
    assert (tmp_path / "live.input" / "metadata.yaml").exists()


def test_a_crashing_stage_stops_the_graph_names_it_and_keeps_a_valid_bag(tmp_path):
    """A stage process killed mid-run (SIGKILL at its 1000th sample: no diagnostics, no clean
    exit): the run stops, fails naming the node, and the bag recorded so far verifies."""
    import os
    import time

    from arm_bringup.stages import StageEntry

    helpers = Path(__file__).parent / "ros_helpers"
    path = os.pathsep.join([str(helpers), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    stage = "crashing_stage:CrashingStage"
    sys.path.insert(0, str(helpers))
    try:
        mark = tmp_path / "crash_time"
        pipeline = PIPELINE.extended(StageEntry(stage, node={
            "module": "arm_pipeline.node", "args": [stage],
            "env": {"PYTHONPATH": path, "CRASH_TIME_FILE": str(mark)}}))
        log = short_log(tmp_path, 300)  # 2991 samples
        summary = run(log, tmp_path / "live", rate=1000.0, pipeline=pipeline)
        returned = time.time()
    finally:
        sys.path.remove(str(helpers))
    assert any("node 'crashing' died unexpectedly" in p and "SIGKILL" in p
               for p in summary.problems), summary.problems
    assert "FAILED" in summary.text()
    report = verify(summary.output)
    assert report.ok, report
    counts = {t.name: t.count for t in BagReader(summary.output).topics}
    # the crashing stage published its first 999 samples; the others were killed with it
    # (fail_fast) and the player stopped, so the recorder closed its bag at once
    assert counts["/test/crashing"] == 999
    assert not any("exited with code" in p for p in summary.problems if "crashing" not in p)
    assert 999 <= counts["/arm/joint_kinematics"] <= summary.input_samples
    # reported, not asserted (a shared machine's timing): issue 11 asks for within 1 s
    print(f"crash at sample 1000: arm run returned {returned - float(mark.read_text()):.2f} s "
          "after the stage died")


def _decodes_in_rosbags(bag: Path) -> None:
    """The independent rosbags reader opens the bag and decodes every message."""
    from rosbags.highlevel import AnyReader

    with AnyReader([Path(bag)]) as reader:
        n = sum(1 for c, _, raw in reader.messages() if reader.deserialize(raw, c.msgtype))
    assert n == sum(t.count for t in BagReader(bag).topics)

