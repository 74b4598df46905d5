r"""Time-marching IK along an imposed lever motion: positions, then velocities, then accelerations.

At each sample k (step h), with the imposed grip pose, twist and acceleration:

1. position level from :math:`q_{k-1}` (Newton on the KKT system, M frozen at :math:`q_{k-1}`);
2. velocity level with :math:`\dot q_0 = (q_k - q_{k-1})/h` and
   :math:`\dot q_{prev} = \dot q_{k-1}`;
3. acceleration level with :math:`\ddot q_0 = (\dot q_k - \dot q_{k-1})/h`, :math:`\ddot q_{prev}
   = \ddot q_{k-1}`.

The first sample has no history. Its references are the rates of the energy-optimal posture
itself: the optimum moves with the target so that the Lagrangian's Hessian :math:`H_L` and the
task Jacobian satisfy :math:`H_L \dot q + J^T \dot\lambda = 0`, :math:`J \dot q = v`, i.e.
:math:`\dot q_0 = \arg\min \tfrac12 \dot q^T H_L \dot q` s.t. :math:`J \dot q = v` (and the same
for :math:`\ddot q_0` with the acceleration constraint, neglecting :math:`\dot H_L`). Starting from
zero instead would put a null-space transient of tens of rad/s^2 into the first accelerations.
Every sample carries its constraint residuals; nothing is published or returned for a
sample that failed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from arm_ik.cockpit import LeverCockpit
from arm_ik.errors import TrajectoryJumpError, UnreachableTargetError

from .chains import ArmHandChain, Pose
from .solver import IKWeights, RedundantIK, solve_kkt
from .springs import ErgonomicSprings


@dataclass(frozen=True)
class IKSample:
    """One solved sample.

    Attributes:
        t: Sample time [s].
        q, qd, qdd: Joint positions [rad], velocities [rad/s], accelerations [rad/s^2], (7,).
        position_residual: Task error after Newton [m, m, m, rad, rad, rad], (6,).
        velocity_residual: J qd - twist [m/s, rad/s], (6,).
        acceleration_residual: J qdd + Jdot qd - acceleration [m/s^2, rad/s^2], (6,).
        iterations: Newton iterations of the position level.
    """

    t: float
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    position_residual: NDArray[np.float64]
    velocity_residual: NDArray[np.float64]
    acceleration_residual: NDArray[np.float64]
    iterations: int


class LeverIK:
    """The arm following a lever of a :class:`~arm_ik.cockpit.LeverCockpit`.

    Args:
        model: The subject (any placement; it is re-placed in the cockpit).
        cockpit: The cockpit; its side must match the model's.
        weights: Solver weights.
        springs: Ergonomic springs; default: over the model's joint ranges, w1 = w2 = 1 J.
        passive_muscles: Include the muscles' passive elastic energy at position level.
        max_grip_step: Largest grip displacement between two samples [m]; a larger one is a
            lever jump (the arm cannot follow it within one sample) and raises
            :class:`~arm_ik.errors.TrajectoryJumpError`.
    """

    def __init__(self, model, cockpit: LeverCockpit, weights: IKWeights = IKWeights(),
                 springs: ErgonomicSprings | None = None, passive_muscles: bool = True,
                 max_grip_step: float = 0.02) -> None:
        if model.side != cockpit.side:
            raise ValueError(f"cockpit {cockpit.name!r} is for the {cockpit.side} arm, "
                             f"the model is a {model.side} arm")
        self.model = cockpit.place(model)
        self.cockpit = cockpit
        self.chain = ArmHandChain(self.model, passive_muscles=passive_muscles)
        self.springs = springs or ErgonomicSprings.from_limits(self.model.joint_limits)
        self.solver = RedundantIK(self.chain, self.springs, weights)
        self.max_grip_step = max_grip_step
        self._last: IKSample | None = None
        self._last_grip: NDArray | None = None
        self._multipliers: NDArray | None = None
        self._mass: NDArray | None = None
        p = self.model.params
        # Farthest the grip can be from the shoulder: straight arm, grip offset from the wrist.
        wrist_to_grip = np.linalg.norm(p.grip - np.array([0.0, -p.axis_offset, 0.0]))
        self.reach = p.humerus_length + np.hypot(p.forearm_length, 2 * p.axis_offset) \
            + wrist_to_grip

    @property
    def last(self) -> IKSample | None:
        return self._last

    def check_reachable(self, target: Pose) -> None:
        """Raise UnreachableTargetError if the grip is beyond the arm's reach."""
        distance = float(np.linalg.norm(target.position - self.model.shoulder))
        if distance > self.reach:
            raise UnreachableTargetError(
                f"grip {distance:.3f} m from the shoulder, beyond the arm's reach "
                f"{self.reach:.3f} m (cockpit {self.cockpit.name!r}, preset {self.model.name!r})")

    def initial_posture(self, angle: float, guess: NDArray) -> NDArray[np.float64]:
        """The posture at lever angle ``angle`` [rad], from a nominal ``guess`` [rad]: the
        minimum of the configuration energy on the grip constraint (no distance term), so that
        the trajectory starts at rest in the null space instead of drifting to it."""
        target = self.cockpit.grip_pose(angle)
        self.check_reachable(target)
        return self.solver.position(target, guess, w_q=0.0).q

    def reset(self, q: NDArray) -> None:
        """Start a new trajectory from posture ``q`` (no velocity history)."""
        self._last = IKSample(np.nan, np.asarray(q, float).copy(), np.zeros(7), np.zeros(7),
                              np.zeros(6), np.zeros(6), np.zeros(6), 0)
        self._last_grip = None
        self._multipliers = None
        self._mass = None

    def _lagrangian_hessian(self, q: NDArray, mass: NDArray, multipliers: NDArray
                            ) -> NDArray[np.float64]:
        """Hessian of the position-level Lagrangian at a solution (energy, distance, curvature)."""
        _, hess = self.solver.configuration_gradient(q)
        hess = (hess + 2.0 * self.solver.weights.w_q * mass
                + self.chain.task_curvature(q, multipliers))
        return 0.5 * (hess + hess.T)

    def step(self, t: float, angle: float, rate: float, acceleration: float) -> IKSample:
        """Solve sample ``t`` [s] for lever angle [rad], rate [rad/s], acceleration [rad/s^2]."""
        if self._last is None:
            raise RuntimeError("call reset() with an initial posture first")
        prev = self._last
        target = self.cockpit.grip_pose(angle)
        if self._last_grip is not None:
            jump = float(np.linalg.norm(target.position - self._last_grip))
            if jump > self.max_grip_step:
                raise TrajectoryJumpError(
                    f"lever jump at t = {t:.6f} s: the grip moves {jump * 1e3:.1f} mm in one "
                    f"sample (limit {self.max_grip_step * 1e3:.1f} mm)")
        self.check_reachable(target)
        first = np.isnan(prev.t)
        h = None if first else t - prev.t
        if h is not None and not h > 0:
            raise ValueError(f"sample times must increase (t = {t!r} after {prev.t!r})")
        mass_prev = self._mass if self._mass is not None else self.chain.mass_matrix(prev.q)
        # Start Newton from the Taylor prediction of the posture: the objective (anchored at
        # q_prev) is unchanged, but the first step is then O(h^3) small and one iteration
        # usually meets the stopping rule.
        q_start = prev.q if first else prev.q + h * prev.qd + (0.5 * h * h) * prev.qdd
        pos = self.solver.position(target, q_start, q_prev=prev.q, mass=mass_prev,
                                   multipliers=self._multipliers)
        q = pos.q
        mass = self.chain.mass_matrix(q)
        jac = self.chain.task_jacobian(q)
        twist = self.cockpit.grip_twist(angle, rate)
        task_acc = self.cockpit.grip_acceleration(angle, rate, acceleration)
        if first:
            hess = self._lagrangian_hessian(q, mass, pos.multipliers)
            qd_ref, _ = solve_kkt(hess, jac, np.zeros(7), twist)
            qd_prev = qd_ref
        else:
            qd_ref, qd_prev = (q - prev.q) / h, prev.qd
        qd, vres = self.solver.velocity(q, twist, qd_ref, qd_prev, mass, jac)
        if first:
            qdd_ref, _ = solve_kkt(hess, jac, np.zeros(7), task_acc - self.chain.task_bias(q, qd))
            qdd_prev = qdd_ref
        else:
            qdd_ref, qdd_prev = (qd - prev.qd) / h, prev.qdd
        qdd, ares = self.solver.acceleration(q, qd, task_acc, qdd_ref, qdd_prev, mass, jac)
        sample = IKSample(t, q, qd, qdd, pos.residual, vres, ares, pos.iterations)
        self._last = sample
        self._mass = mass
        self._multipliers = pos.multipliers
        self._last_grip = target.position
        return sample
