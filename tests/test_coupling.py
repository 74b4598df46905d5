"""The collective-bounce loop (arm_coupling): the hover rotorcraft against its closed forms, the
pilot transfer functions' realisation, the closed loop's roots against its characteristic
equation, the frequency domain and a time-domain integration."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arm_coupling.elements import Actuator, ForwardPath
from arm_coupling.errors import GearingError, PilotModelError, RotorcraftParameterError
from arm_coupling.loop import NO_ELEMENTS, BounceLoop, analyse, measured_oscillation
from arm_coupling.pilots import PassivePilot, second_order
from arm_coupling.rotorcraft import HoverRotorcraft, load_rotorcraft

#: A lever-level arm like the sample's relaxed pilot: m [kg m²], r, k, and a sagging gain b.
ARM = second_order("arm-like", -0.14, 0.288, 1.45, 9.24)
#: A Mayo-shaped pilot (the mesomorph's poles and zero) with a sagging static gain.
MAYO_SHAPE = PassivePilot("mayo-shape", (4.02, 555.4), (1.0, 13.31, 555.4)).scaled(-0.015)


@pytest.fixture(scope="module")
def bo105():
    return load_rotorcraft("bo105")


# ------------------------------------------------------------------------------ the vehicle
#: Padfield 2007, Appendix 4B, the Helisim hover stability and control matrices (z down):
#: Z_w [1/s] and Z_θ0 [m/s² per rad], as transcribed in the HEROES toolbox (UPM).
PADFIELD_HOVER = {"bo105": (-0.3220, -92.9573), "lynx": (-0.3108, -93.9179)}


@pytest.mark.parametrize("name", sorted(PADFIELD_HOVER))
def test_the_model_reproduces_padfields_hover_heave_derivatives(name):
    """The published behaviour: with the coning residualised, our heave damping and collective
    derivative are Padfield's Helisim values within 1 % (measured: Bo105 −0.87 % / −0.18 %,
    Lynx −0.65 % / −0.05 %; Helisim has more in it: twist, tip loss, its inflow model)."""
    z_w, z_theta = load_rotorcraft(name).quasi_static_derivatives()
    published_w, published_theta = PADFIELD_HOVER[name]
    assert z_w == pytest.approx(published_w, rel=0.01)
    assert z_theta == pytest.approx(-published_theta, rel=0.01)  # z up here
    print(f"\n{name}: Z_w {z_w:.4f} (Padfield {published_w}), Z_theta {z_theta:.3f} "
          f"(Padfield {-published_theta})")


def test_the_heave_root_is_padfields_quasi_static_heave_damping(bo105):
    """The slow real root of heave + coning + inflow approaches Padfield's closed-form hover
    Z_w (the flap quasi-static); the coning's dynamics shift it by 0.2 % for the Bo105."""
    closed = bo105.heave_damping_quasi_static()
    model = bo105.heave_root()
    assert bo105.quasi_static_derivatives()[0] == pytest.approx(closed, rel=1e-12)
    assert closed < 0 and model < 0
    assert model == pytest.approx(closed, rel=0.01)
    print(f"\nBo105 hover heave damping: model {model:.5f} 1/s, Padfield's closed form "
          f"{closed:.5f} 1/s ({(model / closed - 1) * 100:+.2f} %)")


def test_clamped_coning_with_frozen_inflow_is_the_textbook_flap_mode(bo105):
    """Ω(−γ/16 ± i sqrt(λβ² − (γ/16)²)) exactly (Johnson 1980; Padfield 2007)."""
    roots = bo105.eigenvalues(inflow_feedback=False, clamped=True)
    flap = np.sort_complex(roots[np.abs(roots) > 1e-9])
    np.testing.assert_allclose(flap, bo105.coning_roots_clamped(), rtol=1e-12)
    zeta = -flap[0].real / abs(flap[0])
    assert zeta == pytest.approx(bo105.lock_number / (16 * bo105.flap_frequency_ratio),
                                 rel=1e-12)


