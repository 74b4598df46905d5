r"""Redundant inverse kinematics of the arm at position, velocity and acceleration level
(thesis 3.2), compiled. Everything in the internal right-arm world (SI).

With the hand Jacobian :math:`J` (6 x 7), the mass matrix :math:`M` and the configuration
energy :math:`E(q) = E_p(q) + E_{muscle}(q)` (ergonomic springs plus the muscles' passive
elastic energy, thesis 3.2.1):

Position (eqs. 3.14-3.15)
    :math:`\min_q E(q) + w_q (q - q_{prev})^T M (q - q_{prev})` s.t. hand pose = target,
    by Newton's method on the KKT system

    .. math::
        \begin{bmatrix} \nabla^2 E + 2 w_q M + \textstyle\sum_k \lambda_k \nabla J_k & J^T \\
        J & 0 \end{bmatrix}
        \begin{Bmatrix} \Delta q \\ \lambda \end{Bmatrix} =
        \begin{Bmatrix} -\nabla E - 2 w_q M (q - q_{prev}) \\ e(q) \end{Bmatrix},

    e the task error (target minus current: position [m] and :math:`\log(R_{target} R^T)`
    [rad]) and :math:`\lambda` the multipliers of the previous iterate (the constraint
    curvature makes the iteration quadratically convergent). M is frozen at :math:`q_{prev}`
    during one solve, so the objective is well defined. Steps longer than ``max_step`` [rad]
    are scaled down to it; the iteration stops when max|e| <= ``tolerance`` and
    max|dq| <= ``step_tolerance``.

Velocity (eqs. 3.22-3.24)
    :math:`\min \tfrac12 (\dot q - \dot q_0)^T R (\dot q - \dot q_0) + w_{\dot q} \tfrac12
    (\dot q - \dot q_{prev})^T M (\dot q - \dot q_{prev})` s.t. :math:`J \dot q = v_{task}`.

Acceleration (eqs. 3.27-3.29)
    :math:`\min \tfrac12 (\ddot q - \ddot q_0)^T M (\ddot q - \ddot q_0) + w_{\ddot q} \tfrac12
    (\ddot q - \ddot q_{prev})^T M (\ddot q - \ddot q_{prev})` s.t.
    :math:`J \ddot q = a_{task} - \dot J \dot q`.

Each equality-constrained quadratic is one KKT solve, refined once, so the constraint holds
to rounding (the residuals are returned, never assumed).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from arm_model.kernels.kinematics import forward, grip_point, hand_curvature, hand_jacobian
from arm_model.kernels.linalg import dot, matvec, solve_kkt
from arm_model.kernels.muscles import passive_energy_terms
from arm_model.kernels.so3 import log_so3, matmul3

from . import springs as spring_kernels
from .jit import kernel


class IKSettings(NamedTuple):
    """Weights and numerical settings of the three levels (see :class:`arm_ik.solver.IKWeights`).

    Attributes:
        w_q, w_qd, w_qdd: Weights of eqs. 3.14, 3.22, 3.27.
        velocity_weights: Diagonal of R in eq. 3.22 [kg m^2] (7,).
        tolerance [m, rad], step_tolerance [rad], max_iterations, max_step [rad]: Newton.
        passive_muscles: Include the muscles' passive elastic energy at position level.
        passive_weight: Its scale (dimensionless).
        exact_hessian: Keep its curvature term sum F d2l/dq2 (quadratic convergence).
        springs: The ergonomic springs.
        max_grip_step: Largest grip displacement between two samples [m] (a lever jump).
        reach: Farthest grip distance from the shoulder [m].
    """

    w_q: float
    w_qd: float
    w_qdd: float
    velocity_weights: np.ndarray
    tolerance: float
    step_tolerance: float
    max_iterations: int
    max_step: float
    passive_muscles: bool
    passive_weight: float
    exact_hessian: bool
    springs: spring_kernels.SpringData
    max_grip_step: float
    reach: float


@kernel
def task_error(arm, frames, target_position, target_rotation):
    """Target minus current hand pose: [position error [m]; log(R_target R^T) [rad]] (6,)."""
    err = np.empty(6)
    err[:3] = target_position - grip_point(arm, frames)
    err[3:] = log_so3(matmul3(target_rotation, frames.rotation[4].T.copy()))
    return err


@kernel
def configuration_terms(arm, settings, q, frames):
    """Gradient [J/rad] (7,) and Hessian [J/rad^2] (7, 7) of E(q) = springs + passive muscles."""
    grad = spring_kernels.gradient(settings.springs, q)
    hess = np.diag(spring_kernels.hessian_diagonal(settings.springs, q))
    if settings.passive_muscles:
        pg, ph = passive_energy_terms(arm, frames, settings.exact_hessian)
        grad = grad + settings.passive_weight * pg
        hess = hess + settings.passive_weight * ph
    return grad, hess


@kernel
def _max_abs(v):
    return np.max(np.abs(v))


@kernel.inlined
def position(arm, settings, target_position, target_rotation, q_start, q_prev, mass,
             multipliers, have_multipliers, w_q):
    """The position level from ``q_start`` [rad] (7,), the distance term anchored at ``q_prev``
    and weighted by ``mass`` (7, 7); ``multipliers`` (6,) start the curvature term if
    ``have_multipliers``; ``w_q`` the distance weight (0: the energy minimum itself).

    Returns (converged, q (7,), iterations, task error at q (6,), multipliers (6,)).
    """
    q = q_start.copy()
    frames = forward(arm, q)
    err = task_error(arm, frames, target_position, target_rotation)
    lam = multipliers.copy()
    use_curvature = have_multipliers
    iterations = 0
    for it in range(1, settings.max_iterations + 1):
        iterations = it
        grad, hess = configuration_terms(arm, settings, q, frames)
        grad = grad + 2.0 * w_q * matvec(mass, q - q_prev)
        hess = hess + 2.0 * w_q * mass
        if use_curvature:
            hess = hess + hand_curvature(arm, frames, lam)
        dq, lam = solve_kkt(hess, hand_jacobian(arm, frames), -grad, err)
        use_curvature = True
        norm = np.sqrt(dot(dq, dq))
        if norm > settings.max_step:
            dq = dq * (settings.max_step / norm)
        q = q + dq
        frames = forward(arm, q)
        err = task_error(arm, frames, target_position, target_rotation)
        if not np.all(np.isfinite(q)):
            break
        if _max_abs(err) <= settings.tolerance and _max_abs(dq) <= settings.step_tolerance:
            return True, q, iterations, err, lam
    return False, q, iterations, err, lam


@kernel
def lagrangian_hessian(arm, settings, q, frames, mass, multipliers):
    """Hessian of the position-level Lagrangian at a solution (energy, distance, curvature),
    symmetrised (7, 7)."""
    _, hess = configuration_terms(arm, settings, q, frames)
    hess = hess + 2.0 * settings.w_q * mass + hand_curvature(arm, frames, multipliers)
    return 0.5 * (hess + hess.T)


@kernel
def velocity(settings, mass, jacobian, twist, qd_ref, qd_prev):
    """Velocity level: (qd [rad/s] (7,), residual J qd - twist (6,))."""
    r = np.diag(settings.velocity_weights)
    w = settings.w_qd
    qd, _ = solve_kkt(r + w * mass, jacobian, matvec(r, qd_ref) + w * matvec(mass, qd_prev),
                      twist)
    return qd, matvec(jacobian, qd) - twist


@kernel
def acceleration(settings, mass, jacobian, bias, task_acceleration, qdd_ref, qdd_prev):
    """Acceleration level, ``bias`` = J-dot q-dot (6,): (qdd [rad/s^2] (7,),
    residual J qdd + bias - a_task (6,))."""
    w = settings.w_qdd
    linear = matvec(mass, qdd_ref) + w * matvec(mass, qdd_prev)
    qdd, _ = solve_kkt((1.0 + w) * mass, jacobian, linear, task_acceleration - bias)
    return qdd, matvec(jacobian, qdd) + bias - task_acceleration
