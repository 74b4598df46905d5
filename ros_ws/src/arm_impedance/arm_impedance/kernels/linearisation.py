r"""Frozen-dynamics linearisation of the arm at one instant (thesis 4.1, eqs. 4.1-4.10), compiled.

**Joints.** The muscles' torque is :math:`\tau_m = -L^T F` with :math:`L = \partial l/\partial q`
(25, 7) and :math:`F = F(l, \dot l, a)` the muscle law (thesis eqs. 2.15-2.18). Freezing the
activation a and the moment arms L (thesis eq. 4.4a: only the muscle forces are perturbed) and
perturbing q and :math:`\dot q`, :math:`\delta l = L\,\delta q`, :math:`\delta\dot l = L\,\delta
\dot q`, so the restoring joint stiffness and damping of the muscles are

.. math::

    K_\theta = -\frac{\partial \tau_m}{\partial q}\Big|_{L, a} = L^T \mathrm{diag}
        \left(\frac{\partial F}{\partial l}\right) L, \qquad
    R_\theta = -\frac{\partial \tau_m}{\partial \dot q}\Big|_{L, a} = L^T \mathrm{diag}
        \left(\frac{\partial F}{\partial \dot l}\right) L

[N m/rad], [N m s/rad] (eq. 4.8 for R; the thesis prints f/δq where it means f/δq̇). The
minus of :math:`\tau_m` and the minus of "restoring" cancel: both are positive semi-definite
wherever the muscles' force-length and force-velocity slopes are non-negative.

*Eq. 4.3's* :math:`\partial \dot l/\partial q` *term is dropped*: with :math:`\dot l = L(q)\dot q`
it adds :math:`L^T \mathrm{diag}(\partial F/\partial \dot l)\,\partial(L\dot q)/\partial q` to the
stiffness, a term that is not symmetric and vanishes at rest; the frozen-dynamics linearisation
(the thesis' quasi-static assumption, "a true equilibrium condition has to be reached") holds
:math:`\dot q` and the moment arms fixed, so it is not part of :math:`K_\theta`.

**Reported apart, never inside** :math:`K_\theta`: the geometric term of the moment arms,
:math:`G = \sum_i F_i\,\partial^2 l_i/\partial q^2` (the stiffness of the forces F held fixed while
the paths turn: :math:`-\partial \tau_m/\partial q|_F = G`), and gravity's stiffness
:math:`K_g = \partial g/\partial q` with :math:`g = -\sum_b m_b J_{v,b}^T f` the inertial-field
torque of :mod:`arm_model.kernels.dynamics`, analytic:

.. math::

    (K_g)_{ij} = -\sum_b m_b\, f \cdot \frac{\partial^2 p_b}{\partial q_i \partial q_j}

(:math:`p_b` the bodies' centres of mass; symmetric). The full static restoring stiffness of
the frozen arm would be :math:`K_\theta + G + K_g` (g enters the equations of motion as
:math:`M\ddot q + h + g = \tau_m`).

**Hand.** With the 6x7 hand Jacobian J ([v; ω] of the grip point, rank 6), the hand's stiffness
and damping are those of the joints seen through the hand constraint, eqs. 4.5-4.7 as the
bordered (KKT) system

.. math::

    \begin{bmatrix} K_\theta & J^T \\ J & 0 \end{bmatrix}
    \begin{bmatrix} T \\ Y \end{bmatrix} = \begin{bmatrix} 0 \\ I_6 \end{bmatrix}
    \;\Rightarrow\; Y = -(J K_\theta^{-1} J^T)^{-1} = -K,

so :math:`K = -Y` (with :math:`+K_\theta` in the top-left corner the multipliers give -K; the
thesis writes :math:`-K_\theta` there and reads +K). T (7, 6) is the joint motion per unit hand
displacement. The same system with :math:`R_\theta` gives R, and with the mass matrix M the
hand's operational-space inertia :math:`\Lambda = (J M^{-1} J^T)^{-1}` (the thesis' footnote eqs.
4.9-4.10). The bordered form needs the joint matrix invertible only on J's null space, not
everywhere, and avoids inverting it. Solved with the small LU of :mod:`arm_model.kernels.linalg`
plus one step of iterative refinement (no LAPACK inside the kernels).

**Point and frame.** The 6x6 matrices relate the grip point's small displacement twist
[δp; δφ] [m; rad] to the wrench [f; m] [N; N m] at that same point, both in the world (cockpit,
REP 103) frame, rows and columns ordered [x y z θx θy θz]. :func:`transport` moves them to
another point. For the left arm the kernels run in the internal mirrored right-arm world and
:func:`many` turns the results back with Σ = diag(1, -1, 1, -1, 1, -1) (passed as ``sign``).

**Lever.** With g (6,) the hand twist per unit lever rotation [m/rad; rad/rad] (world frame),
the lever sees k = gᵀKg [N m/rad], r = gᵀRg [N m s/rad], m = gᵀΛg [kg m²], natural frequency
sqrt(k/m) [rad/s] and damping ratio r / (2 sqrt(k m)).
"""

