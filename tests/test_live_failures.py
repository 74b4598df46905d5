"""How a live run fails: a stage that cannot process a sample, and a stage process killed
mid-run."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from conftest import short_log, unreachable_cockpit

from arm_bringup.live import run
from arm_bringup.stages import PIPELINE
from arm_rostools.bags import BagReader, verify

pytestmark = pytest.mark.ros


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
    # the IK's own status, even when the launcher's stop comes while it drains its outputs
    assert "arm_ik exited with code 1" in r.stdout and "Traceback" not in r.stdout + r.stderr
    bag = BagReader(tmp_path / "live")
    counts = {t.name: t.count for t in bag.topics}
    assert counts.get("/arm/joint_kinematics", 0) == 0
    assert counts["/diagnostics"] >= 1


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


@pytest.mark.parametrize("how", ["ROS_DOMAIN_ID", "--domain-id"])
def test_a_domain_held_by_another_run_is_refused_in_one_line(tmp_path, monkeypatch, capsys,
                                                             how):
    """``ROS_DOMAIN_ID=N arm run`` (or ``--domain-id N``) runs in exactly N, so a domain that
    another run or test holds is refused: one line, exit 2, nothing written."""
    from arm_bringup.cli.main import main
    from arm_rostools.ros_env import DomainLease

    log = short_log(tmp_path, 30)
    with DomainLease() as held:
        argv = ["run", str(log), "-o", str(tmp_path / "live"), "--no-report"]
        if how == "ROS_DOMAIN_ID":
            monkeypatch.setenv("ROS_DOMAIN_ID", str(held.domain_id))
        else:
            argv += ["--domain-id", str(held.domain_id)]
        code = main(argv)
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert f"ROS domain {held.domain_id} is in use" in err
    assert not (tmp_path / "live").exists()
