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


@pytest.mark.parametrize("params,message", [
    (["muscle_weights:=[1.0, 2.0]"], "arm_dynamics: error: parameter 'muscle_weights': "),
    (["muscle_weights:=[" + ", ".join(["-1.0"] * 25) + "]"],
     "arm_dynamics: error: muscle weights must be 25 positive numbers"),
    (["reserve_optimal_torque:=0.0"],
     "arm_dynamics: error: reserve optimal torque must be positive"),
    (["side:=middle"], "arm_dynamics: error: "),
])
def test_bad_dynamics_parameters_are_one_line_and_exit_2(params, message):
    args = [a for p in params for a in ("-p", p)]
    r = _node("arm_dynamics.node", "--ros-args", *args)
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


def test_acknowledgement_wait_survives_a_shutdown_during_the_wait(monkeypatch):
    """SIGINT shuts the context down at any moment; if it lands inside wait_for_all_acked,
    rclpy raises 'publisher's context is invalid': the node base must end quietly then (it
    exited 1 with a traceback once in a fresh-clone run), and still raise while running."""
    import rclpy
    from rclpy.context import Context
    from rclpy.impl.implementation_singleton import rclpy_implementation

    from arm_ik.stage import IKStage
    from arm_pipeline.node import StageNode

    class ShutsDownThenFails:
        def __init__(self, ctx, shut):
            self.ctx, self.shut = ctx, shut

        def wait_for_all_acked(self, timeout):
            if self.shut:
                self.ctx.try_shutdown()
            raise rclpy_implementation.RCLError("publisher's context is invalid")

    with DomainLease() as lease:
        for key, value in ros_environment(lease.domain_id).items():
            if key.startswith("ROS_"):
                monkeypatch.setenv(key, value)
        ctx = Context()
        rclpy.init(context=ctx, domain_id=lease.domain_id)
        node = StageNode(IKStage, context=ctx)
        try:
            real = node.pubs
            node.pubs = {"/x": ShutsDownThenFails(ctx, shut=False)}
            with pytest.raises(rclpy_implementation.RCLError):
                node.wait_for_acknowledgements(0.1)  # a real error while running is not hidden
            node.pubs = {"/x": ShutsDownThenFails(ctx, shut=True), "/y": None}
            node.wait_for_acknowledgements(0.1)  # returns: shut down under us
            assert not ctx.ok()
            node.pubs = real
        finally:
            node.destroy_node()
            rclpy.try_shutdown(context=ctx)
