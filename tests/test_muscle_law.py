"""Muscle constitutive law (SPEC 5, thesis eqs. 2.15-2.18): values, derivatives, saturation.

    x = l/L0, v = ldot/V0, V0 = 4 L0 /s
    f1 = exp(-40 (x-0.95)^4 + (x-0.95)^2)
    f2 = 1.6 - 1.6 exp(0.1/(v-1)^2 - 1.1/(v-1)^4)   (exactly 1.6 for v >= v_sat = 0.75)
    f3 = 1.3 atan(0.1 (x-0.22)^10)
    F  = F0 (f1 f2 a + f3)

Tolerances: hand values are compared at 1e-14 relative (1e-12 for f2, whose 1 - e^E cancels);
analytic derivatives against central differences with step h = 1e-6 at
|error| <= 2e-9 (1 + |derivative|): the difference formula's own error is
O(h^2 f''') + O(eps f / h), measured at <= 2.4e-10 on these grids.
"""

import math
import warnings

import numpy as np
import pytest

from arm_model import ArmModel
from arm_model import muscle_law as ml

H = 1e-6
X_GRID = np.linspace(0.2, 1.8, 3201)
V_GRID = np.concatenate([np.linspace(-3.0, 0.749, 3001), np.linspace(0.70, 0.749, 200)])


def central(fun, x, h=H):
    return (fun(x + h) - fun(x - h)) / (2.0 * h)


def assert_fd(analytic, numeric, tol=2e-9):
    err = np.abs(analytic - numeric)
    bound = tol * (1.0 + np.abs(numeric))
    worst = int(np.argmax(err / bound))
    assert np.all(err <= bound), (worst, analytic.flat[worst], numeric.flat[worst])


# ----------------------------------------------------------------------------- values by hand
@pytest.mark.parametrize("x, expected", [
    (0.95, 1.0),                                  # u = 0: exp(0)
    (1.3, math.exp(0.1225 - 0.60025)),            # u = 0.35: u^2 = 0.1225, 40 u^4 = 0.60025
    (0.55, math.exp(0.16 - 1.024)),               # u = -0.4: u^2 = 0.16, 40 u^4 = 1.024
    (0.45, math.exp(0.25 - 2.5)),                 # u = -0.5: u^2 = 0.25, 40 u^4 = 2.5
    (1.45, math.exp(0.25 - 2.5)),                 # u = +0.5: the same (even in u)
])
def test_f1_hand_values(x, expected):
    assert ml.f1(x) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("v, expected", [
    (0.0, 1.6 * (1.0 - math.exp(-1.0))),             # (v-1)^2 = 1: 0.1 - 1.1 = -1
    (-1.0, 1.6 * (1.0 - math.exp(0.025 - 0.06875))),  # (v-1)^2 = 4: 0.1/4, 1.1/16
    (0.5, 1.6 * (1.0 - math.exp(0.4 - 17.6))),        # (v-1)^2 = 0.25: 0.1/0.25, 1.1/0.0625
    (-3.0, 1.6 * (1.0 - math.exp(0.00625 - 0.004296875))),  # (v-1)^2 = 16: 0.1/16, 1.1/256
    (0.75, 1.6), (1.0, 1.6), (1.2, 1.6), (3.0, 1.6),  # saturated branch
])
def test_f2_hand_values(v, expected):
    assert ml.f2(v) == pytest.approx(expected, rel=1e-12, abs=1e-17)  # 1 - e^E cancels


def test_f2_is_slightly_negative_for_very_fast_shortening():
    # The formula itself (not a saturation artefact): the exponent is positive when
    # (v-1)^2 > 11, i.e. v < 1 - sqrt(11) = -2.317; f2(-3) = 1.6 (1 - e^0.001953125) < 0.
    assert ml.f2(-3.0) == pytest.approx(-0.0031280537456, rel=1e-10)
    assert ml.f2(1.0 - math.sqrt(11.0)) == pytest.approx(0.0, abs=1e-15)


@pytest.mark.parametrize("x, expected", [
    (0.22, 0.0),
    (1.22, 1.3 * math.atan(0.1)),                          # u = 1
    (1.3, 1.3 * math.atan(0.1 * 2.158924997272788)),       # 1.08^10
    (0.72, 1.3 * math.atan(0.1 / 1024.0)),                 # 0.5^10 = 1/1024
    (1.8, 1.3 * math.atan(0.1 * 96.95514708609896)),          # 1.58^10
])
def test_f3_hand_values(x, expected):
    assert ml.f3(x) == pytest.approx(expected, rel=1e-12, abs=1e-300)