def test_the_bo105_numbers_agree_with_the_books_derived_ones(bo105):
    """Padfield's table prints γ = 5.087 and λβ² = 1.248 for the Bo105: ours from its R, c, a,
    I_β and ρ is within 0.5 % (the book's rounding)."""
    assert bo105.lock_number == pytest.approx(5.087, rel=0.005)
    assert bo105.flap_frequency_ratio ** 2 == pytest.approx(1.248, rel=1e-4)
    assert bo105.thrust_coefficient == pytest.approx(2 * bo105.inflow_ratio ** 2, rel=1e-12)


def test_inflow_feedback_lowers_the_coning_damping_and_the_airframe_couples_it(bo105):
    frozen = bo105.coning_roots_clamped()
    coupled = bo105.coning_roots()
    zeta = lambda r: -r.real / abs(r)  # noqa: E731
    assert zeta(coupled[1]) < zeta(frozen[1])
    assert 0.1 < zeta(coupled[1]) < 0.3  # still a heavily damped mode


def test_a_collective_step_accelerates_the_airframe_at_the_quasi_static_rate(bo105):
    """Between the coning (8 Hz) and the heave (0.05 Hz), ẇ/δθ is the thrust derivative with the
    inflow's feedback, κ T_θ / M: P(j 2π·0.9 Hz) within 3 % of it."""
    r = bo105
    t_theta = r.blades * 0.5 * r.air_density * r.chord * r.lift_slope * r.rotor_speed ** 2 \
        * r.rotor_radius ** 3 / 3
    kappa = 16 * r.inflow_ratio / (16 * r.inflow_ratio + r.lift_slope * r.solidity)
    p = r.acceleration_response(0.9)
    assert abs(p) == pytest.approx(kappa * t_theta / r.mass, rel=0.03)


@pytest.mark.parametrize("change, message", [
    ({"mass": -1.0}, "mass must be a positive"),
    ({"rotor_speed": float("nan")}, "rotor_speed must be a positive"),
    ({"flap_frequency_ratio": 0.9}, "flap_frequency_ratio must be >= 1"),
    ({"blades": 0}, "blades must be a positive integer"),
    ({"chord": 5.0}, "cover more than the disc"),
])
def test_non_physical_rotorcraft_parameters_are_refused(bo105, change, message):
    values = {**bo105.__dict__, **change}
    with pytest.raises(RotorcraftParameterError, match=message):
        HoverRotorcraft(**values)


def test_rotorcraft_files_are_checked(tmp_path):
    bad = tmp_path / "heli.yaml"
    bad.write_text("name: x\nmass: 2000\n")
    with pytest.raises(RotorcraftParameterError, match="missing keys"):
        load_rotorcraft(str(bad))
    bad.write_text("name: x\nmass: 2000\nwingspan: 3\n")
    with pytest.raises(RotorcraftParameterError, match="unknown keys"):
        load_rotorcraft(str(bad))
    bad.write_text("mass: [1, 2\n")
    with pytest.raises(RotorcraftParameterError, match="not YAML"):
        load_rotorcraft(str(bad))
    with pytest.raises(RotorcraftParameterError, match="no such rotorcraft"):
        load_rotorcraft(str(tmp_path / "none.yaml"))


# ------------------------------------------------------------------------------ the pilot
@pytest.mark.parametrize("pilot", [ARM, MAYO_SHAPE])
def test_the_state_space_realises_the_transfer_function(pilot):
    a, b, c = pilot.state_space()
    for f in (0.0, 0.3, 1.7, 12.0):
        s = 2j * np.pi * f
        direct = (c @ np.linalg.solve(s * np.eye(a.shape[0]) - a, b))[0, 0]
        assert direct == pytest.approx(pilot.response(f), rel=1e-12)
    assert pilot.response(0.0) == pytest.approx(pilot.dc_gain, rel=1e-15)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(a)), pilot.poles, rtol=1e-12)


