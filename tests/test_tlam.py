"""The torque-less activation modes (arm_impedance.tlam) at the collective pilot's frozen
instants: A against the muscle model, its null space, the QP's KKT conditions and scipy, the
sweep's joint torques (unchanged) and activations (within [0, 1], one muscle saturated at
k_max), the impedance along it beside the thesis' claims, and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from arm_impedance.errors import ImpedanceInputError, TorquelessModeInfeasibleError
from arm_impedance.linearisation import linearise
from arm_impedance.tlam import (
    activation_torque_matrix,
    modes_of,
    saturation_limit,
    smallest_positive_combination,
    sweep,
    torqueless_modes,
)

#: The instant of thesis Figs. 44-45.
FIGURE_44_S = 27.5


@pytest.fixture(scope="module")
def model(instants):
    return instants[0]


@pytest.fixture(scope="module")
def frames(instants):
    """(t, q, qd, a_min, g) at the 12 frozen instants of the shipped sample."""
    return instants[1]


@pytest.fixture(scope="module")
def sweeps(model, frames):
    _, q, qd, a, g = frames
    return [sweep(model, q[i], qd[i], a[i], g[i]) for i in range(len(q))]


def _figure_44(frames):
    return int(np.argmin(np.abs(frames[0] - FIGURE_44_S)))


# ---------------------------------------------------------------------------- A and V
def test_activation_torque_matrix_is_the_muscle_models_torque_per_activation(model, frames):
    """c_m = model.muscle_torques is affine in a: a unit step of each activation from any
    a changes it by A's column (a central difference would hide a wrong offset, so one-sided
    steps from two different activations)."""
    _, q, qd, a, _ = frames
    for k in (0, _figure_44(frames)):
        matrix = activation_torque_matrix(model, q[k], qd[k])
        for base in (np.zeros(25), a[k]):
            tau0 = model.muscle_torques(q[k], qd[k], base)
            for i in range(25):
                step = base.copy()
                step[i] += 0.25
                column = (model.muscle_torques(q[k], qd[k], step) - tau0) / 0.25
                np.testing.assert_allclose(column, matrix[:, i], rtol=0, atol=1e-9)


def test_null_space_is_orthonormal_torque_less_and_of_18_columns(model, frames):
    _, q, qd, _, _ = frames
    for k in range(len(q)):
        modes = torqueless_modes(model, q[k], qd[k])
        v = modes.null_space
        assert modes.rank == 7 and v.shape == (25, 18) and modes.row_space.shape == (25, 7)
        assert np.all(modes.singular_values > 1.0)  # far from rank loss (N m per activation)
        assert np.abs(modes.matrix @ v).max() < 1e-12 * modes.singular_values[0]
        np.testing.assert_allclose(v.T @ v, np.eye(18), rtol=0, atol=1e-12)
        assert np.abs(modes.row_space.T @ v).max() < 1e-12
        # the singular values are A's (against numpy's own)
        np.testing.assert_allclose(modes.singular_values,
                                   np.linalg.svd(modes.matrix, compute_uv=False), rtol=1e-12)


def test_a_rank_deficient_matrix_gets_a_wider_null_space():
    """Two equal rows: rank 6, a 19-column null space that still annihilates A."""
    rng = np.random.default_rng(3)
    a = rng.normal(size=(7, 25))
    a[6] = a[5]
    modes = modes_of(a)
    assert modes.rank == 6 and modes.null_space.shape == (25, 19)
    assert np.abs(a @ modes.null_space).max() < 1e-12


# ---------------------------------------------------------------------------- the QP
def test_combination_meets_the_margin_and_the_kkt_conditions(sweeps):
    """min ½‖b‖² s.t. V b ≥ m: feasibility, stationarity b = Vᵀ μ, μ ≥ 0, complementarity."""
    for s in sweeps:
        c, v = s.combination, s.modes.null_space
        assert c.margin == 1.0
        np.testing.assert_allclose(c.direction, v @ c.coefficients, rtol=0, atol=1e-14)
        assert c.direction.min() >= c.margin - 1e-9
        assert np.all(c.multipliers >= 0.0)
        np.testing.assert_allclose(c.coefficients, v.T @ c.multipliers, rtol=0, atol=1e-9)
        assert np.abs(c.multipliers * (c.direction - c.margin)).max() < 1e-9
        # the active bounds are those at the margin, and there are some (else b = 0 would do)
        assert 0 < c.at_margin.sum() < 25
        np.testing.assert_allclose(c.direction[c.at_margin], c.margin, atol=1e-9)


def test_combination_equals_scipys_on_the_same_problem(sweeps):
    """SLSQP on min ½‖b‖² s.t. V b ≥ 1, started from a feasible point of scipy's linprog (so
    nothing of daqp's answer goes in)."""
    for s in sweeps[:4]:
        v = s.modes.null_space
        start = linprog(np.zeros(18), A_ub=-v, b_ub=-np.full(25, 2.0), bounds=(None, None))
        assert start.success
        ref = minimize(lambda b: 0.5 * b @ b, start.x, jac=lambda b: b, method="SLSQP",
                       constraints=[{"type": "ineq", "fun": lambda b, v=v: v @ b - 1.0,
                                     "jac": lambda b, v=v: v}],
                       options={"ftol": 1e-12, "maxiter": 500})
        assert ref.success
        np.testing.assert_allclose(s.combination.coefficients, ref.x, rtol=0, atol=1e-6)
        assert 0.5 * s.combination.coefficients @ s.combination.coefficients <= ref.fun + 1e-9


