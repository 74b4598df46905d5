"""The bounce loop with the nonlinear arm (issue 21 item 5, arm_bringup.studies.bounce.nonlinear):
the forward-dynamics arm closed with the Bo105 through a 10 ms delay, a 10 Hz actuator and the
gearing, against the same loop with the arm's linearisation with both free motions, from rest
after a small heave gust: below G_crit the histories agree within 1 % of their peaks, past it
the nonlinear arm grows at the linear loop's bounce rate."""

from __future__ import annotations

import numpy as np
import pytest

from arm_bringup.studies.bounce.nonlinear import (
    constrained_pilot,
    simulate_linear,
    simulate_nonlinear,
)
from arm_coupling.elements import Actuator, ForwardPath
from arm_coupling.loop import BounceLoop, measured_oscillation
from arm_coupling.rotorcraft import load_rotorcraft
from arm_dynamics.forward import hold
from arm_impedance.constrained import constrained_lever
from arm_impedance.linearisation import linearise
from arm_impedance.stage import COLLECTIVE_AXIS, COLLECTIVE_PIVOT
from arm_impedance.variants import variants

# each test integrates the 16-state arm with the vehicle for 10-12 s of flight: seconds each
pytestmark = pytest.mark.integration

STABLE = 5  # 27.5 s: the full stiffness is positive on the lever
PATH = ForwardPath(0.01, Actuator(10.0, 0.7))


@pytest.fixture(scope="module")
def setup(instants):
    model, (_, q, _, a, g) = instants
    arm = hold(model, q[STABLE], a[STABLE], COLLECTIVE_PIVOT, COLLECTIVE_AXIS)
    rest = linearise(model, q[STABLE], np.zeros(7), a[STABLE], g[STABLE])
    linear = constrained_lever(model, rest, variants(rest).joint_stiffness[3])
    pilot = constrained_pilot(linear)
    craft = load_rotorcraft("bo105")
    return arm, linear, pilot, craft, BounceLoop(craft, pilot, path=PATH).critical_gearing()


def test_the_constrained_pilot_is_the_linear_model_with_both_free_motions(setup):
    _, linear, pilot, _, _ = setup
    f = np.array([0.0, 0.3, 1.0, 3.0, 6.0])
    assert np.abs(pilot.response(f) - linear.response(f)).max() \
        < 1e-9 * np.abs(linear.response(f)).max()


def test_below_g_crit_the_nonlinear_loop_follows_the_linear_one(setup):
    arm, _, pilot, craft, g_crit = setup
    g = 0.9 * g_crit
    nl = simulate_nonlinear(arm, craft, g, 10.0, 0.01, path=PATH)
    t, w, phi = simulate_linear(pilot, craft, g, 10.0, 0.01, path=PATH)
    assert np.array_equal(t, nl.t)
    assert np.abs(nl.heave_velocity - w).max() < 0.01 * np.abs(w).max()
    assert np.abs(nl.lever_angle - phi).max() < 0.01 * np.abs(phi).max()
    # the pitch is the geared lever through the delay and the actuator: it follows the lever
    assert np.abs(nl.pitch).max() == pytest.approx(g * np.abs(phi).max(), rel=0.3)


def test_past_g_crit_the_nonlinear_arm_grows_as_the_linear_loop_does(setup):
    """Both histories' second halves, measured alike with the slow heave subsidence taken out
    (a moving average over one bounce period): the linear loop's growth is its bounce root's
    within 0.1 %, the nonlinear arm's within 1 %; the frequencies within 0.1 %."""
    arm, _, pilot, craft, g_crit = setup
    g = 1.1 * g_crit
    loop = BounceLoop(craft, pilot, path=PATH)
    root = loop.eigenvalues(g)[0]
    assert root.real > 0
    nl = simulate_nonlinear(arm, craft, g, 12.0, 0.01, path=PATH)
    t, _, phi = simulate_linear(pilot, craft, g, 12.0, 0.01, path=PATH)
    late = nl.t > 6.0
    period = 2 * np.pi / abs(root.imag)
    sigma, omega = measured_oscillation(nl.t[late], nl.lever_angle[late], period)
    sigma_lin, omega_lin = measured_oscillation(t[late], phi[late], period)
    assert sigma_lin == pytest.approx(root.real, rel=1e-3)
    assert omega_lin == pytest.approx(abs(root.imag), rel=1e-3)
    assert sigma == pytest.approx(root.real, rel=0.01)
    assert omega == pytest.approx(abs(root.imag), rel=1e-3)


def test_the_study_s_nonlinear_runs_are_the_library_s(setup, tmp_path):
    """``nonlinear_coupled`` on a run of the sample's first 30 s (instants 2.5 ... 27.5 s):
    it takes the reference instant or, when the arm is not stable there with the full
    stiffness, the stable instant nearest it; its runs match the eigenvalues as above and its
    files carry the same numbers."""
    import csv

    from conftest import short_log

    from arm_bringup.batch import process
    from arm_bringup.studies.bounce import compute
    from arm_bringup.studies.bounce.files import write_study
    from arm_bringup.studies.bounce.nonlinear import nonlinear_coupled

    _, _, pilot, craft, g_crit = setup
    # the cockpit standing still, as the fixture's instants (activations solved in g alone)
    run = process(short_log(tmp_path, 2800), tmp_path / "run",
                  parameters={"airframe_acceleration": False}).output
    study = compute.run_study([run], craft, loop_path=PATH)
    assert [round(i.t, 1) for i in study.runs[0].instants] == [2.5, 7.5, 12.5, 17.5, 22.5, 27.5]
    assert round(compute.reference_instant(study)[1].t, 1) != 27.5
    result = nonlinear_coupled(study)
    assert result.t == pytest.approx(27.5) and result.note == ""
    # the run's instant is the IK reference's: the same linear loop
    assert result.critical_gearing == pytest.approx(g_crit, rel=1e-6)
    assert [c.factor for c in result.runs] == [0.9, 1.1]
    for c in result.runs:
        assert c.measured_linear[0] == pytest.approx(c.root.real, rel=1e-3)
        assert c.measured_nonlinear[0] == pytest.approx(c.root.real, rel=0.01)
        assert c.measured_nonlinear[1] == pytest.approx(c.root.imag, rel=1e-3)
        assert c.deviation < 0.01
    assert result.runs[0].root.real < 0 < result.runs[1].root.real
    paths = write_study(study, tmp_path / "out")
    assert {p.name for p in paths} >= {"nonlinear.csv", "nonlinear_modes.csv", "nonlinear.png"}
    modes = list(csv.DictReader(open(tmp_path / "out" / "nonlinear_modes.csv")))
    assert [float(r["nonlinear_measured_real_per_s"]) for r in modes] == pytest.approx(
        [c.measured_nonlinear[0] for c in result.runs], rel=1e-12)
    history = list(csv.DictReader(open(tmp_path / "out" / "nonlinear.csv")))
    assert len(history) == result.runs[0].nonlinear.t.size
    assert [float(r["nonlinear_lever_angle_rad_at_1.1_gcrit"]) for r in history] == \
        pytest.approx(result.runs[1].nonlinear.lever_angle, rel=1e-12, abs=1e-300)
