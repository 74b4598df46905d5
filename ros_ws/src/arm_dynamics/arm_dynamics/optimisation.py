r"""Static optimisation: joint torques shared among the 25 muscles (thesis eqs. 3.53-3.58).

For one sample (q, q̇, q̈) the inverse dynamics gives the torque the muscles must produce,
:math:`c = M \ddot q + h + g`, and the muscle model splits the muscles' torque into
:math:`c_0 + B_a a` (:mod:`arm_dynamics.kernels.split`). The activations solve thesis eq. 3.58,

.. math::

    \min_a\ \tfrac12 a^T W a \quad \text{s.t.} \quad B_a a = c - c_0, \quad 0 \le a \le 1.

**Reserve actuators.** Where no activation in [0, 1] produces c, the torque the muscles cannot
produce goes to per-joint reserves r [N m], as in OpenSim's static optimisation: a reserve is
an ideal torque :math:`r = r_0 u` whose control costs :math:`u^2`, so the sample solves

.. math::

    \min_{a, r}\ \tfrac12 a^T W a + \tfrac12 \sum_j (r_j / r_0)^2
    \quad \text{s.t.} \quad B_a a + r = c - c_0, \quad 0 \le a \le 1,

with the reserves' "optimal torque" :math:`r_0` = 1e-3 N m by default: a reserve costs as much
as a fully active muscle for every millinewton-metre it supplies, so the muscles give all they
can first (the reserves are the box-constrained least-squares deficit to 1e-12 relative).
Unlike OpenSim, the reserves are not in the QP when the muscles suffice: each sample first
solves the QP without them, so a producible torque is produced by the muscles *exactly*
(reserves zero, torque residual at rounding level), rather than with a penalty-sized reserve
(:math:`r_0^2 \mu`, μ the multiplier: about 4e-7 N m at r0 = 1e-3). The reserve QP runs only
on the samples where daqp reports the first one infeasible. (A single QP with a much smaller
r0 would do both, but at r0 = 1e-5 daqp's dual iterations lose the infeasible cases.)

The whole sample is one compiled call (:func:`arm_dynamics.kernels.split.sample`; N samples:
:func:`~arm_dynamics.kernels.split.many`): the torque split, then daqp (a dual active-set QP
solver in C) called from the compiled code through its C API (:mod:`arm_dynamics.kernels.daqp_c`),
warm-started from the previous sample's working set (usually one iteration), then the forces,
reserves and residual. The reserves, the QP's exit flag and iterations and the torque residual
of every sample are returned, never hidden. Should daqp fail on both QPs (or reach the
iteration limit), the sample gets the *reserve solution* (a = 0, every torque beyond the
passive one from the reserves), flagged by its status, and the next sample starts cold.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_model import ArmModel
from arm_model.errors import ArmModelError

from .errors import DynamicsInputError, OptimisationSettingsError
from .kernels import daqp_c
from .kernels import split as _k

MUSCLES, JOINTS = _k.MUSCLES, _k.JOINTS

#: Status of a sample's solution (:attr:`ActivationSolution.status`).
SOLVED, RESERVES, RESERVE_FALLBACK = _k.SOLVED, _k.RESERVES, _k.RESERVE_FALLBACK
STATUS_NAMES = {SOLVED: "solved by the muscles", RESERVES: "solved with reserves",
                RESERVE_FALLBACK: "reserve solution (QP failed)"}

#: Default reserve "optimal torque" r0 [N m] (see the module docstring).
RESERVE_OPTIMAL_TORQUE = 1e-3
#: daqp's primal feasibility tolerance: bounds and equality rows hold to this.
PRIMAL_TOLERANCE = 1e-9
#: daqp's default iteration limit per QP.
ITERATION_LIMIT = 10_000
_INFINITY = 1e30  # daqp's "no bound"


class SolveInfo(NamedTuple):
    """How one sample was solved (fields as :class:`ActivationSolution`)."""

    residual: float
    cost: float
    iterations: int
    exitflag: int
    status: int


@dataclass(frozen=True)
class ActivationSolution:
    """The static optimisation of one sample.

    Attributes:
        torque: Required joint torques c = M q̈ + h + g [N m] (7,).
        passive_torque: c_0, the muscles' torque at zero activation [N m] (7,).
        activation: a (25,), in [0, 1].
        force: Muscle forces F = F0 (f1 f2 a + f3) [N] (25,).
        muscle_torque: c_0 + B_a a [N m] (7,).
        reserve: Reserve torques r [N m] (7,): c = muscle_torque + reserve.
        residual: max |c - muscle_torque - reserve| [N m].
        cost: ½ aᵀ W a + ½ Σ (r/r0)².
        iterations: daqp iterations, of both QPs when the reserves were needed (0 for the
            reserve solution).
        exitflag: daqp's exit flag of the QP that gave the solution (1: optimal; negative:
            failed, for the reserve solution).
        status: :data:`SOLVED` (the muscles alone), :data:`RESERVES` (reserves needed) or
            :data:`RESERVE_FALLBACK`.
    """

    torque: NDArray[np.float64]
    passive_torque: NDArray[np.float64]
    activation: NDArray[np.float64]
    force: NDArray[np.float64]
    muscle_torque: NDArray[np.float64]
    reserve: NDArray[np.float64]
    residual: float
    cost: float
    iterations: int
    exitflag: int
    status: int


@dataclass(frozen=True)
class ActivationTrajectory:
    """Many samples' solutions (:meth:`StaticOptimisation.solve_many`); arrays with a leading
    sample axis N, fields as :class:`ActivationSolution`."""

    torque: NDArray[np.float64]
    passive_torque: NDArray[np.float64]
    activation: NDArray[np.float64]
    force: NDArray[np.float64]
    muscle_torque: NDArray[np.float64]
    reserve: NDArray[np.float64]
    residual: NDArray[np.float64]
    cost: NDArray[np.float64]
    iterations: NDArray[np.int64]
    exitflag: NDArray[np.int64]
    status: NDArray[np.int64]


class StaticOptimisation:
    """Activations, muscle forces and reserve torques of one arm, sample after sample.

    Args:
        model: The arm.
        weights: The diagonal of W (25,) (thesis eq. 3.58: the identity), or a scalar; > 0.
        reserve_optimal_torque: r0 [N m] (> 0); the reserve penalty is 1/r0² per (N m)².
        iteration_limit: daqp's iteration limit per QP (a bound on the work of a sample; one
            that hits it gets the reserve solution).

    The object keeps the QPs' working sets (the warm start) between calls: feed it the
    samples of one trajectory in order. :meth:`reset` forgets the warm start.

    :meth:`solve_sample` leaves the sample's arrays in :attr:`activation`, :attr:`force`,
    :attr:`reserve`, :attr:`muscle_torque`, :attr:`torque` and :attr:`passive_torque`:
    read-only views of one buffer that the next sample overwrites, so the per-sample path
    allocates nothing (the stage serializes them at once). A caller that keeps a sample's
    arrays uses :meth:`solve`, which returns copies.
    """

    def __init__(self, model: ArmModel, weights: ArrayLike = 1.0,
                 reserve_optimal_torque: float = RESERVE_OPTIMAL_TORQUE,
                 iteration_limit: int = ITERATION_LIMIT) -> None:
        w = np.full(MUSCLES, float(weights)) if np.ndim(weights) == 0 \
            else np.array(weights, dtype=float)
        if w.shape != (MUSCLES,) or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise OptimisationSettingsError(
                f"muscle weights must be {MUSCLES} positive numbers, got {np.ravel(weights)}")
        r0 = float(reserve_optimal_torque)
        if not (np.isfinite(r0) and r0 > 0):
            raise OptimisationSettingsError(
                f"reserve optimal torque must be positive, got {reserve_optimal_torque}")
        if int(iteration_limit) < 1:
            raise OptimisationSettingsError(
                f"iteration limit must be at least 1, got {iteration_limit}")
        self.model = model
        self.weights = w
        self.reserve_optimal_torque = r0
        self._data = model.data
        self._field = np.ascontiguousarray(model.inertial_field(), dtype=float)
        self._muscles_qp = self._qp(np.diag(w), MUSCLES, 0, iteration_limit)
        self._reserve_qp = self._qp(np.diag(np.r_[w, np.full(JOINTS, 1.0 / r0**2)]), MUSCLES,
                                    JOINTS, iteration_limit)
        self._out = np.zeros(_k.OUT_SIZE)
        self._info = np.zeros(_k.INFO_SIZE)
        #: The last sample's results (read-only views that the next sample overwrites;
        #: [N m], [N]; fields as :class:`ActivationSolution`).
        self.activation = self._view(_k.ACTIVATION, MUSCLES)
        self.force = self._view(_k.FORCE, MUSCLES)
        self.reserve = self._view(_k.RESERVE, JOINTS)
        self.muscle_torque = self._view(_k.MUSCLE_TORQUE, JOINTS)
        self.torque = self._view(_k.TORQUE, JOINTS)
        self.passive_torque = self._view(_k.PASSIVE_TORQUE, JOINTS)

    def _view(self, start: int, size: int) -> NDArray[np.float64]:
        """A read-only view of the kernel's output buffer (the kernel writes the buffer)."""
        view = self._out[start:start + size]
        view.flags.writeable = False
        return view

    @staticmethod
    def _qp(hessian, bounded: int, free: int, iteration_limit: int):
        """daqp buffers of a QP: ``bounded`` variables in [0, 1], then ``free`` ones, and the
        7 equality rows."""
        fb, ib, lb = daqp_c.new_qp(hessian, JOINTS, PRIMAL_TOLERANCE)
        n = bounded + free
        _, _, a, bu, bl, _, _, _ = daqp_c.offsets(n, n + JOINTS)
        if free:  # the rows [B_a | I]: the reserves' identity is constant (B_a: per sample)
            fb[a:a + JOINTS * n].reshape(JOINTS, n)[:, bounded:] = np.eye(JOINTS)
        fb[bu:bu + bounded], fb[bl:bl + bounded] = 1.0, 0.0
        fb[bu + bounded:bu + n], fb[bl + bounded:bl + n] = _INFINITY, -_INFINITY
        daqp_c.set_iteration_limit(lb, int(iteration_limit))
        return fb, ib, lb

    def reset(self) -> None:
        """Forget the warm start: the next sample starts both QPs from an empty working set."""
        for _, ib, _ in (self._muscles_qp, self._reserve_qp):
            ib[:ib.shape[0] - JOINTS] = 0

    # -- one sample --------------------------------------------------------------------------
    def solve_sample(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                     base_acceleration: ArrayLike | None = None) -> SolveInfo:
        """Solve the sample at q [rad], q̇ [rad/s], q̈ [rad/s²] (each (7,)), with an optional
        world-frame cockpit acceleration [m/s²] (3,), into :attr:`activation`,
        :attr:`force`, :attr:`reserve`, :attr:`muscle_torque`, :attr:`torque` (c) and
        :attr:`passive_torque` (c0): the stage's per-sample path, one compiled call.

        Those arrays are views that the next call overwrites (the class docstring): read
        them before the next sample, copy them, or call :meth:`solve` to keep them. Only the
        scalars are returned.

        Raises:
            DynamicsInputError: a value that is not finite, or a wrong shape.
        """
        q, qd, qdd = (_vector(v, name) for v, name in ((q, "q"), (qd, "qd"), (qdd, "qdd")))
        info = self._info
        _k.sample(self._data, q, qd, qdd, self._field_of(base_acceleration), *self._muscles_qp,
                  *self._reserve_qp, self.weights, self.reserve_optimal_torque, self._out, info)
        if info[4] == _k.BAD_INPUT:
            raise DynamicsInputError("joint kinematics not finite")
        return SolveInfo(float(info[0]), float(info[1]), int(info[2]), int(info[3]),
                         int(info[4]))

    def solve(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
              base_acceleration: ArrayLike | None = None) -> ActivationSolution:
        """:meth:`solve_sample`, its results copied into an :class:`ActivationSolution`."""
        info = self.solve_sample(q, qd, qdd, base_acceleration)
        return ActivationSolution(self.torque.copy(), self.passive_torque.copy(),
                                  self.activation.copy(), self.force.copy(),
                                  self.muscle_torque.copy(), self.reserve.copy(), *info)

    def qp_rows(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """B_a (7, 25) [N m] and c - c0 (7,) [N m] of the last sample (copies): the muscles'
        QP, for comparisons with other solvers."""
        fb = self._muscles_qp[0]
        _, _, a, bu, _, _, _, _ = daqp_c.offsets(MUSCLES, MUSCLES + JOINTS)
        return (fb[a:a + JOINTS * MUSCLES].reshape(JOINTS, MUSCLES).copy(),
                fb[bu + MUSCLES:bu + MUSCLES + JOINTS].copy())

    def _field_of(self, base_acceleration) -> NDArray[np.float64]:
        if base_acceleration is None:
            return self._field
        return np.ascontiguousarray(self.model.inertial_field(base_acceleration))

    # -- many samples ------------------------------------------------------------------------
    def solve_many(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                   base_acceleration: ArrayLike | None = None) -> ActivationTrajectory:
        """:meth:`solve` for the rows of (N, 7) q, q̇, q̈, in order, in one compiled call (the
        samples warm-start each other); ``base_acceleration`` (3,) or (N, 3) [m/s²].

        Raises:
            DynamicsInputError: a row that is not finite (named), or wrong shapes.
        """
        q, qd, qdd = (_rows(v, name) for v, name in ((q, "q"), (qd, "qd"), (qdd, "qdd")))
        n = q.shape[0]
        if qd.shape[0] != n or qdd.shape[0] != n:
            raise DynamicsInputError(f"q, qd, qdd have {n}, {qd.shape[0]}, {qdd.shape[0]} rows")
        fields = self._fields(base_acceleration, n)
        out = np.zeros((n, _k.OUT_SIZE))
        info = np.zeros((n, _k.INFO_SIZE))
        done = _k.many(self._data, q, qd, qdd, fields, *self._muscles_qp, *self._reserve_qp,
                       self.weights, self.reserve_optimal_torque, out, info)
        if done < n:
            raise DynamicsInputError(f"joint kinematics not finite in row {done}")
        return ActivationTrajectory(
            torque=out[:, _k.TORQUE:_k.TORQUE + JOINTS],
            passive_torque=out[:, _k.PASSIVE_TORQUE:_k.PASSIVE_TORQUE + JOINTS],
            activation=out[:, _k.ACTIVATION:_k.ACTIVATION + MUSCLES],
            force=out[:, _k.FORCE:_k.FORCE + MUSCLES],
            muscle_torque=out[:, _k.MUSCLE_TORQUE:_k.MUSCLE_TORQUE + JOINTS],
            reserve=out[:, _k.RESERVE:_k.RESERVE + JOINTS],
            residual=info[:, 0].copy(), cost=info[:, 1].copy(),
            iterations=info[:, 2].astype(np.int64), exitflag=info[:, 3].astype(np.int64),
            status=info[:, 4].astype(np.int64))

    def _fields(self, base_acceleration, n: int) -> NDArray[np.float64]:
        try:
            return self.model.inertial_field(base_acceleration, rows=n)
        except ArmModelError as exc:
            raise DynamicsInputError(str(exc)) from None


def _vector(value: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.ascontiguousarray(value, dtype=np.float64)
    if arr.shape != (JOINTS,):
        raise DynamicsInputError(f"{name} must have shape ({JOINTS},), got {arr.shape}")
    return arr


def _rows(value: ArrayLike, name: str) -> NDArray[np.float64]:
    arr = np.ascontiguousarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != JOINTS:
        raise DynamicsInputError(f"{name} must have shape (N, {JOINTS}), got {arr.shape}")
    return arr


__all__ = ["ActivationSolution", "ActivationTrajectory", "RESERVES", "RESERVE_FALLBACK",
           "RESERVE_OPTIMAL_TORQUE", "SOLVED", "STATUS_NAMES", "SolveInfo", "StaticOptimisation"]