@pytest.mark.parametrize("num, den, message", [
    ((1.0, 2.0), (1.0, 3.0), "not strictly proper"),
    ((1.0,), (1.0, -1.0, 4.0), "must be stable"),
    ((1.0,), (1.0, 2.0, 0.0), "pole at s = 0"),
    ((float("inf"),), (1.0, 2.0), "finite"),
])
def test_unusable_pilot_models_are_refused(num, den, message):
    with pytest.raises(PilotModelError, match=message):
        PassivePilot("bad", num, den)


def test_a_second_order_pilot_needs_positive_m_r_k():
    with pytest.raises(PilotModelError, match="stiffness must be positive"):
        second_order("x", 0.1, 0.3, 1.0, 0.0)


# ------------------------------------------------------------------------------ the loop
@pytest.mark.parametrize("pilot", [ARM, MAYO_SHAPE])
def test_closed_loop_roots_solve_the_characteristic_equation(bo105, pilot):
    """Every root λ of the state matrix satisfies 1 − G P(λ) H(λ) = 0 (P, H evaluated by
    their own formulas at complex s)."""
    loop = BounceLoop(bo105, pilot)
    a_r, b_r, c_r, d_r = bo105.state_space()
    for g in (0.3, 1.0, 4.0):
        for lam in loop.eigenvalues(g):
            p = (c_r[:1] @ np.linalg.solve(lam * np.eye(3) - a_r, b_r))[0, 0] + d_r[0, 0]
            h = np.polyval(pilot.numerator, lam) / np.polyval(pilot.denominator, lam)
            assert abs(1.0 - g * p * h) < 1e-7 * max(1.0, abs(g * p * h)), (g, lam)


@pytest.mark.parametrize("pilot", [ARM, MAYO_SHAPE])
def test_the_critical_gearing_is_where_the_nyquist_curve_meets_one(bo105, pilot):
    """At G_crit a root sits on the imaginary axis at ω_c; there ∠PH = 0 and G |PH| = 1."""
    loop = BounceLoop(bo105, pilot)
    g_crit = loop.critical_gearing()
    assert g_crit is not None
    assert abs(loop.spectral_abscissa(g_crit)) < 1e-9
    assert loop.spectral_abscissa(0.999 * g_crit) < 0 < loop.spectral_abscissa(1.001 * g_crit)
    omega = abs(loop.eigenvalues(g_crit)[0].imag)
    ph = loop.loop_response(omega / (2 * np.pi))
    assert abs(np.angle(ph)) < 1e-6
    assert g_crit * abs(ph) == pytest.approx(1.0, rel=1e-6)


@pytest.mark.parametrize("path", [NO_ELEMENTS, ForwardPath(0.01, Actuator(10.0, 0.7))],
                         ids=["no lags", "delay and actuator"])
@pytest.mark.parametrize("pilot", [ARM, MAYO_SHAPE])
@pytest.mark.parametrize("where", ["nominal", "past critical"])
def test_the_bounce_roots_decay_or_grow_in_time_as_the_eigenvalues_say(bo105, pilot, where,
                                                                      path):
    """Integrate ẋ = A x (DOP853) from the bounce mode's shape and measure its decay or growth
    rate and frequency from the peaks (:func:`arm_coupling.loop.measured_oscillation`): within
    1 % of Re and Im of the root, without lags and with a 10 ms delay and a 10 Hz actuator."""
    result = analyse(bo105, pilot, 0.5, path=path)
    loop = BounceLoop(bo105, pilot, path=path)
    g = 0.5 if where == "nominal" else 1.05 * result.critical_gearing
    roots, vectors = np.linalg.eig(loop.matrix(g))
    target = result.bounce_root if where == "nominal" else loop.eigenvalues(g)[0]
    k = int(np.argmin(np.abs(roots - complex(target.real, abs(target.imag)))))
    lam, v = roots[k], vectors[:, k]
    period = 2 * np.pi / abs(lam.imag)
    t, x = loop.simulate(g, (v / np.abs(v).max()).real, 8 * period, samples=16001)
    sigma, omega = measured_oscillation(t, x[:, 0] / np.abs(x[:, 0]).max())
    assert sigma == pytest.approx(lam.real, rel=0.01, abs=1e-3 * abs(lam))
    assert omega == pytest.approx(abs(lam.imag), rel=0.01)
    print(f"\n{pilot.name} at G = {g:.4g}: root {lam.real:+.5f} ± {abs(lam.imag):.5f}j, "
          f"measured {sigma:+.5f} ± {omega:.5f}j")