def test_the_direction_is_independent_of_the_null_space_basis_and_scales_with_the_margin(sweeps):
    """‖b‖ = ‖V b‖ for orthonormal V, so d = V b is the same for any basis of the null space;
    the QP is homogeneous in m."""
    s = sweeps[0]
    rotation = np.linalg.qr(np.random.default_rng(7).normal(size=(18, 18)))[0]
    other = smallest_positive_combination(s.modes.null_space @ rotation)
    np.testing.assert_allclose(other.direction, s.combination.direction, rtol=0, atol=1e-9)
    doubled = smallest_positive_combination(s.modes.null_space, margin=2.0)
    np.testing.assert_allclose(doubled.direction, 2.0 * s.combination.direction, rtol=0,
                               atol=1e-9)


# ---------------------------------------------------------------------------- the sweep
def test_joint_torques_are_unchanged_along_every_sweep(model, frames, sweeps):
    """The issue's must: c_m = model.muscle_torques(q, qd, a(k)) equals k = 0 to 1e-9 N m."""
    for s in sweeps:
        tau0 = model.muscle_torques(s.q, s.qd, s.activations[0])
        for row, a in enumerate(s.activations):
            tau = model.muscle_torques(s.q, s.qd, a)
            assert np.abs(tau - tau0).max() < 1e-9
            np.testing.assert_allclose(s.torques[row], tau, rtol=0, atol=1e-9)
        assert s.torque_change.max() < 1e-9
        # and the sweep really changes the activations (a torque test on a = a_min is empty)
        assert np.abs(s.activations[-1] - s.activations[0]).min() > 0.1


def test_activations_stay_in_the_unit_interval_and_one_muscle_saturates_at_k_max(model, sweeps):
    for s in sweeps:
        assert s.activations.min() >= 0.0 and s.activations.max() <= 1.0 + 1e-12
        np.testing.assert_array_equal(s.activations[0], s.minimal_activation)
        np.testing.assert_allclose(s.levels, np.linspace(0.0, 1.0, 11))
        assert s.k[-1] == s.k_max > 0.0
        assert abs(s.activations[-1, s.saturating_muscle] - 1.0) < 1e-12
        # every muscle grows along the mode (d ≥ m > 0), none beyond 1
        assert np.all(np.diff(s.activations, axis=0) > 0.0)
        # k_max is the largest: a little further, the saturating muscle leaves [0, 1]
        beyond = s.minimal_activation + 1.001 * s.k_max * s.combination.direction
        assert beyond[s.saturating_muscle] > 1.0
        # the limit of a positive direction is analytic: the least room per unit growth
        room = (1.0 - s.minimal_activation) / s.combination.direction
        assert s.k_max == pytest.approx(room.min(), rel=1e-15)


