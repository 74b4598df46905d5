"""The redundant IK's weights and settings (thesis 3.2, eqs. 3.14, 3.22, 3.27).

The three levels (position by Newton on the KKT system, then velocity and acceleration) are
compiled in :mod:`arm_ik.kernels.solver`, whose docstring states the maths; the tests check
them against the plain-numpy oracle (``tests/oracle``), which also runs the thesis' planar
3-link robot (section 3.3, Table 7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from arm_model.kernels.linalg import solve_kkt as _solve_kkt

from .kernels.solver import IKSettings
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

    def settings(self, springs: ErgonomicSprings, passive_muscles: bool = True,
                 passive_weight: float = 1.0, exact_hessian: bool = True,
                 max_grip_step: float = 0.02, reach: float = np.inf) -> IKSettings:
        """The kernels' settings: these weights with the springs and the tracker's limits."""
        r = self.velocity_weights
        return IKSettings(
            float(self.w_q), float(self.w_qd), float(self.w_qdd),
            np.ascontiguousarray(np.full(7, 0.01) if r is None else r, dtype=np.float64),
            float(self.tolerance), float(self.step_tolerance), int(self.max_iterations),
            float(self.max_step), bool(passive_muscles), float(passive_weight),
            bool(exact_hessian), springs.data, float(max_grip_step), float(reach))


def solve_kkt(hessian: NDArray, jacobian: NDArray, linear: NDArray, rhs: NDArray
              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    r"""Solve :math:`\begin{bmatrix} H & J^T \\ J & 0\end{bmatrix} [x; \lambda] = [g; b]`, i.e.
    :math:`\min \tfrac12 x^T H x - g^T x` s.t. :math:`J x = b` (the compiled
    :func:`arm_model.kernels.linalg.solve_kkt`, one refinement step). Shapes: H (n, n),
    J (m, n), g (n,), b (m,); returns x (n,), lambda (m,)."""
    f = lambda v: np.ascontiguousarray(v, dtype=np.float64)  # noqa: E731
    return _solve_kkt(f(hessian), f(jacobian), f(linear), f(rhs))
