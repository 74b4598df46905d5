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

The QPs are solved by daqp (a dual active-set solver) through persistent workspaces
(:class:`daqp.Model`): the Hessian is factorised once, each sample updates only the
constraint rows and their bounds, and the previous sample's active set is the warm start
(usually one iteration). The reserves, the QP's exit flag and iterations and the torque
residual of every sample are returned, never hidden. Should daqp fail on both, the sample
gets the *reserve solution* (a = 0, every torque beyond the passive one from the reserves),
flagged by its status, and the workspaces are set up afresh for the next sample.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import daqp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_model import ArmModel

from .errors import DynamicsInputError, OptimisationSettingsError
from .kernels import split as _k

MUSCLES, JOINTS = _k.MUSCLES, _k.JOINTS
_N = MUSCLES + JOINTS
_EQUALITY = 5  # daqp's sense flag of an equality constraint
_INFINITY = 1e30  # daqp's "no bound"

#: Status of a sample's solution (:attr:`ActivationSolution.status`).
SOLVED, RESERVES, RESERVE_FALLBACK = 0, 1, 2
STATUS_NAMES = {SOLVED: "solved by the muscles", RESERVES: "solved with reserves",
                RESERVE_FALLBACK: "reserve solution (QP failed)"}

#: Default reserve "optimal torque" r0 [N m] (see the module docstring).
RESERVE_OPTIMAL_TORQUE = 1e-3
#: daqp's primal feasibility tolerance: bounds and equality rows hold to this.
PRIMAL_TOLERANCE = 1e-9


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

    The object keeps the QP workspace (and hence the warm start) between calls: feed it the
    samples of one trajectory in order. :meth:`reset` forgets the warm start.
    """

    def __init__(self, model: ArmModel, weights: ArrayLike = 1.0,
                 reserve_optimal_torque: float = RESERVE_OPTIMAL_TORQUE) -> None:
        w = np.broadcast_to(np.asarray(weights, dtype=float), (MUSCLES,)).copy() \
            if np.ndim(weights) == 0 else np.asarray(weights, dtype=float)
        if w.shape != (MUSCLES,) or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise OptimisationSettingsError(
                f"muscle weights must be {MUSCLES} positive numbers, got {np.ravel(weights)}")
        r0 = float(reserve_optimal_torque)
        if not (np.isfinite(r0) and r0 > 0):
            raise OptimisationSettingsError(
                f"reserve optimal torque must be positive, got {reserve_optimal_torque}")
        self.model = model
        self.weights = w
        self.reserve_optimal_torque = r0
        self._data = model.data
        self._field = np.ascontiguousarray(model.inertial_field(), dtype=float)
        # the QP without reserves: B_a a = c - c0 (filled by the split kernel)
        self._rows = np.zeros((JOINTS, MUSCLES))
        self._bounds = np.zeros((2, MUSCLES + JOINTS))
        self._bounds[0, :MUSCLES], self._bounds[1, :MUSCLES] = 1.0, 0.0
        # the QP with reserves: [B_a | I] (a, r) = c - c0, r free
        self._reserve_rows = np.zeros((JOINTS, _N))
        self._reserve_rows[:, MUSCLES:] = np.eye(JOINTS)
        self._reserve_bounds = np.zeros((2, _N + JOINTS))
        self._reserve_bounds[0, :MUSCLES], self._reserve_bounds[1, :MUSCLES] = 1.0, 0.0
        self._reserve_bounds[0, MUSCLES:_N] = _INFINITY
        self._reserve_bounds[1, MUSCLES:_N] = -_INFINITY
        self._problems = {
            "muscles": (np.diag(w), np.zeros(MUSCLES),
                        np.r_[np.zeros(MUSCLES), np.full(JOINTS, _EQUALITY)].astype(np.int32)),
            "reserves": (np.diag(np.r_[w, np.full(JOINTS, 1.0 / r0**2)]), np.zeros(_N),
                         np.r_[np.zeros(_N), np.full(JOINTS, _EQUALITY)].astype(np.int32)),
        }
        self._active, self._passive = np.zeros(MUSCLES), np.zeros(MUSCLES)
        self._parts = np.zeros((2, JOINTS))
        self._no_reserve = np.zeros(JOINTS)
        self._qp: dict[str, daqp.Model] = {}

    # -- the workspaces ----------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the warm start: the next sample sets the QPs up from scratch."""
        self._qp.clear()

    def _solve_qp(self, which: str, rows, bounds) -> tuple[NDArray[np.float64], int, int]:
        """(x, iterations, exitflag) of QP ``which`` with these rows and bounds."""
        model = self._qp.get(which)
        if model is None:
            hessian, cost, sense = self._problems[which]
            model = daqp.Model()
            model.settings = {"primal_tol": PRIMAL_TOLERANCE}
            flag, _ = model.setup(hessian, cost, rows, bounds[0], bounds[1], sense)
        else:
            flag = model.update(A=rows, bupper=bounds[0], blower=bounds[1])
        if flag < 0:
            self._qp.pop(which, None)
            return np.zeros(0), 0, int(flag)
        x, _, flag, info = model.solve()
        if flag < 0 or not np.all(np.isfinite(x)):
            # a failed (or infeasible) working set is no warm start for the next sample
            self._qp.pop(which, None)
        else:
            self._qp[which] = model
        return x, int(info["iterations"]), int(flag)

    # -- one sample --------------------------------------------------------------------------
    def _split(self, q, qd, qdd, field) -> None:
        worst = _k.split(self._data, q, qd, qdd, field, self._rows, self._bounds,
                         self._active, self._passive, self._parts)
        if not np.isfinite(worst):
            raise DynamicsInputError("joint kinematics not finite")

    def _field_of(self, base_acceleration) -> NDArray[np.float64]:
        if base_acceleration is None:
            return self._field
        return np.ascontiguousarray(self.model.inertial_field(base_acceleration))

    def solve(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
              base_acceleration: ArrayLike | None = None) -> ActivationSolution:
        """The static optimisation at q [rad], q̇ [rad/s], q̈ [rad/s²] (each (7,)), with an
        optional world-frame cockpit acceleration [m/s²] (3,).

        Raises:
            DynamicsInputError: a value that is not finite, or a wrong shape.
        """
        out = [np.empty(MUSCLES), np.empty(MUSCLES), np.empty(JOINTS), np.empty(JOINTS)]
        info = self.solve_into(q, qd, qdd, *out, base_acceleration=base_acceleration)
        activation, force, reserve, muscle_torque = out
        return ActivationSolution(self.torque.copy(), self.passive_torque.copy(), activation,
                                  force, muscle_torque, reserve, *info)

    def solve_into(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                   activation: NDArray[np.float64], force: NDArray[np.float64],
                   reserve: NDArray[np.float64], muscle_torque: NDArray[np.float64],
                   base_acceleration: ArrayLike | None = None) -> SolveInfo:
        """:meth:`solve` writing a (25,), F (25,), r (7,) and c_0 + B_a a (7,) into the given
        arrays (the per-sample path of the stage: no allocation); c and c_0 are then
        :attr:`torque` and :attr:`passive_torque`."""
        q, qd, qdd = (_vector(v, name) for v, name in ((q, "q"), (qd, "qd"), (qdd, "qdd")))
        self._split(q, qd, qdd, self._field_of(base_acceleration))
        return self._solve_into(activation, force, reserve, muscle_torque)

    @property
    def torque(self) -> NDArray[np.float64]:
        """c = M q̈ + h + g [N m] (7,) of the last sample (a view, overwritten by the next)."""
        return self._parts[0]

    @property
    def passive_torque(self) -> NDArray[np.float64]:
        """c_0 [N m] (7,) of the last sample (a view, overwritten by the next)."""
        return self._parts[1]

    def _solve_into(self, activation, force, reserve, muscle_torque) -> SolveInfo:
        """Solve the QPs of the last split and write the solution."""
        x, iterations, flag = self._solve_qp("muscles", self._rows, self._bounds)
        status = SOLVED
        if flag >= 0 and np.all(np.isfinite(x)):
            a, r = x, self._no_reserve
        else:
            self._reserve_rows[:, :MUSCLES] = self._rows
            self._reserve_bounds[:, _N:] = self._bounds[:, MUSCLES:]
            x, more, flag = self._solve_qp("reserves", self._reserve_rows,
                                           self._reserve_bounds)
            iterations += more
            if flag >= 0 and np.all(np.isfinite(x)):
                a, r, status = x[:MUSCLES], x[MUSCLES:], RESERVES
            else:
                a, r = np.zeros(MUSCLES), self._bounds[0, MUSCLES:].copy()
                iterations, status = 0, RESERVE_FALLBACK
        residual, cost = _k.finish(self._rows, self._active, self._passive, self._parts,
                                   np.ascontiguousarray(a), np.ascontiguousarray(r),
                                   self.weights, self.reserve_optimal_torque, activation,
                                   force, reserve, muscle_torque)
        return SolveInfo(residual, cost, iterations, flag, status)

    # -- many samples ------------------------------------------------------------------------
    def solve_many(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike,
                   base_acceleration: ArrayLike | None = None) -> ActivationTrajectory:
        """:meth:`solve` for the rows of (N, 7) q, q̇, q̈, in order (one warm-started
        workspace); ``base_acceleration`` (3,) or (N, 3) [m/s²]."""
        q, qd, qdd = (_rows(v, name) for v, name in ((q, "q"), (qd, "qd"), (qdd, "qdd")))
        n = q.shape[0]
        if qd.shape[0] != n or qdd.shape[0] != n:
            raise DynamicsInputError(f"q, qd, qdd have {n}, {qd.shape[0]}, {qdd.shape[0]} rows")
        fields = self._fields(base_acceleration, n)
        out = ActivationTrajectory(
            torque=np.empty((n, JOINTS)), passive_torque=np.empty((n, JOINTS)),
            activation=np.empty((n, MUSCLES)), force=np.empty((n, MUSCLES)),
            muscle_torque=np.empty((n, JOINTS)), reserve=np.empty((n, JOINTS)),
            residual=np.empty(n), cost=np.empty(n), iterations=np.empty(n, dtype=np.int64),
            exitflag=np.empty(n, dtype=np.int64), status=np.empty(n, dtype=np.int64))
        for k in range(n):
            self._split(q[k], qd[k], qdd[k], fields[k])
            (out.residual[k], out.cost[k], out.iterations[k], out.exitflag[k],
             out.status[k]) = self._solve_into(out.activation[k], out.force[k],
                                               out.reserve[k], out.muscle_torque[k])
            out.torque[k], out.passive_torque[k] = self._parts
        return out

    def _fields(self, base_acceleration, n: int) -> NDArray[np.float64]:
        if base_acceleration is None:
            return np.broadcast_to(self._field, (n, 3))
        a = np.asarray(base_acceleration, dtype=float)
        if a.shape not in ((3,), (n, 3)):
            raise DynamicsInputError(f"base_acceleration must have shape (3,) or ({n}, 3), "
                                     f"got {a.shape}")
        a = np.broadcast_to(a, (n, 3))
        return np.array([self.model.inertial_field(row) for row in a])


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