def test_force_hand_values():
    L0 = np.array([0.2, 0.1, 0.3])
    F0 = np.array([1000.0, 500.0, 250.0])
    length = np.array([0.19, 0.13, 0.39])       # x = 0.95, 1.3, 1.3
    velocity = np.array([0.0, -0.4, 1.2])       # v = 0, -1, +1 (saturated)
    a = np.array([0.5, 1.0, 0.25])
    s = ml.evaluate(length, velocity, a, L0, F0)
    f3_095 = 1.3 * math.atan(0.1 * 0.73**10)
    f3_13 = 1.3 * math.atan(0.1 * 1.08**10)
    f1_13 = math.exp(0.1225 - 0.60025)
    expected = [
        1000.0 * (1.0 * 1.6 * (1.0 - math.exp(-1.0)) * 0.5 + f3_095),
        500.0 * (f1_13 * 1.6 * (1.0 - math.exp(0.025 - 0.06875)) * 1.0 + f3_13),
        250.0 * (f1_13 * 1.6 * 0.25 + f3_13),
    ]
    np.testing.assert_allclose(s.force, expected, rtol=1e-13)
    np.testing.assert_allclose(s.passive, F0 * np.array([f3_095, f3_13, f3_13]), rtol=1e-13)
    np.testing.assert_allclose(s.active * a + s.passive, s.force, rtol=1e-14)


def test_velocity_scale_is_four_optimal_lengths_per_second():
    # v = ldot / (4 L0): ldot = -0.8 m/s on L0 = 0.2 m is v = -1.
    s = ml.evaluate(0.19, -0.8, 1.0, 0.2, 100.0)
    assert float(s.active) == pytest.approx(100.0 * 1.6 * (1.0 - math.exp(0.025 - 0.06875)),
                                            rel=1e-13)


# ----------------------------------------------------------------------------- derivatives
def test_df1_matches_finite_differences():
    assert_fd(ml.df1(X_GRID), central(ml.f1, X_GRID))


def test_df3_matches_finite_differences():
    assert_fd(ml.df3(X_GRID), central(ml.f3, X_GRID))


def test_df2_matches_finite_differences_on_free_branch():
    assert_fd(ml.df2(V_GRID), central(ml.f2, V_GRID))
    # the grid does reach the steep part, where the check means something
    assert np.max(np.abs(ml.df2(V_GRID))) > 1.0


def test_df2_near_saturation_matches_hand_value():
    # Just below v_sat = 0.75: w = v - 1 = -0.25, E = 0.1/w^2 - 1.1/w^4 = 1.6 - 281.6 = -280,
    # dE/dv = -0.2/w^3 + 4.4/w^5 = 12.8 - 4505.6 = -4492.8, df2 = -1.6 e^E dE/dv.
    v = 0.75 - 1e-15
    w = v - 1.0
    expected = -1.6 * math.exp(0.1 / w**2 - 1.1 / w**4) * (-0.2 / w**3 + 4.4 / w**5)
    assert expected == pytest.approx(1.6 * 4492.8 * math.exp(-280.0), rel=1e-9)
    assert float(ml.df2(v)) == pytest.approx(expected, rel=1e-9)


