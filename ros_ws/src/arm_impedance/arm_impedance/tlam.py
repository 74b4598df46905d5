r"""Torque-less activation modes (TLAMs) at a frozen instant (thesis 4.2, 4.3.4; issue 10 item 2).

**The activation-to-torque matrix.** The muscle law is affine in the activation,
:math:`F = F_0 (f_1 f_2 a + f_3)`, so the muscles' joint torque :math:`c_m = -L^T F` is

.. math::

    c_m(a) = c_0 + A a, \qquad A = \partial c_m/\partial a = -L^T \mathrm{diag}(F_0 f_1 f_2),
    \qquad c_0 = -L^T F_0 f_3

(thesis eq. 4.14, with :math:`L = \partial l/\partial q` [m/rad] and :math:`F_0 f_1 f_2` [N]
the active force at full activation, :attr:`arm_model.muscle_law.MuscleState.active`;
arm_dynamics calls the same matrix :math:`B_a`). A is 7x25 [N m per unit activation]; its SVD
:math:`A = U \Sigma V^T` (eq. 4.15) has rank 7 at the collective postures, and the 25 - 7 = 18
right singular vectors without a singular value span its null space (eq. 4.16's :math:`V_2`,
called V here): :math:`A V = 0`, :math:`V^T V = I`. Any activation change in that span leaves
every joint torque unchanged *exactly* (not to first order), because :math:`c_m` is affine in a.

**The combination b.** The thesis (after eq. 4.22) picks the combination of TLAMs of smallest
norm with :math:`V b > 0`; that problem has no minimum (the infimum is b → 0). Here

.. math::

    \min_b\ \tfrac12 \|b\|^2 \quad \text{s.t.} \quad V b \ge m \mathbf 1,

with the margin m = 1 by default: along d = V b every muscle's activation grows by at least m
per unit k, so k is the smallest activation increase of any muscle (dimensionless, activation
units). Since V has orthonormal columns, ‖b‖ = ‖V b‖: d is the shortest torque-less direction
that raises every muscle by at least m, and it does not depend on which orthonormal basis of the
null space the SVD returned. The QP (18 unknowns, 25 lower bounds) is solved by daqp, a one-off
per frozen instant; its multipliers are returned for the KKT conditions. An infeasible QP raises
:class:`~arm_impedance.errors.TorquelessModeInfeasibleError`, never a fallback.

**The sweep.** :math:`a(k) = a_{min} + k\, V b` (eq. 4.23) for k from 0 to the largest value
that keeps 0 ≤ a ≤ 1. With d ≥ m > 0 no activation decreases, so the bound is the first muscle
to saturate: :math:`k_{max} = \min_i (1 - a_{min,i}) / d_i`. At each level (by default 11 evenly
spaced k/k_max in [0, 1]) one compiled :func:`~arm_impedance.linearisation.linearise` batch
gives the joint, hand and (with a lever twist) lever stiffness and damping with the frozen
posture and rates of the instant.

**"Mean" stiffness and damping.** The thesis reports the TLAMs raising "the mean value of the
equivalent stiffness" by up to 30 % and "mean damping" up to 4 times (4.3.4) without defining
the mean. Here the mean is that of the diagonal of the 6x6 hand matrix, tr(K)/6 (equal to the
mean of its eigenvalues), and the change is the ratio to k = 0: ``mean_stiffness_gain`` =
tr K(k) / tr K(0) (1.30 would be the thesis' +30 %), likewise for R (4.0 would be its x4). The
diagonal mixes N/m and N m/rad (m and rad), so the translational terms dominate it; the
per-term ratios (``stiffness_diagonal_gain``), unit-free, and the lever's k and r ratios are
reported beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import daqp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_model import ArmModel

from .errors import ImpedanceInputError, TorquelessModeInfeasibleError
from .linearisation import (
    ACTIVATION_TOLERANCE,
    JOINTS,
    MUSCLES,
    TWIST,
    Impedance,
    _vector,
    linearise,
)

#: The default margin m of V b ≥ m: every muscle's activation grows by at least k.
DEFAULT_MARGIN = 1.0
#: The default number of evenly spaced levels k/k_max in [0, 1].
DEFAULT_LEVELS = 11
#: daqp's primal feasibility tolerance for the QP, relative to m: the bounds hold to rounding
#: level rather than to daqp's default 1e-6 (a 25x18 problem; no cost to tightening).
PRIMAL_TOLERANCE = 1e-12
_INFINITY = 1e30  # daqp's "no bound"
#: daqp exit flags that mean a solution (1: optimal; 2: optimal with soft constraints).
_SOLVED = (1, 2)


@dataclass(frozen=True)
class ActivationModes:
    """The activation-to-torque matrix of one frozen instant and its SVD (eqs. 4.14-4.16).

    Attributes:
        matrix: A = ∂c_m/∂a = -Lᵀ diag(F0 f1 f2) [N m per unit activation] (7, 25).
        singular_values: σ of A, descending [N m] (7,).
        rank: Numerical rank of A (σ above max(7, 25) · ε · σ_max; 7 at the collective
            postures).
        row_space: V_1, the right singular vectors with a singular value (25, rank).
        null_space: V = V_2, the TLAMs: orthonormal columns with A V = 0 (25, 25 - rank).
    """

    matrix: NDArray[np.float64]
    singular_values: NDArray[np.float64]
    rank: int
    row_space: NDArray[np.float64]
    null_space: NDArray[np.float64]


@dataclass(frozen=True)
class TorquelessCombination:
    """The combination b of smallest norm with V b ≥ m (the QP of the module docstring).

    Attributes:
        margin: m, the least activation growth of every muscle per unit k (dimensionless).
        coefficients: b (25 - rank,), the weights of the null-space columns.
        direction: d = V b (25,), activation change per unit k (every entry ≥ m).
        multipliers: μ ≥ 0 (25,) of the bounds V b ≥ m (KKT: b = Vᵀ μ, μᵢ (dᵢ - m) = 0).
        at_margin: Muscles whose bound is active (μᵢ > 0): they grow by exactly m per unit k.
        iterations: daqp's active-set iterations.
    """

    margin: float
    coefficients: NDArray[np.float64]
    direction: NDArray[np.float64]
    multipliers: NDArray[np.float64]
    at_margin: NDArray[np.bool_]
    iterations: int


@dataclass(frozen=True)
class TorquelessSweep:
    """K and R along a(k) = a_min + k V b at one frozen instant (n levels, k = 0 first).

    Attributes:
        q, qd: Joint angles [rad] and rates [rad/s] (7,) of the frozen instant.
        minimal_activation: a_min (25,), the caller's static-optimisation activation.
        modes: A, its SVD and null space V.
        combination: b and d = V b.
        k_max: The largest k with 0 ≤ a ≤ 1 (dimensionless, activation units: with the default
            m = 1 it is the least activation increase of any muscle at the end of the sweep).
        saturating_muscle: Index of the muscle that reaches a = 1 at k_max.
        levels: k / k_max of each row (n,), ascending, starting at 0.
        k: The sweep's k (n,).
        activations: a(k) (n, 25).
        torques: Muscle joint torques c_m = -Lᵀ F at each level [N m] (n, 7) (all equal: the
            modes are torque-less).
        impedance: :func:`~arm_impedance.linearisation.linearise` on the n activations (joint,
            hand at the grip point in the world frame, and the lever if a twist was given).
    """

    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    minimal_activation: NDArray[np.float64]
    modes: ActivationModes
    combination: TorquelessCombination
    k_max: float
    saturating_muscle: int
    levels: NDArray[np.float64]
    k: NDArray[np.float64]
    activations: NDArray[np.float64]
    torques: NDArray[np.float64]
    impedance: Impedance

    @property
    def torque_change(self) -> NDArray[np.float64]:
        """max_j |c_m(a(k)) - c_m(a_min)| [N m] per level (n,): rounding level."""
        return np.abs(self.torques - self.torques[0]).max(axis=1)

    @property
    def mean_stiffness_gain(self) -> NDArray[np.float64]:
        """tr K(k) / tr K(0) of the hand stiffness (n,): the thesis' "mean stiffness" change
        (+30 % there is 1.30 here)."""
        return _trace_ratio(self.impedance.hand.stiffness)

    @property
    def mean_damping_gain(self) -> NDArray[np.float64]:
        """tr R(k) / tr R(0) of the hand damping (n,) (the thesis' "4 times" is 4.0)."""
        return _trace_ratio(self.impedance.hand.damping)

    @property
    def stiffness_diagonal_gain(self) -> NDArray[np.float64]:
        """K_ii(k) / K_ii(0) of the six hand terms [x y z θx θy θz] (n, 6), unit-free."""
        return _diagonal_ratio(self.impedance.hand.stiffness)

    @property
    def damping_diagonal_gain(self) -> NDArray[np.float64]:
        """R_ii(k) / R_ii(0) of the six hand terms (n, 6)."""
        return _diagonal_ratio(self.impedance.hand.damping)

    @property
    def joint_stiffness_gain(self) -> NDArray[np.float64]:
        """tr K_θ(k) / tr K_θ(0) of the muscles' joint stiffness (n,)."""
        return _trace_ratio(self.impedance.joint.stiffness)

    @property
    def joint_damping_gain(self) -> NDArray[np.float64]:
        """tr R_θ(k) / tr R_θ(0) (n,)."""
        return _trace_ratio(self.impedance.joint.damping)

    @property
    def lever_stiffness_gain(self) -> NDArray[np.float64] | None:
        """k_lever(k) / k_lever(0) (n,), None without a lever twist."""
        lever = self.impedance.lever
        return None if lever is None else lever.stiffness / lever.stiffness[0]

    @property
    def lever_damping_gain(self) -> NDArray[np.float64] | None:
        """r_lever(k) / r_lever(0) (n,), None without a lever twist."""
        lever = self.impedance.lever
        return None if lever is None else lever.damping / lever.damping[0]


def _trace_ratio(matrices: NDArray[np.float64]) -> NDArray[np.float64]:
    trace = np.trace(matrices, axis1=1, axis2=2)
    return trace / trace[0]


def _diagonal_ratio(matrices: NDArray[np.float64]) -> NDArray[np.float64]:
    diagonal = np.diagonal(matrices, axis1=1, axis2=2)
    return diagonal / diagonal[0]


# ------------------------------------------------------------------------------ API
def activation_torque_matrix(model: ArmModel, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """A = ∂c_m/∂a = -Lᵀ diag(F0 f1 f2) [N m per unit activation] (7, 25) at (q [rad],
    q̇ [rad/s]) (7,): the muscles' torque is c_0 + A a exactly (F is affine in a)."""
    q_arr, qd_arr = _vector(q, JOINTS, "q"), _vector(qd, JOINTS, "qd")
    # F0 f1 f2 does not depend on a: evaluate it at a = 0
    active = model.muscle_state(q_arr, qd_arr, np.zeros(MUSCLES)).active
    return -model.muscle_length_jacobian(q_arr).T * active


def modes_of(matrix: ArrayLike) -> ActivationModes:
    """The SVD of an activation-to-torque matrix A (7, 25) [N m] and its null space (eq. 4.16).

    Raises:
        ImpedanceInputError: Not a finite (7, 25) array.
    """
    a = np.ascontiguousarray(matrix, dtype=float)
    if a.shape != (JOINTS, MUSCLES) or not np.all(np.isfinite(a)):
        raise ImpedanceInputError(f"A must be a finite ({JOINTS}, {MUSCLES}) array, got "
                                  f"{a.shape}")
    _, sigma, vt = np.linalg.svd(a, full_matrices=True)
    # numpy.linalg.matrix_rank's tolerance: a smaller σ is rounding, its vector torque-less
    tolerance = max(a.shape) * np.finfo(float).eps * sigma[0]
    rank = int(np.sum(sigma > tolerance)) if sigma[0] > 0.0 else 0
    return ActivationModes(a, sigma, rank, vt[:rank].T.copy(), vt[rank:].T.copy())


def torqueless_modes(model: ArmModel, q: ArrayLike, qd: ArrayLike) -> ActivationModes:
    """A at (q [rad], q̇ [rad/s]) and its SVD and null space (:func:`activation_torque_matrix`,
    :func:`modes_of`)."""
    return modes_of(activation_torque_matrix(model, q, qd))


def smallest_positive_combination(null_space: ArrayLike, margin: float = DEFAULT_MARGIN
                                  ) -> TorquelessCombination:
    """min ½‖b‖² s.t. V b ≥ m·1 (daqp), for a null space V (25, n) with orthonormal columns.

    Args:
        null_space: V (25, n), n ≥ 1.
        margin: m > 0 (dimensionless activation per unit k).

    Raises:
        ImpedanceInputError: A bad V or m.
        TorquelessModeInfeasibleError: No b satisfies V b ≥ m (daqp's exit flag, or a solution
            that does not meet the bounds).
    """
    v = np.ascontiguousarray(null_space, dtype=float)
    if v.ndim != 2 or v.shape[0] != MUSCLES or v.shape[1] < 1 or not np.all(np.isfinite(v)):
        raise ImpedanceInputError(f"the null space must be a finite ({MUSCLES}, n) array with "
                                  f"n >= 1, got {v.shape}")
    if not (np.isfinite(margin) and margin > 0.0):
        raise ImpedanceInputError(f"the margin must be positive and finite, got {margin}")
    n = v.shape[1]
    b, _, flag, info = daqp.solve(np.eye(n), np.zeros(n), v, np.full(MUSCLES, _INFINITY),
                                  np.full(MUSCLES, float(margin)),
                                  primal_tol=PRIMAL_TOLERANCE * margin)
    if flag not in _SOLVED:
        raise TorquelessModeInfeasibleError(
            f"no torque-less activation mode raises every muscle by {margin:g} per unit k "
            f"(daqp exit flag {flag}): some muscle cannot grow without changing a joint torque")
    direction = v @ b
    if direction.min() < margin * (1.0 - 1e-9):
        raise TorquelessModeInfeasibleError(
            f"daqp's solution misses the margin: min V b = {direction.min():.6g} < {margin:g}")
    # daqp's convention: H b + f + Aᵀ λ = 0 with λ ≤ 0 on active lower bounds, so μ = -λ ≥ 0
    multipliers = np.maximum(-np.asarray(info["lam"], dtype=float), 0.0)
    return TorquelessCombination(float(margin), b, direction, multipliers, multipliers > 0.0,
                                 int(info["iterations"]))


def saturation_limit(minimal_activation: ArrayLike, direction: ArrayLike) -> tuple[float, int]:
    """(k_max, i): the largest k with 0 ≤ a_min + k d ≤ 1 for d > 0, and the muscle i that
    reaches 1 there: k_max = min_i (1 - a_min,i) / d_i.

    Raises:
        ImpedanceInputError: d not positive everywhere (a decreasing muscle would also bound k).
        TorquelessModeInfeasibleError: k_max ≤ 0 (a_min already saturates a muscle).
    """
    a = _vector(minimal_activation, MUSCLES, "a_min")
    d = _vector(direction, MUSCLES, "direction")
    if d.min() <= 0.0:
        raise ImpedanceInputError("the direction must raise every muscle (d > 0)")
    room = (1.0 - a) / d
    i = int(np.argmin(room))
    if room[i] <= 0.0:
        raise TorquelessModeInfeasibleError(
            f"muscle {i} is already saturated (a_min = {a[i]:.6g}): no torque-less activation "
            "mode that raises every muscle fits within [0, 1]")
    return float(room[i]), i


def _levels(levels: int | ArrayLike) -> NDArray[np.float64]:
    if np.ndim(levels) == 0:
        if int(levels) != levels or int(levels) < 2:
            raise ImpedanceInputError(f"levels must be an integer >= 2 or fractions, got "
                                      f"{levels}")
        return np.linspace(0.0, 1.0, int(levels))
    out = np.asarray(levels, dtype=float)
    if (out.ndim != 1 or out.size < 1 or not np.all(np.isfinite(out)) or out[0] != 0.0
            or out.max() > 1.0 or np.any(np.diff(out) <= 0.0)):
        raise ImpedanceInputError("levels must be ascending fractions k/k_max in [0, 1] "
                                  "starting at 0 (the reference of every change)")
    return out.copy()


def sweep(model: ArmModel, q: ArrayLike, qd: ArrayLike, minimal_activation: ArrayLike,
          lever_twist: ArrayLike | None = None, levels: int | ArrayLike = DEFAULT_LEVELS,
          margin: float = DEFAULT_MARGIN,
          base_acceleration: ArrayLike | None = None) -> TorquelessSweep:
    """The TLAM sweep at one frozen instant (module docstring): A, V, b, k_max, and K and R at
    a(k) = a_min + k V b for k = levels · k_max.

    Args:
        model: The placed arm.
        q: Joint angles [rad] (7,).
        qd: Joint rates [rad/s] (7,) (the damping's ∂F/∂l̇ and F0 f1 f2 depend on them).
        minimal_activation: a_min (25,) in [0, 1], e.g. the static optimisation's.
        lever_twist: g (6,) [m/rad; rad/rad], world frame: the lever's k and r along the sweep.
        levels: Number of evenly spaced k/k_max in [0, 1] (≥ 2), or the fractions themselves
            (ascending, starting at 0).
        margin: m of V b ≥ m.
        base_acceleration: Cockpit acceleration [m/s²] (3,): gravity's stiffness in the
            inertial field g − a (:func:`linearise`); None: gravity alone.

    Raises:
        ImpedanceInputError: Shapes, non-finite values, a_min outside [0, 1], bad levels/margin.
        TorquelessModeInfeasibleError: No mode raises every muscle, or a_min saturates one.
        SingularLinearisationError: From :func:`linearise`.
    """
    q_arr, qd_arr = _vector(q, JOINTS, "q"), _vector(qd, JOINTS, "qd")
    a_min = _vector(minimal_activation, MUSCLES, "a_min")
    if a_min.min() < -ACTIVATION_TOLERANCE or a_min.max() > 1.0 + ACTIVATION_TOLERANCE:
        raise ImpedanceInputError(f"a_min must lie in [0, 1], got {a_min.min():.6g} .. "
                                  f"{a_min.max():.6g}")
    twist = None if lever_twist is None else _vector(lever_twist, TWIST, "lever_twist")
    fractions = _levels(levels)
    modes = torqueless_modes(model, q_arr, qd_arr)
    combination = smallest_positive_combination(modes.null_space, margin)
    k_max, saturating = saturation_limit(a_min, combination.direction)
    ks = fractions * k_max
    activations = a_min + ks[:, None] * combination.direction
    n = len(ks)
    # one compiled batch over the levels: the posture and rates are the instant's, repeated
    impedance = linearise(model, np.tile(q_arr, (n, 1)), np.tile(qd_arr, (n, 1)), activations,
                          None if twist is None else np.tile(twist, (n, 1)),
                          base_acceleration=base_acceleration)
    joint = impedance.joint
    torques = -np.einsum("nmj,nm->nj", joint.length_jacobian, joint.forces)
    return TorquelessSweep(q_arr, qd_arr, a_min, modes, combination, k_max, saturating,
                           fractions, ks, activations, torques, impedance)
