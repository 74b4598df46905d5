r"""One sample's torque split and the static-optimisation QP data, compiled.

The muscles' joint torque is :math:`c_m = -L^T F` with :math:`L = \partial l/\partial q`
(25, 7) and :math:`F = F_0 (f_1 f_2 a + f_3)` (thesis eqs. 3.53-3.56), i.e.

.. math::

    c_m = c_0(q, \dot q) + B_a(q, \dot q)\,a, \qquad
    c_0 = -L^T F_0 f_3, \qquad B_a = -L^T \mathrm{diag}(F_0 f_1 f_2),

and the torque the muscles must produce is the inverse dynamics
:math:`c = M \ddot q + h + g` (gravity, or the inertial field with a base acceleration).

The QP (solved by daqp; see :mod:`arm_dynamics.optimisation`) has the 25 activations in
[0, 1] as variables and the 7 equality rows :math:`B_a a = c - c_0`; :func:`split` writes
:math:`B_a` and those bounds in daqp's layout. Units: torques [N m], forces [N], activations
dimensionless.
"""

from __future__ import annotations

import numpy as np

from arm_model.kernels.dynamics import inverse_dynamics
from arm_model.kernels.kinematics import forward
from arm_model.kernels.muscle_law import evaluate
from arm_model.kernels.muscles import muscle_jacobian

from .jit import kernel

#: Number of muscles and joints of the model (the QP's layout depends on them).
MUSCLES = 25
JOINTS = 7


@kernel
def split(arm, q, qd, qdd, field, rows, bounds, active, passive, parts):
    r"""The torque split of one sample, written into the QP's data.

    Args:
        arm: The placed arm (:class:`arm_model.kernels.ArmData`).
        q, qd, qdd: Joint angles [rad], rates [rad/s], accelerations [rad/s^2], each (7,).
        field: Inertial field g - a_base [m/s^2] in the arm's internal frame (3,).
        rows: Out: B_a [N m] (7, 25).
        bounds: Out: upper and lower bounds of the QP (2, 32); columns 25-31, the equality
            rows, are set to c - c_0 [N m]; the simple bounds (columns 0-24) are the caller's.
        active: Out: F_0 f_1 f_2, the force at full activation minus the passive force [N]
            (25,).
        passive: Out: F_0 f_3 [N] (25,).
        parts: Out: rows ``c`` (the inverse dynamics [N m]) and ``c_0`` (the passive muscle
            torque [N m]), (2, 7).

    Returns:
        The largest |value| of the inputs, NaN if any is not finite (the caller's check).
    """
    worst = 0.0
    for j in range(JOINTS):
        for value in (q[j], qd[j], qdd[j]):
            if not np.isfinite(value):  # (max() would skip a NaN)
                return np.nan
            worst = max(worst, abs(value))
    frames = forward(arm, q)
    tau, _, _, _ = inverse_dynamics(arm, frames, qd, qdd, field)
    lengths, jac = muscle_jacobian(arm, frames)
    velocity = np.zeros(MUSCLES)
    for i in range(MUSCLES):
        for j in range(JOINTS):
            velocity[i] += jac[i, j] * qd[j]
    _, act, pas, _, _ = evaluate(lengths, velocity, np.zeros(MUSCLES), arm.optimal_length,
                                 arm.peak_force)
    for j in range(JOINTS):
        c0 = 0.0
        for i in range(MUSCLES):
            rows[j, i] = -jac[i, j] * act[i]
            c0 -= jac[i, j] * pas[i]
        parts[0, j] = tau[j]
        parts[1, j] = c0
        bounds[0, MUSCLES + j] = tau[j] - c0
        bounds[1, MUSCLES + j] = tau[j] - c0
    for i in range(MUSCLES):
        active[i] = act[i]
        passive[i] = pas[i]
    return worst


@kernel
def finish(rows, active, passive, parts, a, r, weights, r0, activation, force, reserve,
           muscle_torque):
    r"""Forces, torques, cost and torque residual of a solution: activations ``a`` (25,) and
    reserve torques ``r`` [N m] (7,), with the weights W (25,) and the reserves' r0 [N m].

    Writes the activations (25,), forces :math:`F = F_0 f_1 f_2 a + F_0 f_3` [N] (25,), the
    reserve torques [N m] (7,) and the muscle torques :math:`c_0 + B_a a` [N m] (7,).

    Returns:
        (the torque residual :math:`\max_j |c_j - (c_{m,j} + r_j)|` [N m], the cost
        :math:`\tfrac12 a^T W a + \tfrac12 \sum_j (r_j/r_0)^2`).
    """
    cost = 0.0
    for i in range(MUSCLES):
        # the solver holds its bounds to rounding (a few 1e-15): published activations are in
        # [0, 1] exactly, and the residual below is that of the published values
        ai = min(max(a[i], 0.0), 1.0)
        activation[i] = ai
        force[i] = active[i] * ai + passive[i]
        cost += 0.5 * weights[i] * ai * ai
    residual = 0.0
    for j in range(JOINTS):
        torque = parts[1, j]
        for i in range(MUSCLES):
            torque += rows[j, i] * activation[i]
        muscle_torque[j] = torque
        reserve[j] = r[j]
        cost += 0.5 * (r[j] / r0) ** 2
        residual = max(residual, abs(parts[0, j] - torque - r[j]))
    return residual, cost