def test_past_critical_a_generic_disturbance_grows_at_the_bounce_rate(bo105):
    """From a heave gust (w = 1 m/s), every other root decays: late in the response the growth
    of the peaks is the crossing root's real part."""
    loop = BounceLoop(bo105, MAYO_SHAPE)
    g = 1.1 * loop.critical_gearing()
    lam = loop.eigenvalues(g)[0]
    x0 = np.zeros(loop.size)
    x0[0] = 1.0
    period = 2 * np.pi / abs(lam.imag)
    t, x = loop.simulate(g, x0, 60 * period, samples=60001)
    late = t > 40 * period
    sigma, omega = measured_oscillation(t[late], x[late, 0] / np.abs(x[late, 0]).max())
    assert sigma == pytest.approx(lam.real, rel=0.01)
    assert omega == pytest.approx(abs(lam.imag), rel=0.01)


@pytest.mark.parametrize("sigma", [-0.23, 0.2])
def test_one_period_of_moving_average_takes_a_slow_mode_out_of_the_measurement(sigma):
    """e^(σt) sin(ωt) on a slow mode 3 e^(-0.03 t) ten times its size: measured plainly, the
    peaks follow the slow mode (σ off by far more than 1 %); with the period's moving average
    taken out, σ within 1 % and ω within 0.1 % of the analytic values."""
    omega = 10.0
    t = np.arange(0.0, 6.0, 2e-3)
    y = np.exp(sigma * t) * np.sin(omega * t) + 3.0 * np.exp(-0.03 * t)
    plain = measured_oscillation(t, y)
    assert abs(plain[0] - sigma) > 0.1
    measured = measured_oscillation(t, y, 2 * np.pi / omega)
    assert measured[0] == pytest.approx(sigma, rel=0.01)
    assert measured[1] == pytest.approx(omega, rel=1e-3)


def test_analyse_reports_a_consistent_bounce_mode(bo105):
    result = analyse(bo105, MAYO_SHAPE, 0.5)
    assert result.margin == pytest.approx(result.critical_gearing / 0.5)
    assert result.bounce_damping_ratio == pytest.approx(
        -result.bounce_root.real / abs(result.bounce_root))
    assert any(abs(r - result.bounce_root) < 1e-9 * abs(r) for r in result.roots)
    # below the critical gearing the bounce mode is damped
    assert result.bounce_damping_ratio > 0
    assert math.isclose(result.bounce_frequency_hz, result.bounce_root.imag / (2 * np.pi))


def test_a_pilot_that_never_destabilises_reports_no_critical_gearing(bo105):
    tiny = ARM.scaled(1e-6)
    result = analyse(bo105, tiny, 0.5, max_gearing=10.0)
    assert result.critical_gearing is None and result.margin is None
    assert result.bounce_damping_ratio > 0


@pytest.mark.parametrize("bad", [0.0, -0.5, float("nan")])
def test_gearing_must_be_positive(bo105, bad):
    with pytest.raises(GearingError):
        analyse(bo105, ARM, bad)


def test_a_loop_unstable_at_the_lowest_gearing_is_refused_not_reported(bo105):
    """A pilot a million times the arm's gain loses stability below G = 0.01: that is an error
    naming the causes, not a critical gearing at the scan's edge."""
    from arm_coupling.errors import CouplingError

    loop = BounceLoop(bo105, ARM.scaled(1e6))
    assert loop.spectral_abscissa(1e-2) > 0
    with pytest.raises(CouplingError, match="unstable already at G = 0.01"):
        loop.critical_gearing(100.0)