from __future__ import annotations

import numpy as np

from arm_model.kernels.dynamics import MOVING_BODIES, mass_matrix
from arm_model.kernels.kinematics import (
    body_point,
    forward,
    grip_point,
    hand_jacobian,
    projected_point_hessian_add,
)
from arm_model.kernels.linalg import lu_factor, lu_solve
from arm_model.kernels.muscle_law import evaluate
from arm_model.kernels.muscles import muscle_jacobian, weighted_hessian

from .jit import kernel

#: Joints, muscles and twist components of the model.
JOINTS, MUSCLES, TWIST = 7, 25, 6
#: Layout of a lever row (:func:`lever_model`): k [N m/rad], r [N m s/rad], m [kg m^2],
#: natural frequency [rad/s], damping ratio [-].
LEVER_STIFFNESS, LEVER_DAMPING, LEVER_INERTIA, LEVER_FREQUENCY, LEVER_RATIO = 0, 1, 2, 3, 4
LEVER_SIZE = 5


@kernel.inlined
def _congruence_diag(jac, d, out):
    """out = jac^T diag(d) jac (n, n) for jac (m, n), d (m,): a loop, not numba's BLAS ``@``."""
    m, n = jac.shape
    for i in range(n):
        for j in range(i + 1):
            s = 0.0
            for k in range(m):
                s += jac[k, i] * d[k] * jac[k, j]
            out[i, j] = s
            out[j, i] = s


@kernel
def gravity_stiffness(arm, frames, field):
    r"""dg/dq [N m/rad] (7, 7) of the field torque g = -sum_b m_b J_{v,b}^T f, for the field f
    [m/s^2] (3,) in the frame of ``frames``: -sum_b m_b f . d2p_b/dq2 (see module docstring)."""
    out = np.zeros((JOINTS, JOINTS))
    scratch = np.empty((3, JOINTS))
    for k in range(MOVING_BODIES.shape[0]):
        body = MOVING_BODIES[k]
        com = body_point(frames, body, arm.com[k])
        projected_point_hessian_add(frames, body, com, field, -arm.mass[k], scratch, out)
    return out


