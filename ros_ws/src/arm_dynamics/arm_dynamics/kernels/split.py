r"""One sample of the static optimisation, compiled whole: torque split, QPs, solution.

The muscles' joint torque is :math:`c_m = -L^T F` with :math:`L = \partial l/\partial q`
(25, 7) and :math:`F = F_0 (f_1 f_2 a + f_3)` (thesis eqs. 3.53-3.56), i.e.

.. math::

    c_m = c_0(q, \dot q) + B_a(q, \dot q)\,a, \qquad
    c_0 = -L^T F_0 f_3, \qquad B_a = -L^T \mathrm{diag}(F_0 f_1 f_2),

and the torque the muscles must produce is the inverse dynamics
:math:`c = M \ddot q + h + g` (gravity, or the inertial field with a base acceleration).

:func:`sample` then solves, with daqp (:mod:`.daqp_c`), the QP of the muscles
(min ½ aᵀWa, B_a a = c − c0, 0 ≤ a ≤ 1) and, only if that one is infeasible, the QP with the
reserves r (min ½ aᵀWa + ½ Σ (r/r0)², B_a a + r = c − c0), and writes the solution;
:func:`many` runs it over N samples in one call. See :mod:`arm_dynamics.optimisation` for the
formulation and its reasons. Units: torques [N m], forces [N], activations dimensionless.

Layout of a sample's output row ``out`` (:data:`OUT_SIZE`): activation (25), force (25),
reserve (7), muscle torque c0 + B_a a (7), torque c (7), passive torque c0 (7); of its ``info``
row: residual [N m], cost, iterations, daqp exit flag, status.
"""

from __future__ import annotations

import numpy as np

from arm_model.kernels.dynamics import inverse_dynamics
from arm_model.kernels.kinematics import forward
from arm_model.kernels.muscle_law import evaluate
from arm_model.kernels.muscles import muscle_jacobian

from . import daqp_c
from .jit import kernel

#: Number of muscles and joints of the model (the QPs' layout depends on them).
MUSCLES = 25
JOINTS = 7
#: The two QPs: the muscles' (25 variables, 25 bounds + 7 equality rows) and the one with
#: reserves (32 variables, 32 bounds + 7 rows).
M_N, M_M = MUSCLES, MUSCLES + JOINTS
R_N, R_M = MUSCLES + JOINTS, MUSCLES + 2 * JOINTS
#: Offsets in an output row.
ACTIVATION, FORCE, RESERVE = 0, MUSCLES, 2 * MUSCLES
MUSCLE_TORQUE, TORQUE, PASSIVE_TORQUE = 2 * MUSCLES + JOINTS, 2 * MUSCLES + 2 * JOINTS, \
    2 * MUSCLES + 3 * JOINTS
OUT_SIZE = 2 * MUSCLES + 4 * JOINTS
INFO_SIZE = 5
#: Status of a sample (the ``info`` row's last field).
SOLVED, RESERVES, RESERVE_FALLBACK, BAD_INPUT = 0, 1, 2, -1


@kernel.inlined
def _split(arm, q, qd, qdd, field, fm, out, active, passive):
    """Inverse dynamics and the muscle split, written into the muscles' QP (rows B_a, the
    equality bounds c - c0) and into ``out`` (c, c0); F0 f1 f2 and F0 f3 into ``active`` and
    ``passive`` (25,) [N]."""
    _, _, a, bu, bl, _, _, _ = daqp_c.offsets(M_N, M_M)
    frames = forward(arm, q)
    tau, _, _, _ = inverse_dynamics(arm, frames, qd, qdd, field)
    lengths, jac = muscle_jacobian(arm, frames)
    velocity = np.zeros(MUSCLES)
    for i in range(MUSCLES):
        for j in range(JOINTS):
            velocity[i] += jac[i, j] * qd[j]
    _, act, pas, _, _ = evaluate(lengths, velocity, np.zeros(MUSCLES), arm.optimal_length,
                                 arm.peak_force)
    for i in range(MUSCLES):
        active[i] = act[i]
        passive[i] = pas[i]
    for j in range(JOINTS):
        c0 = 0.0
        for i in range(MUSCLES):
            fm[a + j * MUSCLES + i] = -jac[i, j] * act[i]
            c0 -= jac[i, j] * pas[i]
        out[TORQUE + j] = tau[j]
        out[PASSIVE_TORQUE + j] = c0
        fm[bu + MUSCLES + j] = tau[j] - c0
        fm[bl + MUSCLES + j] = tau[j] - c0


@kernel.inlined
def _finish(fm, asrc, a_off, rsrc, r_off, weights, r0, active, passive, out):
    """Write the solution into ``out``: activations ``asrc[a_off:a_off + 25]`` (clipped to
    [0, 1]; all 0 if ``a_off`` < 0), reserves ``rsrc[r_off:r_off + 7]`` (0 if ``r_off`` < 0),
    forces, muscle torques c0 + B_a a (rows from the muscles' QP ``fm``); returns
    (the torque residual max |c - c0 - B_a a - r| [N m], the cost)."""
    _, _, a, _, _, _, _, _ = daqp_c.offsets(M_N, M_M)
    cost = 0.0
    for i in range(MUSCLES):
        # the solver holds its bounds to rounding (a few 1e-15): published activations are in
        # [0, 1] exactly, and the residual below is that of the published values
        ai = min(max(asrc[a_off + i], 0.0), 1.0) if a_off >= 0 else 0.0
        out[ACTIVATION + i] = ai
        out[FORCE + i] = active[i] * ai + passive[i]
        cost += 0.5 * weights[i] * ai * ai
    residual = 0.0
    for j in range(JOINTS):
        torque = out[PASSIVE_TORQUE + j]
        for i in range(MUSCLES):
            torque += fm[a + j * MUSCLES + i] * out[ACTIVATION + i]
        out[MUSCLE_TORQUE + j] = torque
        r = rsrc[r_off + j] if r_off >= 0 else 0.0
        out[RESERVE + j] = r
        cost += 0.5 * (r / r0) ** 2
        residual = max(residual, abs(out[TORQUE + j] - torque - r))
    return residual, cost