def test_sweep_impedance_is_lineariseds_at_each_level(model, frames, sweeps):
    """The batch along the sweep equals single-instant linearisations at those activations."""
    _, q, qd, _, g = frames
    k = _figure_44(frames)
    s = sweeps[k]
    for row in (0, 5, 10):
        single = linearise(model, q[k], qd[k], s.activations[row], g[k])
        np.testing.assert_allclose(s.impedance.hand.stiffness[row], single.hand.stiffness,
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(s.impedance.hand.damping[row], single.hand.damping,
                                   rtol=1e-12, atol=1e-12)
        assert s.impedance.lever.stiffness[row] == pytest.approx(single.lever.stiffness,
                                                                 rel=1e-12)


def test_custom_levels_and_no_lever(model, frames):
    _, q, qd, a, _ = frames
    s = sweep(model, q[0], qd[0], a[0], levels=[0.0, 0.5, 1.0])
    np.testing.assert_allclose(s.k, [0.0, 0.5 * s.k_max, s.k_max])
    assert s.impedance.lever is None and s.lever_stiffness_gain is None
    assert sweep(model, q[0], qd[0], a[0], levels=3).k[1] == pytest.approx(0.5 * s.k_max)


def test_stiffness_and_damping_grow_along_the_sweep_beside_the_thesis(model, frames, sweeps):
    """Thesis 4.3.4 (Fig. 45): "the mean value of the equivalent stiffness increasing up to
    30 %, and mean damping showing a 4 times higher mean value". Ours, qualitatively the same
    claim (growth with k; the numbers are reported, not asserted: the thesis' k range is not
    stated, ours runs to saturation)."""
    times = frames[0]
    print(f"\nTLAM sweep to k_max (thesis 4.3.4: mean stiffness up to +30 %, mean damping "
          f"up to x4)\n{'t [s]':>6} {'k_max':>7} {'sat. muscle':>18} {'K mean':>7} "
          f"{'R mean':>7} {'k_lev':>6} {'r_lev':>6}  {'K +30% at k/k_max':>17} "
          f"{'R x4 at k/k_max':>15}")
    for t, s in zip(times, sweeps):
        for gain in (s.mean_stiffness_gain, s.mean_damping_gain, s.lever_stiffness_gain,
                     s.lever_damping_gain, s.joint_stiffness_gain, s.joint_damping_gain):
            assert gain[0] == 1.0 and np.all(np.diff(gain) > 0.0)
        assert np.all(s.damping_diagonal_gain[-1] > 1.0)
        # damping grows much faster: ∂F/∂l̇ is all active (∝ a), ∂F/∂l has a passive part
        assert s.mean_damping_gain[-1] > s.mean_stiffness_gain[-1]
        # where the thesis' figures fall on our sweep (linear interpolation in k)
        k30 = np.interp(1.3, s.mean_stiffness_gain, s.levels)
        k4 = np.interp(4.0, s.mean_damping_gain, s.levels)
        print(f"{t:6.1f} {s.k_max:7.4f} {model.muscle_names[s.saturating_muscle]:>18} "
              f"x{s.mean_stiffness_gain[-1]:6.3f} x{s.mean_damping_gain[-1]:6.2f} "
              f"x{s.lever_stiffness_gain[-1]:5.3f} x{s.lever_damping_gain[-1]:5.2f}  "
              f"{k30:17.3f} {k4:15.3f}")


# ---------------------------------------------------------------------------- bad input
def test_bad_minimal_activation_is_refused(model, frames):
    _, q, qd, a, _ = frames
    for bad in (a[0] - 0.01 - a[0].max(), np.where(np.arange(25) == 3, 1.2, a[0]),
                np.full(24, 0.1), np.where(np.arange(25) == 0, np.nan, a[0])):
        with pytest.raises(ImpedanceInputError):
            sweep(model, q[0], qd[0], bad)


def test_a_saturated_minimal_activation_has_no_mode_to_add(model, frames):
    _, q, qd, a, _ = frames
    saturated = a[0].copy()
    saturated[7] = 1.0
    with pytest.raises(TorquelessModeInfeasibleError, match="saturated"):
        sweep(model, q[0], qd[0], saturated)


def test_an_infeasible_mode_raises(model, frames):
    """A joint whose muscles all pull one way: no activation change with every muscle growing
    keeps its torque, so V b ≥ m has no solution; likewise a muscle absent from every mode
    (a zero row of V: it alone drives some torque direction)."""
    _, q, qd, _, _ = frames
    matrix = activation_torque_matrix(model, q[0], qd[0])
    one_way = matrix.copy()
    one_way[3] = np.abs(one_way[3])
    assert np.count_nonzero(one_way[3]) > 0
    with pytest.raises(TorquelessModeInfeasibleError):
        smallest_positive_combination(modes_of(one_way).null_space)
    v = torqueless_modes(model, q[0], qd[0]).null_space.copy()
    v[11] = 0.0
    with pytest.raises(TorquelessModeInfeasibleError):
        smallest_positive_combination(v)


def test_bad_arguments_are_refused(model, frames):
    _, q, qd, a, _ = frames
    v = torqueless_modes(model, q[0], qd[0]).null_space
    for margin in (0.0, -1.0, np.inf):
        with pytest.raises(ImpedanceInputError):
            smallest_positive_combination(v, margin)
    with pytest.raises(ImpedanceInputError):
        smallest_positive_combination(v[:24])
    with pytest.raises(ImpedanceInputError):
        modes_of(np.zeros((6, 25)))
    with pytest.raises(ImpedanceInputError):
        saturation_limit(a[0], -np.ones(25))
    for levels in (1, 2.5, [0.1, 1.0], [0.0, 0.6, 0.4], [0.0, 1.2]):
        with pytest.raises(ImpedanceInputError):
            sweep(model, q[0], qd[0], a[0], levels=levels)
    with pytest.raises(ImpedanceInputError):
        sweep(model, q[0][:6], qd[0], a[0])
    with pytest.raises(ImpedanceInputError):
        sweep(model, q[0], qd[0], a[0], lever_twist=np.zeros(5))