@kernel
def bordered(joint_matrix, jac):
    r"""Solve [[A, Jᵀ], [J, 0]] [T; Y] = [0; I] for A (n, n) and J (m, n); return (-Y, T):
    :math:`(J A^{-1} J^T)^{-1}` (m, m) and the joint motion per unit task motion T (n, m).

    One LU of the (n + m) bordered matrix, m right-hand sides, one refinement step each (the
    joint blocks are N m/rad against J's metres: refinement brings the residual to rounding).
    A singular system (a pivot below 1e-14 of the largest entry) gives nan, which the caller
    checks."""
    n, m = jac.shape[1], jac.shape[0]
    size = n + m
    kkt = np.zeros((size, size))
    for i in range(n):
        for j in range(n):
            kkt[i, j] = joint_matrix[i, j]
    for r in range(m):
        for j in range(n):
            kkt[n + r, j] = jac[r, j]
            kkt[j, n + r] = jac[r, j]
    lu, piv = lu_factor(kkt)
    minus_y = np.empty((m, m))
    t = np.empty((n, m))
    # A pivot at rounding level of the matrix' scale means a singular system (a joint matrix
    # that vanishes on J's null space, e.g. R_θ without activation): nan, not a huge number.
    scale = 0.0
    for i in range(size):
        for j in range(size):
            scale = max(scale, abs(kkt[i, j]))
    for i in range(size):
        if not abs(lu[i, i]) > 1e-14 * scale:
            minus_y[:, :] = np.nan
            t[:, :] = np.nan
            return minus_y, t
    b = np.empty(size)
    residual = np.empty(size)
    for c in range(m):
        b[:] = 0.0
        b[n + c] = 1.0
        x = lu_solve(lu, piv, b)
        for i in range(size):
            s = b[i]
            for j in range(size):
                s -= kkt[i, j] * x[j]
            residual[i] = s
        x += lu_solve(lu, piv, residual)
        for i in range(n):
            t[i, c] = x[i]
        for r in range(m):
            minus_y[r, c] = -x[n + r]
    return minus_y, t


@kernel
def transport(matrix, offset):
    r"""A 6x6 stiffness or damping at point A, expressed at B = A + ``offset`` r [m] (3,).

    A small twist at A, [δp_A; δφ], is [δp_A + δφ × r; δφ] at B: :math:`t_B = X t_A`,
    :math:`X = [[I, -[r]_\times], [0, I]]`; wrenches go with :math:`X^{-T}` (power is invariant),
    so :math:`K_B = X^{-T} K_A X^{-1}`, :math:`X^{-1} = [[I, [r]_\times], [0, I]]`. (Exact for the
    frozen matrices here; a preloaded stiffness would add the wrench's own geometric term.)"""
    xinv = np.zeros((TWIST, TWIST))
    for i in range(TWIST):
        xinv[i, i] = 1.0
    rx, ry, rz = offset[0], offset[1], offset[2]
    # [r]x in the top-right block
    xinv[0, 4], xinv[0, 5] = -rz, ry
    xinv[1, 3], xinv[1, 5] = rz, -rx
    xinv[2, 3], xinv[2, 4] = -ry, rx
    tmp = np.zeros((TWIST, TWIST))
    for i in range(TWIST):
        for j in range(TWIST):
            s = 0.0
            for k in range(TWIST):
                s += matrix[i, k] * xinv[k, j]
            tmp[i, j] = s
    out = np.zeros((TWIST, TWIST))
    for i in range(TWIST):
        for j in range(TWIST):
            s = 0.0
            for k in range(TWIST):
                s += xinv[k, i] * tmp[k, j]
            out[i, j] = s
    return out


@kernel.inlined
def _quadratic(matrix, g):
    """gᵀ A g for A (n, n), g (n,)."""
    s = 0.0
    for i in range(g.shape[0]):
        for j in range(g.shape[0]):
            s += g[i] * matrix[i, j] * g[j]
    return s


@kernel
def lever_model(stiffness, damping, inertia, twist, out):
    """out (5,) = the lever's second-order model along the hand twist g (6,) per unit lever
    rotation: k, r, m (quadratic forms of the 6x6 matrices), sqrt(k/m) [rad/s] and
    r / (2 sqrt(k m)); the last two are nan where k or m is not positive (no oscillator)."""
    k = _quadratic(stiffness, twist)
    r = _quadratic(damping, twist)
    m = _quadratic(inertia, twist)
    out[LEVER_STIFFNESS], out[LEVER_DAMPING], out[LEVER_INERTIA] = k, r, m
    if k > 0.0 and m > 0.0:
        out[LEVER_FREQUENCY] = np.sqrt(k / m)
        out[LEVER_RATIO] = r / (2.0 * np.sqrt(k * m))
    else:
        out[LEVER_FREQUENCY] = np.nan
        out[LEVER_RATIO] = np.nan


@kernel.inlined
def _mirror_into(matrix, sign, out):
    """out = diag(sign) A diag(sign) (6, 6): internal (mirrored) frame -> world."""
    for i in range(TWIST):
        for j in range(TWIST):
            out[i, j] = sign[i] * sign[j] * matrix[i, j]