@kernel.inlined
def _sample(arm, q, qd, qdd, field, fm, im, lm, fr, ir, lr, weights, r0, out, info):
    for j in range(JOINTS):
        if not (np.isfinite(q[j]) and np.isfinite(qd[j]) and np.isfinite(qdd[j])):
            info[4] = BAD_INPUT
            return
    active, passive = np.empty(MUSCLES), np.empty(MUSCLES)
    _split(arm, q, qd, qdd, field, fm, out, active, passive)
    _, _, ma, mbu, mbl, mx, _, _ = daqp_c.offsets(M_N, M_M)
    flag, iterations = daqp_c.solve(fm, im, lm, M_N, M_M)
    if flag > 0:
        status = SOLVED
        residual, cost = _finish(fm, fm, mx, fm, -1, weights, r0, active, passive, out)
    else:
        # the muscles cannot: the QP with the reserves, rows [B_a | I], bounds c - c0
        _, _, ra, rbu, rbl, rx, _, _ = daqp_c.offsets(R_N, R_M)
        for j in range(JOINTS):
            for i in range(MUSCLES):
                fr[ra + j * R_N + i] = fm[ma + j * M_N + i]
            fr[rbu + R_N + j] = fm[mbu + M_N + j]
            fr[rbl + R_N + j] = fm[mbl + M_N + j]
        flag, more = daqp_c.solve(fr, ir, lr, R_N, R_M)
        iterations += more
        if flag > 0:
            status = RESERVES
            residual, cost = _finish(fm, fr, rx, fr, rx + MUSCLES, weights, r0, active,
                                     passive, out)
        else:
            # the reserve solution: a = 0, every torque beyond the passive one from reserves
            status = RESERVE_FALLBACK
            iterations = 0
            for j in range(JOINTS):
                fr[rx + MUSCLES + j] = out[TORQUE + j] - out[PASSIVE_TORQUE + j]
            residual, cost = _finish(fm, fr, -1, fr, rx + MUSCLES, weights, r0, active,
                                     passive, out)
    info[0] = residual
    info[1] = cost
    info[2] = iterations
    info[3] = flag
    info[4] = status


@kernel
def sample(arm, q, qd, qdd, field, fm, im, lm, fr, ir, lr, weights, r0, out, info):
    """The static optimisation of one sample.

    Args:
        arm: The placed arm (:class:`arm_model.kernels.ArmData`).
        q, qd, qdd: Joint angles [rad], rates [rad/s], accelerations [rad/s^2], each (7,).
        field: Inertial field g - a_base [m/s^2] in the arm's internal frame (3,).
        fm, im, lm: The muscles' QP (:func:`arm_dynamics.kernels.daqp_c.new_qp`: Hessian
            diag(W), bounds [0, 1]); its working set is the warm start and is updated.
        fr, ir, lr: The reserve QP (Hessian diag(W, 1/r0^2), bounds [0, 1] and free).
        weights: W (25,); r0: the reserves' optimal torque [N m].
        out: Out: the sample's output row (:data:`OUT_SIZE`, module docstring).
        info: Out: residual, cost, iterations, exit flag, status (:data:`SOLVED`,
            :data:`RESERVES`, :data:`RESERVE_FALLBACK`; :data:`BAD_INPUT` for a value that is
            not finite, with nothing else written).
    """
    _sample(arm, q, qd, qdd, field, fm, im, lm, fr, ir, lr, weights, r0, out, info)


@kernel
def many(arm, q, qd, qdd, fields, fm, im, lm, fr, ir, lr, weights, r0, out, info):
    """:func:`sample` for the rows of q, qd, qdd (N, 7) and fields (N, 3), in order (each
    sample warm-starts the next); ``out`` (N, OUT_SIZE), ``info`` (N, INFO_SIZE). Stops after
    a sample with BAD_INPUT; returns the number of samples done."""
    for k in range(q.shape[0]):
        _sample(arm, q[k], qd[k], qdd[k], fields[k], fm, im, lm, fr, ir, lr, weights, r0,
                out[k], info[k])
        if info[k, 4] == BAD_INPUT:
            return k
    return q.shape[0]


@kernel
def qp_only(rows, bounds, fm, im, lm):
    """The muscles' QP alone on prepared data, sample after sample (the benchmark's): B_a rows
    (N, 7, 25) and c - c0 (N, 7); returns the total iterations."""
    _, _, a, bu, bl, _, _, _ = daqp_c.offsets(M_N, M_M)
    total = 0
    for k in range(rows.shape[0]):
        for j in range(JOINTS):
            for i in range(MUSCLES):
                fm[a + j * MUSCLES + i] = rows[k, j, i]
            fm[bu + MUSCLES + j] = bounds[k, j]
            fm[bl + MUSCLES + j] = bounds[k, j]
        _, iterations = daqp_c.solve(fm, im, lm, M_N, M_M)
        total += iterations
    return total
