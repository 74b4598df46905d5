r"""Muscle paths (straight lines origin-insertion), compiled: points, lengths, the length
Jacobian and the length Hessians or their weighted sum.

With :math:`d = P_2 - P_1`, :math:`l = |d|`, :math:`e = d/l`, :math:`D = \partial d/\partial q`
(3, 7): :math:`\partial l/\partial q = e^T D` and

.. math::

    \frac{\partial^2 l}{\partial q^2} = \frac{D^T (I - e e^T) D}{l}
        + \sum_k e_k \frac{\partial^2 d_k}{\partial q^2}.

Units: lengths [m], Jacobian [m/rad], Hessians [m/rad^2]; points in the internal world frame.
"""

from __future__ import annotations

import numpy as np

from .jit import kernel
from .kinematics import _add_projected_curvature, body_point_into, point_jacobian_add
from .muscle_law import df3, f3


@kernel
def muscle_points(arm, frames):
    """Origins (25, 3) and insertions (25, 3) [m] of every muscle."""
    n = arm.optimal_length.shape[0]
    p1, p2 = np.empty((n, 3)), np.empty((n, 3))
    for i in range(n):
        body_point_into(frames, arm.origin_body[i], arm.origin_point[i], p1[i])
        body_point_into(frames, arm.insertion_body[i], arm.insertion_point[i], p2[i])
    return p1, p2


@kernel
def muscle_lengths(arm, frames):
    """Musculotendon lengths l [m] (25,)."""
    p1, p2 = muscle_points(arm, frames)
    n = p1.shape[0]
    out = np.empty(n)
    for i in range(n):
        dx, dy, dz = p2[i, 0] - p1[i, 0], p2[i, 1] - p1[i, 1], p2[i, 2] - p1[i, 2]
        out[i] = np.sqrt(dx * dx + dy * dy + dz * dz)
    return out


@kernel.inlined
def _path(axes, anchors, origin_body, insertion_body, p1, p2, e, dd):
    """Length l [m] of the muscle from ``p1`` (on ``origin_body``) to ``p2``; writes its unit
    direction into ``e`` (3,) and D = dd/dq into ``dd`` (3, 7). (Arrays, not the ArmData and
    Frames tuples: passing a tuple costs a reference-count update per member, per call.)"""
    dx, dy, dz = p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]
    length = np.sqrt(dx * dx + dy * dy + dz * dz)
    e[0], e[1], e[2] = dx / length, dy / length, dz / length
    dd[:, :] = 0.0
    point_jacobian_add(axes, anchors, insertion_body, p2, 1.0, dd)
    point_jacobian_add(axes, anchors, origin_body, p1, -1.0, dd)
    return length


@kernel.inlined
def _project(e, dd, out):
    """out = e^T D (7,) for e (3,), D (3, 7)."""
    for j in range(7):
        out[j] = e[0] * dd[0, j] + e[1] * dd[1, j] + e[2] * dd[2, j]


@kernel
def muscle_jacobian(arm, frames):
    """Lengths l [m] (25,) and the length Jacobian L = dl/dq [m/rad] (25, 7)."""
    p1, p2 = muscle_points(arm, frames)
    n = p1.shape[0]
    lengths, jac, dd, e = np.empty(n), np.empty((n, 7)), np.empty((3, 7)), np.empty(3)
    axes, anchors = frames.axes, frames.anchors
    for i in range(n):
        lengths[i] = _path(axes, anchors, arm.origin_body[i], arm.insertion_body[i],
                           p1[i], p2[i], e, dd)
        _project(e, dd, jac[i])
    return lengths, jac