def test_saturated_branch_is_exactly_constant():
    v = np.array([0.75, 0.8, 0.999999, 1.0, 1.000001, 1.5, 4.0, 100.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no 0*inf, overflow or division warnings at v = 1
        assert np.all(ml.f2(v) == 1.6)
        assert np.all(ml.df2(v) == 0.0)
        s = ml.evaluate(np.full(8, 0.2), v * 0.8, 1.0, 0.2, 100.0)
    assert np.all(s.dforce_dvelocity == 0.0)
    assert np.all(s.active == pytest.approx(100.0 * 1.6 * float(ml.f1(1.0))))


def test_f2_continuous_across_saturation():
    # The gap the saturation introduces at v_sat: 1.6 e^E(v_sat) with E(0.75) = -280, and the
    # derivative gap 1.6 e^-280 * 4492.8: both far below 1e-100.
    w = ml.V_SATURATION - 1.0
    exponent = 0.1 / w**2 - 1.1 / w**4
    assert exponent == pytest.approx(-280.0, rel=1e-12)
    assert 1.6 * math.exp(exponent) < 1e-100
    assert 1.6 * math.exp(exponent) * abs(-0.2 / w**3 + 4.4 / w**5) < 1e-100
    below = ml.V_SATURATION - np.array([1e-15, 1e-12, 1e-9])
    assert np.all(np.abs(ml.f2(below) - ml.f2(ml.V_SATURATION)) <= 1e-100)
    assert np.all(np.abs(ml.df2(below) - ml.df2(ml.V_SATURATION)) <= 1e-100)


@pytest.fixture(scope="module")
def table():
    arm = ArmModel.preset("thesis_reference")
    return arm.optimal_lengths, arm.peak_forces


def test_evaluate_derivatives_match_finite_differences(table):
    L0, F0 = table
    rng = np.random.default_rng(20240511)
    for _ in range(40):
        x = rng.uniform(0.2, 1.8, 25)
        v = rng.uniform(-3.0, 0.749, 25)
        a = rng.uniform(0.0, 1.0, 25)
        length, velocity = x * L0, v * 4.0 * L0
        s = ml.evaluate(length, velocity, a, L0, F0)
        hl = 1e-6 * L0
        fd_l = (ml.evaluate(length + hl, velocity, a, L0, F0).force
                - ml.evaluate(length - hl, velocity, a, L0, F0).force) / (2 * hl)
        fd_v = (ml.evaluate(length, velocity + hl, a, L0, F0).force
                - ml.evaluate(length, velocity - hl, a, L0, F0).force) / (2 * hl)
        # F ~ F0 (up to ~1e3 N), so the absolute FD noise is ~F0 * 1e-10 / L0
        np.testing.assert_allclose(s.dforce_dlength, fd_l, rtol=1e-7, atol=1e-8 * np.max(F0 / L0))
        np.testing.assert_allclose(s.dforce_dvelocity, fd_v, rtol=1e-7, atol=1e-8 * np.max(F0 / L0))


def test_evaluate_derivative_formulas(table):
    L0, F0 = table
    rng = np.random.default_rng(7)
    x = rng.uniform(0.2, 1.8, 25)
    v = np.concatenate([rng.uniform(-3.0, 0.7, 20), [0.75, 0.9, 1.0, 1.5, 3.0]])
    a = rng.uniform(0.0, 1.0, 25)
    s = ml.evaluate(x * L0, v * 4.0 * L0, a, L0, F0)
    np.testing.assert_allclose(
        s.dforce_dlength, F0 * (ml.df1(x) * ml.f2(v) * a + ml.df3(x)) / L0, rtol=1e-13)
    np.testing.assert_allclose(
        s.dforce_dvelocity, F0 * ml.f1(x) * ml.df2(v) * a / (4.0 * L0), rtol=1e-13)
    assert np.all(s.dforce_dvelocity[20:] == 0.0)


def test_passive_energy_derivative_is_passive_force(table):
    L0, F0 = table
    for x in (0.3, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0):
        length = x * L0
        h = 1e-6 * L0
        fd = ((ml.passive_energy(length + h, L0, F0) - ml.passive_energy(length - h, L0, F0))
              / (2 * h))
        np.testing.assert_allclose(fd, F0 * ml.f3(x), rtol=1e-7, atol=1e-7)
    # zero at the slack length x = 0.22, where f3 vanishes
    # (a lower limit at x = 0 instead would give ~F0 L0 0.13 0.22^11 / 11 ~ 1e-8 J)
    np.testing.assert_allclose(ml.passive_energy(0.22 * L0, L0, F0), 0.0, atol=1e-15)


def test_passive_energy_hand_value():
    # Below x ~ 1 the arctan is linear to 1e-8: int_0^u 0.13 s^10 ds = 0.13 u^11 / 11.
    # At x = 0.72 (u = 0.5): 0.13 * 0.5^11 / 11 (relative arctan error (0.1/1024)^2/3 ~ 3e-9).
    value = ml.passive_energy(0.72, 1.0, 1.0)
    assert float(value) == pytest.approx(0.13 * 0.5**11 / 11.0, rel=1e-8)
    # Scaling: E = F0 L0 * integral in x.
    assert float(ml.passive_energy(0.72 * 0.3, 0.3, 200.0)) == pytest.approx(
        200.0 * 0.3 * 0.13 * 0.5**11 / 11.0, rel=1e-8)


# ----------------------------------------------------------------------------- shape of the curves
def test_f2_increases_with_lengthening_velocity():
    f = ml.f2(np.linspace(-3.0, 0.749, 5001))
    assert np.all(np.diff(f) >= 0.0)
    strict = ml.f2(np.linspace(-3.0, 0.3, 2001))  # where 1.6 - f2 is still representable
    assert np.all(np.diff(strict) > 0.0)
    assert np.all(ml.df2(np.linspace(-3.0, 0.6, 2001)) > 0.0)


def test_f3_increases_above_slack_length():
    x = np.linspace(0.2201, 1.8, 4001)
    assert np.all(np.diff(ml.f3(x)) > 0.0)
    assert np.all(ml.df3(x) > 0.0)
    assert np.all(ml.f3(x) > 0.0)


def test_f1_shape_around_optimal_length():
    # f1 = exp(u^2 - 40 u^4), u = x - 0.95: stationary where u (2 - 160 u^2) = 0, i.e. a shallow
    # local minimum f1 = 1 at u = 0 between two maxima exp(1/80 - 40/6400) at u = +-sqrt(1/80).
    x = np.linspace(0.2, 1.8, 16001)
    f = ml.f1(x)
    du = math.sqrt(1.0 / 80.0)
    top = math.exp(1.0 / 80.0 - 40.0 / 6400.0)
    assert float(np.max(f)) == pytest.approx(top, rel=1e-8)
    assert float(ml.f1(0.95 - du)) == pytest.approx(top, rel=1e-14)
    assert float(ml.f1(0.95 + du)) == pytest.approx(top, rel=1e-14)
    assert float(ml.df1(0.95)) == 0.0
    assert float(ml.df1(0.95 - du)) == pytest.approx(0.0, abs=1e-14)
    # increasing below the left maximum, decreasing above the right one
    assert np.all(np.diff(ml.f1(np.linspace(0.2, 0.95 - du, 1000))) > 0)
    assert np.all(np.diff(ml.f1(np.linspace(0.95 + du, 1.8, 1000))) < 0)
