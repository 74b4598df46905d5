r"""Redundant inverse kinematics at position, velocity and acceleration level (thesis 3.2).

With the task Jacobian :math:`J` (m x n, m < n), the mass matrix :math:`M` and the
configuration energy :math:`E(q) = E_p(q) + E_{muscle}(q)` (ergonomic springs plus the muscles'
passive elastic energy, thesis 3.2.1):

Position (eqs. 3.14-3.15)
    :math:`\min_q E(q) + w_q (q - q_{prev})^T M (q - q_{prev})` s.t. task(q) = target,
    by Newton's method on the KKT system

    .. math::
        \begin{bmatrix} \nabla^2 E + 2 w_q M + \textstyle\sum_k \lambda_k \nabla J_k & J^T \\
        J & 0 \end{bmatrix}
        \begin{Bmatrix} \Delta q \\ \lambda \end{Bmatrix} =
        \begin{Bmatrix} -\nabla E - 2 w_q M (q - q_{prev}) \\ e(q) \end{Bmatrix},

    e the task error (target minus current) and :math:`\lambda` the multipliers of the previous
    iterate (the constraint curvature makes the iteration quadratically convergent). M is frozen
    at :math:`q_{prev}` during one solve, so the objective is well defined. With isotropic
    linear springs and :math:`w_q = 0`, one step from the springs' rest point is the
    minimum-norm solution :math:`J^+ e` (eq. 3.12).

Velocity (eqs. 3.22-3.24)
    :math:`\min \tfrac12 (\dot q - \dot q_0)^T R (\dot q - \dot q_0) + w_{\dot q} \tfrac12
    (\dot q - \dot q_{prev})^T M (\dot q - \dot q_{prev})` s.t. :math:`J \dot q = v_{task}`,
    with :math:`\dot q_0 = (q_k - q_{k-1})/h` (eq. 3.21 with :math:`\rho_\infty = 0`).

Acceleration (eqs. 3.27-3.29)
    :math:`\min \tfrac12 (\ddot q - \ddot q_0)^T M (\ddot q - \ddot q_0) + w_{\ddot q} \tfrac12
    (\ddot q - \ddot q_{prev})^T M (\ddot q - \ddot q_{prev})` s.t.
    :math:`J \ddot q = a_{task} - \dot J \dot q`, :math:`\ddot q_0 = (\dot q_k - \dot q_{k-1})/h`.

Each equality-constrained quadratic is one KKT solve, refined once, so the constraint holds
to rounding (the residuals are returned, never assumed).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.errors import IKConvergenceError

from .chains import Chain
from .springs import ErgonomicSprings


@dataclass(frozen=True)
class IKWeights:
    """Weights of the three levels (thesis notation), with their defaults.

    Attributes:
        w_q: Distance from the previous posture, eq. 3.14 [1/s^2 in units of M: J/(kg m^2)].
        w_qd: Velocity increment weight, eq. 3.22 (dimensionless against R scaled by M).
        w_qdd: Acceleration increment weight, eq. 3.27 (dimensionless).
        velocity_weights: Diagonal of R in eq. 3.22 [kg m^2]. The thesis leaves R free ("the
            identity, or an arbitrary diagonal matrix of weights"); None gives 0.01 kg m^2 per
            joint, the order of the arm's mass-matrix entries, so both terms weigh alike.
        tolerance: Newton stops when the task error is below this [m, rad] ...
        step_tolerance: ... and the Newton step below this [rad]. With the constraint
            curvature the iteration converges quadratically (measured on the collective:
            next step <= 10 x square of the last), so a last step of 1e-6 rad leaves an
            optimality error of about 1e-11 rad in the null space; the constraint itself is
            held to ``tolerance`` regardless.
        max_iterations: Newton iteration limit.
        max_step: Largest Newton step norm [rad] (steps are scaled down to it).
    """

    w_q: float = 1.0
    w_qd: float = 1.0
    w_qdd: float = 1.0
    velocity_weights: NDArray[np.float64] | None = None
    tolerance: float = 1e-12
    step_tolerance: float = 1e-6
    max_iterations: int = 50
    max_step: float = 0.5


@dataclass(frozen=True)
class PositionSolution:
    q: NDArray[np.float64]
    iterations: int
    residual: NDArray[np.float64]  # task error at q (m,)
    multipliers: NDArray[np.float64] = field(repr=False, default=None)


def solve_kkt(hessian: NDArray, jacobian: NDArray, linear: NDArray, rhs: NDArray
              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Solve :math:`\begin{bmatrix} H & J^T \\ J & 0\end{bmatrix} [x; \lambda] = [g; b]`.

    That is :math:`\min \tfrac12 x^T H x - g^T x` s.t. :math:`J x = b`. One step of iterative
    refinement brings the constraint residual to rounding level. Shapes: H (n, n), J (m, n),
    g (n,), b (m,); returns x (n,), lambda (m,).
    """
    n, m = hessian.shape[0], jacobian.shape[0]
    kkt = np.zeros((n + m, n + m))
    kkt[:n, :n] = hessian
    kkt[:n, n:] = jacobian.T
    kkt[n:, :n] = jacobian
    b = np.concatenate([linear, rhs])
    lu = np.linalg.solve(kkt, b)
    lu += np.linalg.solve(kkt, b - kkt @ lu)
    return lu[:n], lu[n:]


class RedundantIK:
    """The three-level solver for a :class:`~arm_ik.chains.Chain` with ergonomic springs."""

    def __init__(self, chain: Chain, springs: ErgonomicSprings,
                 weights: IKWeights = IKWeights()) -> None:
        self.chain = chain
        self.springs = springs
        self.weights = weights
        n = chain.ndof
        r = weights.velocity_weights
        self.velocity_weight_matrix = np.diag(
            np.full(n, 0.01) if r is None else np.asarray(r, dtype=float))

    # ------------------------------------------------------------------ position
    def configuration_gradient(self, q: NDArray) -> tuple[NDArray, NDArray]:
        """Gradient (n,) and Hessian (n, n) of the configuration energy E(q)."""
        pg, ph = self.chain.passive(q)
        return self.springs.gradient(q) + pg, self.springs.hessian(q) + ph

    def newton_step(self, q: NDArray, target, q_prev: NDArray, mass: NDArray,
                    multipliers: NDArray | None = None, w_q: float | None = None
                    ) -> tuple[NDArray, NDArray, NDArray]:
        """One KKT Newton step at q with the previous iterate's ``multipliers`` (None: none
        known, no curvature term): returns (dq, new multipliers, task error at q).
        ``w_q`` overrides the weight of the distance term (0: pure energy minimum)."""
        w = self.weights.w_q if w_q is None else w_q
        grad, hess = self.configuration_gradient(q)
        grad = grad + 2.0 * w * mass @ (q - q_prev)
        hess = hess + 2.0 * w * mass
        if multipliers is not None:
            hess = hess + self.chain.task_curvature(q, multipliers)
        err = self.chain.task_error(q, target)
        dq, lam = solve_kkt(hess, self.chain.task_jacobian(q), -grad, err)
        return dq, lam, err

    def position(self, target, q_start: ArrayLike, q_prev: ArrayLike | None = None,
                 mass: NDArray | None = None, multipliers: NDArray | None = None,
                 w_q: float | None = None) -> PositionSolution:
        """Solve the position level from ``q_start``.

        Args:
            target: Task target (a :class:`~arm_ik.chains.Pose` for the arm).
            q_start: Initial iterate [rad], shape (n,).
            q_prev: Previous posture of the distance term [rad]; defaults to ``q_start``.
            mass: M to weight the distance term; defaults to M(q_prev).
            multipliers: Multipliers to start the curvature term with (e.g. the previous
                sample's); None starts without it.
            w_q: Override of the distance weight (0 finds the energy minimum itself).

        Raises:
            IKConvergenceError: No convergence within ``max_iterations`` (the last task error
                is in the message).
        """
        q = np.array(q_start, dtype=float)
        q_prev = q.copy() if q_prev is None else np.asarray(q_prev, dtype=float)
        mass = self.chain.mass_matrix(q_prev) if mass is None else mass
        tol = self.weights.tolerance
        err = self.chain.task_error(q, target)
        lam = multipliers
        for it in range(1, self.weights.max_iterations + 1):
            dq, lam, _ = self.newton_step(q, target, q_prev, mass, lam, w_q)
            norm = np.linalg.norm(dq)
            if norm > self.weights.max_step:
                dq *= self.weights.max_step / norm
            q = q + dq
            err = self.chain.task_error(q, target)
            if not np.all(np.isfinite(q)):
                break
            if np.max(np.abs(err)) <= tol and np.max(np.abs(dq)) <= self.weights.step_tolerance:
                return PositionSolution(q, it, err, lam)
        raise IKConvergenceError(
            f"position level did not converge in {self.weights.max_iterations} Newton "
            f"iterations (task error {np.max(np.abs(err)):.3g})")

    # ------------------------------------------------------------------ velocity
    def velocity(self, q: NDArray, task_velocity: NDArray, qd_ref: NDArray, qd_prev: NDArray,
                 mass: NDArray | None = None, jacobian: NDArray | None = None
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Velocity level; returns (qd [rad/s], residual J qd - v_task)."""
        mass = self.chain.mass_matrix(q) if mass is None else mass
        jac = self.chain.task_jacobian(q) if jacobian is None else jacobian
        r = self.velocity_weight_matrix
        w = self.weights.w_qd
        qd, _ = solve_kkt(r + w * mass, jac, r @ qd_ref + w * mass @ qd_prev, task_velocity)
        return qd, jac @ qd - task_velocity

    # ------------------------------------------------------------------ acceleration
    def acceleration(self, q: NDArray, qd: NDArray, task_acceleration: NDArray,
                     qdd_ref: NDArray, qdd_prev: NDArray, mass: NDArray | None = None,
                     jacobian: NDArray | None = None
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Acceleration level; returns (qdd [rad/s^2], residual J qdd + Jdot qd - a_task)."""
        mass = self.chain.mass_matrix(q) if mass is None else mass
        jac = self.chain.task_jacobian(q) if jacobian is None else jacobian
        bias = self.chain.task_bias(q, qd)
        w = self.weights.w_qdd
        qdd, _ = solve_kkt((1.0 + w) * mass, jac, mass @ qdd_ref + w * mass @ qdd_prev,
                           task_acceleration - bias)
        return qdd, jac @ qdd + bias - task_acceleration