@kernel
def _add_length_hessian(axes, weight, length, e, dd, row, out):
    """out += weight * d2l/dq2 (7, 7) of one muscle from its path terms: length [m], unit
    direction e (3,), D (3, 7) and its length Jacobian row (7,)."""
    scale = weight / length
    for r in range(7):
        for k in range(r + 1):
            v = (dd[0, r] * dd[0, k] + dd[1, r] * dd[1, k] + dd[2, r] * dd[2, k]
                 - row[r] * row[k]) * scale
            out[r, k] += v
            if r != k:
                out[k, r] += v
    # e . d2d/dq_i dq_j = e . (a_e x (c_l(P2) - c_l(P1))) = D[:, l] . (e x a_e)
    _add_projected_curvature(axes, dd, e, weight, out)


@kernel
def muscle_hessians(arm, frames):
    """Lengths (25,), Jacobian (25, 7) and length Hessians d2l/dq2 [m/rad^2] (25, 7, 7)."""
    p1, p2 = muscle_points(arm, frames)
    n = p1.shape[0]
    lengths, jac, hess = np.empty(n), np.empty((n, 7)), np.zeros((n, 7, 7))
    dd, e = np.empty((3, 7)), np.empty(3)
    axes, anchors = frames.axes, frames.anchors
    for i in range(n):
        lengths[i] = _path(axes, anchors, arm.origin_body[i], arm.insertion_body[i],
                           p1[i], p2[i], e, dd)
        _project(e, dd, jac[i])
        _add_length_hessian(axes, 1.0, lengths[i], e, dd, jac[i], hess[i])
    return lengths, jac, hess


@kernel
def weighted_hessian(arm, frames, weights):
    r"""Lengths (25,), Jacobian (25, 7) and :math:`\sum_i w_i\,\partial^2 l_i/\partial q^2`
    (7, 7) for weights ``w`` (25,) (e.g. forces [N] -> [N m/rad]), without the (25, 7, 7) tensor."""
    p1, p2 = muscle_points(arm, frames)
    n = p1.shape[0]
    lengths, jac, total = np.empty(n), np.empty((n, 7)), np.zeros((7, 7))
    dd, e = np.empty((3, 7)), np.empty(3)
    axes, anchors = frames.axes, frames.anchors
    for i in range(n):
        lengths[i] = _path(axes, anchors, arm.origin_body[i], arm.insertion_body[i],
                           p1[i], p2[i], e, dd)
        _project(e, dd, jac[i])
        if weights[i] != 0.0:
            _add_length_hessian(axes, weights[i], lengths[i], e, dd, jac[i], total)
    return lengths, jac, total


@kernel
def passive_energy_terms(arm, frames, exact):
    r"""Gradient [J/rad] (7,) and Hessian [J/rad^2] (7, 7) of the muscles' passive elastic
    energy :math:`\sum_i \int F_{0,i} f_3(l/L_{0,i})\,dl` (thesis 3.2.1):
    :math:`L^T F_p` and :math:`L^T \mathrm{diag}(\partial F_p/\partial l) L
    + \sum_i F_{p,i}\,\partial^2 l_i/\partial q^2` (the last sum only if ``exact``; without it
    the Hessian is the positive semi-definite Gauss-Newton part)."""
    p1, p2 = muscle_points(arm, frames)
    n = p1.shape[0]
    grad, hess = np.zeros(7), np.zeros((7, 7))
    dd, row, e = np.empty((3, 7)), np.empty(7), np.empty(3)
    axes, anchors = frames.axes, frames.anchors
    for i in range(n):
        length = _path(axes, anchors, arm.origin_body[i], arm.insertion_body[i],
                       p1[i], p2[i], e, dd)
        _project(e, dd, row)
        x = length / arm.optimal_length[i]
        force = arm.peak_force[i] * f3(x)
        stiffness = arm.peak_force[i] * df3(x) / arm.optimal_length[i]
        for r in range(7):
            grad[r] += row[r] * force
            for k in range(7):
                hess[r, k] += row[r] * stiffness * row[k]
        if exact:
            _add_length_hessian(axes, force, length, e, dd, row, hess)
    return grad, hess
