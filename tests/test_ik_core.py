"""The compiled IK (arm_ik.kernels) against the tests' numpy oracle and against the recorded
trajectory of the shipped sample (tests/data/ik_reference: first recorded from the numpy code
before the compiled core replaced it; re-recorded by tests/data/ik_reference/record.py when
issue 9 point 5 changed the model data and the cockpit, after the oracle reproduced the
compiled run on all 60,001 samples to 4e-15 rad in q, 3e-12 rad/s in qd, 2e-9 rad/s^2 in qdd,
with the same Newton iterations).

Tolerances. q must agree to 1e-9 rad. The velocity and acceleration levels take their
null-space references from backward differences, (q_k - q_{k-1})/h and (qd_k - qd_{k-1})/h,
which amplify rounding differences by 1/h = 1000 per level: qd agrees to ~1e-11 rad/s and qdd
to ~1e-8 rad/s^2 on accelerations of order 1 rad/s^2.
"""

import numpy as np
import pytest
from conftest import IK_REFERENCE, SAMPLE
from oracle import oracle_model
from oracle.tracker import LeverIK as OracleLeverIK

from arm_ik.cockpit import load_cockpit
from arm_ik.stage import NOMINAL_GUESS
from arm_ik.tracker import LeverIK
from arm_model import ArmModel


def _sine(n, h=1e-3, amp_deg=2.0, hz=0.5, start=0.0, cockpit_name="collective"):
    cockpit = load_cockpit(cockpit_name)
    t = start + np.arange(n) * h
    w, amp = 2 * np.pi * hz, np.radians(amp_deg)
    return (t, cockpit.reference_angle + amp * np.sin(w * t), amp * w * np.cos(w * t),
            -amp * w * w * np.sin(w * t))


# left arm on the collective, right arm on the stepper (the ectomorph cannot reach the collective)
@pytest.mark.parametrize("preset,cockpit_name", [
    ("collective_pilot", "collective"), ("endomorph", "collective"),
    ("collective_pilot", "stepper"), ("thesis_reference", "stepper"),
    ("ectomorph", "stepper"), ("endomorph", "stepper")])
def test_each_sample_equals_the_oracle(preset, cockpit_name):
    cockpit = load_cockpit(cockpit_name)
    model = ArmModel.preset(preset, cockpit.side)
    ik, oracle = LeverIK(model, cockpit), OracleLeverIK(oracle_model(model), cockpit)
    q0 = ik.initial_posture(cockpit.reference_angle, NOMINAL_GUESS)
    assert np.max(np.abs(q0 - oracle.initial_posture(cockpit.reference_angle, NOMINAL_GUESS))) \
        <= 1e-12
    ik.reset(q0)
    oracle.reset(q0)
    for k, args in enumerate(zip(*_sine(60, hz=2.0, amp_deg=4.0,
                                        cockpit_name=cockpit_name))):
        a, b = ik.step(*args), oracle.step(*args)
        assert a.iterations == b.iterations
        assert np.max(np.abs(a.q - b.q)) <= 1e-12, k
        assert np.max(np.abs(a.qd - b.qd)) <= 1e-10, k
        assert np.max(np.abs(a.qdd - b.qdd)) <= 1e-7, k
        for level in ("position_residual", "velocity_residual", "acceleration_residual"):
            assert np.max(np.abs(getattr(a, level) - getattr(b, level))) <= 1e-12, level


def test_track_equals_step_by_step_and_keeps_the_state():
    cockpit = load_cockpit("collective")
    model = ArmModel.preset("collective_pilot", "left")
    one, many = LeverIK(model, cockpit), LeverIK(model, cockpit)
    q0 = one.initial_posture(cockpit.reference_angle, NOMINAL_GUESS)
    one.reset(q0)
    many.reset(q0)
    t, angle, rate, acc = _sine(400)
    samples = [one.step(*args) for args in zip(t, angle, rate, acc)]
    first = many.track(t[:150], angle[:150], rate[:150], acc[:150])
    rest = many.track(t[150:], angle[150:], rate[150:], acc[150:])
    q = np.vstack([first.q, rest.q])
    assert np.array_equal(q, np.array([s.q for s in samples]))
    assert np.array_equal(np.vstack([first.qdd, rest.qdd]), np.array([s.qdd for s in samples]))
    assert np.array_equal(rest.residuals[-1, 1], samples[-1].velocity_residual)
    assert many.last.t == samples[-1].t


def test_track_stops_at_a_lever_jump_with_the_samples_before_it_kept():
    cockpit = load_cockpit("collective")
    ik = LeverIK(ArmModel.preset("collective_pilot", "left"), cockpit)
    ik.reset(ik.initial_posture(cockpit.reference_angle, NOMINAL_GUESS))
    t, angle, rate, acc = _sine(20)
    angle = angle.copy()
    angle[12:] += np.radians(10.0)
    from arm_ik.errors import TrajectoryJumpError

    with pytest.raises(TrajectoryJumpError, match=r"lever jump at t = 0\.012000 s"):
        ik.track(t, angle, rate, acc)
    assert ik.last.t == t[11]


@pytest.mark.integration
def test_full_shipped_sample_equals_todays_trajectory():
    """All 60,001 samples of the shipped log through the compiled tracker; compared with the
    recorded trajectory at every 50th sample (and the last)."""
    from arm_bringup.inputs import read_collective

    ref = np.load(IK_REFERENCE)
    samples = [s for s, _ in read_collective(SAMPLE).messages]
    assert len(samples) == int(ref["samples"])
    cockpit = load_cockpit("collective")
    ik = LeverIK(ArmModel.preset("collective_pilot", cockpit.side), cockpit)
    ik.reset(ik.initial_posture(samples[0].angle, NOMINAL_GUESS))
    t = np.array([s.stamp_ns for s in samples]) * 1e-9
    traj = ik.track(t, [s.angle for s in samples], [s.rate for s in samples],
                    [s.acceleration for s in samples])
    idx = ref["index"]
    assert np.array_equal(np.round(traj.t[idx] * 1e9).astype(np.int64), ref["stamp_ns"])
    assert np.max(np.abs(traj.q[idx] - ref["q"])) <= 1e-9
    assert np.max(np.abs(traj.qd[idx] - ref["qd"])) <= 1e-8
    assert np.max(np.abs(traj.qdd[idx] - ref["qdd"])) <= 1e-5
    assert np.array_equal(traj.iterations[idx], ref["iterations"])
    assert np.max(np.abs(traj.residuals)) <= 1e-9