@kernel
def many(arm, q, qd, activation, field, sign, twist):
    """The linearisation of N frozen instants, one compiled loop.

    Args:
        arm: ArmData (internal right-arm world).
        q, qd: Joint angles [rad] and rates [rad/s], (N, 7).
        activation: Muscle activations (N, 25).
        field: Inertial field g - a_base [m/s^2] in the internal frame, (N, 3).
        sign: Σ's diagonal (6,) (all ones for the right arm): internal -> world.
        twist: Hand twist per unit lever rotation, world frame [m/rad; rad/rad], (N, 6)
            (zeros if there is no lever: the lever row is then zero and nan).

    Returns:
        (lengths [m], velocities [m/s], forces [N], dF/dl [N/m], dF/dl̇ [N s/m]) each (N, 25);
        L (N, 25, 7) [m/rad]; K_θ, R_θ, G, K_g [N m/rad or N m s/rad] and M [kg m^2], each
        (N, 7, 7); J world (N, 6, 7); grip point world [m] (N, 3); K, R, Λ world (N, 6, 6);
        the lever rows (N, 5) (:data:`LEVER_SIZE` layout).
    """
    n = q.shape[0]
    lengths, velocities = np.empty((n, MUSCLES)), np.empty((n, MUSCLES))
    forces, dfdl, dfdv = np.empty((n, MUSCLES)), np.empty((n, MUSCLES)), np.empty((n, MUSCLES))
    length_jac = np.empty((n, MUSCLES, JOINTS))
    k_theta, r_theta = np.empty((n, JOINTS, JOINTS)), np.empty((n, JOINTS, JOINTS))
    geometric, gravity = np.empty((n, JOINTS, JOINTS)), np.empty((n, JOINTS, JOINTS))
    mass = np.empty((n, JOINTS, JOINTS))
    hand_jac = np.empty((n, TWIST, JOINTS))
    grip = np.empty((n, 3))
    stiffness, damping = np.empty((n, TWIST, TWIST)), np.empty((n, TWIST, TWIST))
    inertia = np.empty((n, TWIST, TWIST))
    lever = np.empty((n, LEVER_SIZE))
    for s in range(n):
        frames = forward(arm, q[s])
        # The weighted Hessian's weights are the forces, which need l and l̇ first: one plain
        # pass for l and L (the points are cheap), one weighted pass for G below.
        lengths_s, jac_s = muscle_jacobian(arm, frames)
        for i in range(MUSCLES):
            v = 0.0
            for j in range(JOINTS):
                v += jac_s[i, j] * qd[s, j]
            velocities[s, i] = v
        f, _, _, dl, dv = evaluate(lengths_s, velocities[s], activation[s],
                                   arm.optimal_length, arm.peak_force)
        lengths[s], length_jac[s], forces[s], dfdl[s], dfdv[s] = lengths_s, jac_s, f, dl, dv
        _congruence_diag(jac_s, dl, k_theta[s])
        _congruence_diag(jac_s, dv, r_theta[s])
        geometric[s] = weighted_hessian(arm, frames, f)[2]
        gravity[s] = gravity_stiffness(arm, frames, field[s])
        mass[s] = mass_matrix(arm, frames)
        jac_int = hand_jacobian(arm, frames)
        p = grip_point(arm, frames)
        for r in range(TWIST):
            for j in range(JOINTS):
                hand_jac[s, r, j] = sign[r] * jac_int[r, j]
        for r in range(3):
            grip[s, r] = sign[r] * p[r]
        _mirror_into(bordered(k_theta[s], jac_int)[0], sign, stiffness[s])
        _mirror_into(bordered(r_theta[s], jac_int)[0], sign, damping[s])
        _mirror_into(bordered(mass[s], jac_int)[0], sign, inertia[s])
        lever_model(stiffness[s], damping[s], inertia[s], twist[s], lever[s])
    return (lengths, velocities, forces, dfdl, dfdv, length_jac, k_theta, r_theta, geometric,
            gravity, mass, hand_jac, grip, stiffness, damping, inertia, lever)
