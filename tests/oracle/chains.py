r"""Serial chains with an imposed end-effector task, as the redundant IK solver sees them.

A chain exposes, for joint coordinates q (n,) and a task of dimension m:

* ``task_error(q, target)`` (m,): target minus current task coordinates (for a pose:
  position error [m] and the rotation vector :math:`\log(R_{target} R^T)` [rad], world frame);
* ``task_jacobian(q)`` (m, n): the task velocity per joint velocity;
* ``task_bias(q, qd)`` (m,): :math:`\dot J \dot q`;
* ``mass_matrix(q)`` (n, n);
* ``task_curvature(q, multipliers)`` (n, n):
  :math:`\sum_k \lambda_k \partial J_{k\cdot}/\partial q`,
  the constraint part of the Lagrangian's Hessian, which makes the position-level Newton
  iteration quadratically convergent;
* ``passive(q)``: gradient (n,) [J/rad] and a positive semi-definite Hessian approximation
  (n, n) of a configuration energy that joins the ergonomic springs (the muscles' passive
  elastic energy for the arm, nothing for a robot).

The same solver runs the thesis' planar 3-link robot (section 3.3, Table 7) and the 7-DOF arm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from . import muscle_law
from .model import ArmModel
from .rotations import log_so3


@dataclass(frozen=True)
class Pose:
    """A target: grip position [m] (3,) and hand orientation (3, 3) in the world frame."""

    position: NDArray[np.float64]
    rotation: NDArray[np.float64]


class Chain(Protocol):
    ndof: int
    ntask: int

    def task_error(self, q: NDArray, target) -> NDArray: ...
    def task_jacobian(self, q: NDArray) -> NDArray: ...
    def task_bias(self, q: NDArray, qd: NDArray) -> NDArray: ...
    def task_curvature(self, q: NDArray, multipliers: NDArray) -> NDArray: ...
    def mass_matrix(self, q: NDArray) -> NDArray: ...
    def passive(self, q: NDArray) -> tuple[NDArray, NDArray]: ...


class ArmHandChain:
    r"""The 7-DOF arm with the hand pose (6 coordinates at the grip point) imposed.

    Args:
        model: The arm.
        passive_muscles: Add the muscles' passive elastic energy
            :math:`\sum_i \int F_{0,i} f_3(l/L_{0,i})\,dl` to the configuration energy
            (thesis 3.2.1), with gradient :math:`L^T F_{passive}` and Hessian
            :math:`L^T \mathrm{diag}(\partial F_{passive}/\partial l) L
            + \sum_i F_{passive,i}\, \partial^2 l_i/\partial q^2`.
        passive_weight: Scale of that energy (dimensionless).
        exact_hessian: Keep the curvature term :math:`\sum F \partial^2 l` (quadratic Newton
            convergence, the 25 length Hessians per iteration); False keeps only the
            Gauss-Newton part (cheaper iterations, linear convergence in the null space).
    """

    ndof = 7
    ntask = 6

    def __init__(self, model: ArmModel, passive_muscles: bool = True,
                 passive_weight: float = 1.0, exact_hessian: bool = True) -> None:
        self.model = model
        self.passive_muscles = passive_muscles
        self.passive_weight = passive_weight
        self.exact_hessian = exact_hessian

    def task_error(self, q, target: Pose):
        p, r = self.model.hand_pose(q)
        return np.concatenate([target.position - p, log_so3(target.rotation @ r.T)])

    def task_jacobian(self, q):
        return self.model.hand_jacobian(q)

    def task_bias(self, q, qd):
        return self.model.hand_bias(q, qd)

    def task_curvature(self, q, multipliers):
        return np.einsum("k,kij->ij", multipliers, self.model.hand_jacobian_derivative(q))

    def mass_matrix(self, q):
        return self.model.mass_matrix(q)

    def passive(self, q):
        if not self.passive_muscles:
            return np.zeros(7), np.zeros((7, 7))
        geo = self.model.muscle_geometry(q, hessian=self.exact_hessian)
        L0, F0 = self.model.params.optimal_length, self.model.params.peak_force
        x = geo.lengths / L0
        force = F0 * muscle_law.f3(x)
        stiffness = F0 * muscle_law.df3(x) / L0
        lt = geo.jacobian.T
        hess = (lt * stiffness) @ geo.jacobian
        if self.exact_hessian:
            hess = hess + np.einsum("n,nij->ij", force, geo.hessian)
        w = self.passive_weight
        return w * (lt @ force), w * hess

    def passive_energy(self, q) -> float:
        """The passive muscle energy [J] (for reports and tests)."""
        if not self.passive_muscles:
            return 0.0
        lengths = self.model.muscle_lengths(q)
        return self.passive_weight * float(np.sum(muscle_law.passive_energy(
            lengths, self.model.params.optimal_length, self.model.params.peak_force)))


class PlanarChain:
    r"""Planar serial robot of revolute joints, end-point position imposed (thesis 3.3).

    Coordinates are relative joint angles: link k's absolute angle is
    :math:`\theta_k = \sum_{j \le k} q_j`. Links are uniform bars of length ``lengths`` [m],
    centre of mass at mid-length, masses [kg], centroidal inertias [kg m^2]; gravity is
    ignored (kinematics only needs M as a weight).
    """

    def __init__(self, lengths, masses, inertias) -> None:
        self.lengths = np.asarray(lengths, dtype=float)
        self.masses = np.asarray(masses, dtype=float)
        self.inertias = np.asarray(inertias, dtype=float)
        self.ndof = len(self.lengths)
        self.ntask = 2

    @classmethod
    def thesis_table7(cls) -> PlanarChain:
        """The 3-link robot of thesis Table 7 (2L = 0.32 m, 1.8/1.6/1.6 kg, 0.015/0.013/0.013)."""
        return cls([0.32, 0.32, 0.32], [1.8, 1.6, 1.6], [0.015, 0.013, 0.013])

    def _absolute(self, q):
        return np.cumsum(q)

    def end_point(self, q) -> NDArray[np.float64]:
        th = self._absolute(q)
        return np.array([np.sum(self.lengths * np.cos(th)), np.sum(self.lengths * np.sin(th))])

    def task_error(self, q, target):
        return np.asarray(target, dtype=float) - self.end_point(q)

    def _point_jacobian(self, q, upto: int, fraction: float) -> NDArray[np.float64]:
        """Jacobian (2, n) of the point at ``fraction`` of link ``upto``."""
        th = self._absolute(q)
        reach = self.lengths.copy()
        reach[upto] *= fraction
        reach[upto + 1:] = 0.0
        dx = -reach * np.sin(th)
        dy = reach * np.cos(th)
        # d(theta_k)/d(q_j) = 1 for j <= k: suffix sums of the link contributions.
        jx = np.cumsum(dx[::-1])[::-1]
        jy = np.cumsum(dy[::-1])[::-1]
        jac = np.vstack([jx, jy])
        jac[:, upto + 1:] = 0.0
        return jac

    def task_jacobian(self, q):
        return self._point_jacobian(q, self.ndof - 1, 1.0)

    def task_bias(self, q, qd):
        th = self._absolute(q)
        w = np.cumsum(qd)
        return np.array([-np.sum(self.lengths * np.cos(th) * w**2),
                         -np.sum(self.lengths * np.sin(th) * w**2)])

    def task_curvature(self, q, multipliers):
        th = self._absolute(q)
        n = self.ndof
        # d2x/dq_i dq_j = -sum_{k >= max(i,j)} L_k cos(theta_k), same with sin for y.
        cx = np.cumsum((self.lengths * np.cos(th))[::-1])[::-1]
        cy = np.cumsum((self.lengths * np.sin(th))[::-1])[::-1]
        idx = np.maximum.outer(np.arange(n), np.arange(n))
        return -multipliers[0] * cx[idx] - multipliers[1] * cy[idx]

    def mass_matrix(self, q):
        n = self.ndof
        m = np.zeros((n, n))
        lower = np.tril(np.ones((n, n)))  # d(theta_k)/dq: row k has ones up to k
        for k in range(n):
            jv = self._point_jacobian(q, k, 0.5)
            m += self.masses[k] * jv.T @ jv + self.inertias[k] * np.outer(lower[k], lower[k])
        return m

    def passive(self, q):
        return np.zeros(self.ndof), np.zeros((self.ndof, self.ndof))
