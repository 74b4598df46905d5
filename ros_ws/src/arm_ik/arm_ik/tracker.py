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

The whole three-level iteration of a sample is compiled (:func:`arm_ik.kernels.tracker.step`,
no Python inside); :meth:`LeverIK.track` runs many samples in one call of the compiled loop
:func:`~arm_ik.kernels.tracker.track`, and :meth:`LeverIK.step` is that call for one sample.
Every sample carries its constraint residuals; nothing is published or returned for a sample
that failed, and a failed sample leaves the tracker's state as it was.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from arm_model import MIRROR, MIRROR6

from .cockpit import LeverCockpit, Pose
from .errors import IKConvergenceError, IKError, TrajectoryJumpError, UnreachableTargetError
from .kernels import tracker as _k
from .solver import IKWeights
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


@dataclass(frozen=True)
class IKTrajectory:
    """Many solved samples (:meth:`LeverIK.track`).

    Attributes:
        t: Sample times [s] (N,).
        q, qd, qdd: (N, 7) [rad, rad/s, rad/s^2].
        residuals: (N, 3, 6): position, velocity and acceleration residuals per sample (world).
        iterations: Newton iterations (N,).
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    residuals: NDArray[np.float64]
    iterations: NDArray[np.int64]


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
        self.springs = springs or ErgonomicSprings.from_limits(self.model.joint_limits)
        self.weights = weights
        self.max_grip_step = max_grip_step
        self.reach = self.model.reach
        left = self.model.side == "left"
        # The kernels work in the internal right-arm world: the lever is mirrored into it once
        # and the residuals (twists) mirrored back with MIRROR6.
        self._s6 = MIRROR6 if left else np.eye(6)
        self._lever = cockpit.lever_data(MIRROR if left else None)
        self._settings = weights.settings(self.springs, passive_muscles,
                                          max_grip_step=max_grip_step, reach=self.reach)
        self._state: _k.IKState | None = None
        self._last: IKSample | None = None
        self._info = np.zeros(4)

    @property
    def last(self) -> IKSample | None:
        return self._last

    def load_kernels(self, guess: NDArray) -> None:
        """Load (or, with a stale cache, compile) the tracker's kernels now, not at the first
        sample: one initial-posture solve at the lever's reference angle from ``guess`` [rad]
        (its outcome is ignored) and a zero-sample ``track``. The state is left untouched."""
        _k.initial_posture(
            self.model.data, self._settings, self._lever, float(self.cockpit.reference_angle),
            np.ascontiguousarray(guess, dtype=np.float64), np.empty(7), np.zeros(4))
        empty, rows = np.empty(0), np.empty((0, 7))
        _k.track(self.model.data, self._settings, self._lever, _k.new_state(np.zeros(7)), empty,
                 empty, empty, empty, rows, rows, rows, np.empty((0, 3, 6)),
                 np.zeros(0, dtype=np.int64), np.zeros(4))

    def check_reachable(self, target: Pose) -> None:
        """Raise UnreachableTargetError if the grip is beyond the arm's reach."""
        distance = float(np.linalg.norm(target.position - self.model.shoulder))
        if distance > self.reach:
            raise self._error(_k.STATUS_UNREACHABLE, np.array([distance, 0.0, 0.0, 0.0]), np.nan)

    def initial_posture(self, angle: float, guess: NDArray) -> NDArray[np.float64]:
        """The posture at lever angle ``angle`` [rad], from a nominal ``guess`` [rad]: the
        minimum of the configuration energy on the grip constraint (no distance term), so that
        the trajectory starts at rest in the null space instead of drifting to it."""
        out = np.empty(7)
        status = _k.initial_posture(self.model.data, self._settings, self._lever, float(angle),
                                    np.ascontiguousarray(guess, dtype=np.float64), out,
                                    self._info)
        if status != _k.STATUS_OK:
            raise self._error(status, self._info, np.nan)
        return out

    def reset(self, q: NDArray) -> None:
        """Start a new trajectory from posture ``q`` (no velocity history)."""
        self._state = _k.new_state(q)
        self._last = IKSample(np.nan, self._state.q.copy(), np.zeros(7), np.zeros(7),
                              np.zeros(6), np.zeros(6), np.zeros(6), 0)

    def _require_state(self) -> _k.IKState:
        if self._state is None:
            raise RuntimeError("call reset() with an initial posture first")
        return self._state

    def step(self, t: float, angle: float, rate: float, acceleration: float) -> IKSample:
        """Solve sample ``t`` [s] for lever angle [rad], rate [rad/s], acceleration [rad/s^2]."""
        state = self._require_state()
        q, qd, qdd, res = np.empty((1, 7)), np.empty((1, 7)), np.empty((1, 7)), np.empty((1, 3, 6))
        iterations = np.zeros(1, dtype=np.int64)
        one = np.empty((4, 1))
        one[:, 0] = t, angle, rate, acceleration
        _, status = _k.track(self.model.data, self._settings, self._lever, state, one[0], one[1],
                             one[2], one[3], q, qd, qdd, res, iterations, self._info)
        if status != _k.STATUS_OK:
            raise self._error(status, self._info, t)
        r = res[0] @ self._s6.T
        self._last = IKSample(float(t), q[0], qd[0], qdd[0], r[0], r[1], r[2], int(iterations[0]))
        return self._last

    def track(self, t: NDArray, angle: NDArray, rate: NDArray, acceleration: NDArray
              ) -> IKTrajectory:
        """Solve N samples in one compiled call (arrays (N,) of s, rad, rad/s, rad/s^2).

        Raises the error of the first sample that fails, as :meth:`step` would; the samples
        before it are solved and the tracker's state is that of the last of them."""
        traj, error = self.track_until_error(t, angle, rate, acceleration)
        if error is not None:
            raise error
        return traj

    def track_until_error(self, t: NDArray, angle: NDArray, rate: NDArray,
                          acceleration: NDArray) -> tuple[IKTrajectory, Exception | None]:
        """:meth:`track` that returns instead of raising: the trajectory of the samples solved
        (all of them, or those before the first that failed) and that sample's error (None
        if every sample was solved)."""
        state = self._require_state()
        f = lambda v: np.ascontiguousarray(v, dtype=np.float64)  # noqa: E731
        t, angle, rate, acceleration = f(t), f(angle), f(rate), f(acceleration)
        n = t.shape[0]
        q, qd, qdd = np.empty((n, 7)), np.empty((n, 7)), np.empty((n, 7))
        res, iterations = np.empty((n, 3, 6)), np.zeros(n, dtype=np.int64)
        done, status = _k.track(self.model.data, self._settings, self._lever, state, t, angle,
                                rate, acceleration, q, qd, qdd, res, iterations, self._info)
        if done:
            r = res[done - 1] @ self._s6.T
            self._last = IKSample(float(t[done - 1]), q[done - 1].copy(), qd[done - 1].copy(),
                                  qdd[done - 1].copy(), r[0], r[1], r[2],
                                  int(iterations[done - 1]))
        error = None if status == _k.STATUS_OK else self._error(status, self._info, t[done])
        k = done if error is not None else n
        return IKTrajectory(t[:k], q[:k], qd[:k], qdd[:k], res[:k] @ self._s6.T,
                            iterations[:k]), error

    def _error(self, status: int, info: NDArray, t: float) -> Exception:
        """The exception of a kernel status, with the messages users and tests rely on."""
        if status == _k.STATUS_JUMP:
            return TrajectoryJumpError(
                f"lever jump at t = {t:.6f} s: the grip moves {info[0] * 1e3:.1f} mm in one "
                f"sample (limit {self.max_grip_step * 1e3:.1f} mm)")
        if status == _k.STATUS_UNREACHABLE:
            return UnreachableTargetError(
                f"grip {info[0]:.3f} m from the shoulder, beyond the arm's reach "
                f"{self.reach:.3f} m (cockpit {self.cockpit.name!r}, preset {self.model.name!r})")
        if status == _k.STATUS_NOT_CONVERGED:
            return IKConvergenceError(
                f"position level did not converge in {self.weights.max_iterations} Newton "
                f"iterations (task error {info[0]:.3g})")
        if status == _k.STATUS_TIME:
            return ValueError(f"sample times must increase (t = {info[0]!r} after {info[1]!r})")
        if status == _k.STATUS_NOT_FINITE:
            return IKError(f"non-finite joint kinematics at {t:.6f} s")
        return IKError(f"IK kernel status {status} at {t:.6f} s")
