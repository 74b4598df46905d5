"""The stage node base: bad parameters and bad stage references are one line and exit 2,
whatever the stage (the IK node, the generic runner). Samples, failures and progress through
the node base are covered by the live graph tests (test_live_graph.py, test_pipeline.py)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from arm_rostools.ros_env import DomainLease, ros_environment

pytestmark = pytest.mark.ros


def _node(*argv: str) -> subprocess.CompletedProcess:
    with DomainLease() as lease:
        return subprocess.run([sys.executable, "-m", *argv], env=ros_environment(lease.domain_id),
                              capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("params,message", [
    (["w_q:=big"], "arm_ik: error: Trying to set parameter 'w_q' to 'big' of type 'STRING', "
                   "expecting type 'DOUBLE'"),
    (["side:=right"], "arm_ik: error: cockpit 'collective' is held with the left hand, not the "
                      "right one"),
    (["cockpit:=/nonexistent.yaml"], "arm_ik: error: /nonexistent.yaml"),
    (["preset:=giant"], "arm_ik: error: "),
])
def test_bad_parameters_are_one_line_and_exit_2(params, message):
    args = [a for p in params for a in ("-p", p)]
    r = _node("arm_ik.node", "--ros-args", *args)
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith(message) and r.stderr.count("\n") == 1, r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("argv,message", [
    ([], "usage: python -m arm_pipeline.node"),
    (["no_such_module:Stage"], "arm_pipeline.node: error: cannot load stage "
                               "'no_such_module:Stage'"),
    (["arm_ik.stage"], "arm_pipeline.node: error: cannot load stage 'arm_ik.stage'"),
    (["arm_ik.stage:IKStage", "--ros-args", "-p", "marker_rate:=fast"],
     "arm_ik: error: Trying to set parameter 'marker_rate'"),
])
def test_generic_runner_errors(argv, message):
    r = _node("arm_pipeline.node", *argv)
    assert r.returncode == 2, r.stderr
    assert r.stderr.startswith(message) and r.stderr.count("\n") == 1, r.stderr
