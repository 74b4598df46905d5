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
from .kinematics import body_point, point_jacobian, projected_point_hessian
from .muscle_law import df3, f3


@kernel
def muscle_points(arm, frames):
    """Origins (25, 3) and insertions (25, 3) [m] of every muscle."""
    n = arm.optimal_length.shape[0]
    p1, p2 = np.empty((n, 3)), np.empty((n, 3))
    for i in range(n):
        p1[i] = body_point(frames, arm.origin_body[i], arm.origin_point[i])
        p2[i] = body_point(frames, arm.insertion_body[i], arm.insertion_point[i])
    return p1, p2


@kernel
def muscle_lengths(arm, frames):
    """Musculotendon lengths l [m] (25,)."""
    p1, p2 = muscle_points(arm, frames)
    n = p1.shape[0]
    out = np.empty(n)
    for i in range(n):
        d = p2[i] - p1[i]
        out[i] = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    return out


@kernel
def _path(arm, frames, i, p1, p2):
    """(l, e (3,), D (3, 7)) of muscle i."""
    d = p2 - p1
    length = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    dd = point_jacobian(frames, arm.insertion_body[i], p2) \
        - point_jacobian(frames, arm.origin_body[i], p1)
    return length, d / length, dd


@kernel
def _project(e, dd):
    """e^T D (7,) for e (3,), D (3, 7)."""
    out = np.empty(7)
    for j in range(7):
        out[j] = e[0] * dd[0, j] + e[1] * dd[1, j] + e[2] * dd[2, j]
    return out


@kernel
def muscle_jacobian(arm, frames):
    """Lengths l [m] (25,) and the length Jacobian L = dl/dq [m/rad] (25, 7)."""
    p1, p2 = muscle_points(arm, frames)
    n = p1.shape[0]
    lengths, jac = np.empty(n), np.empty((n, 7))
    for i in range(n):
        length, e, dd = _path(arm, frames, i, p1[i], p2[i])
        lengths[i] = length
        jac[i] = _project(e, dd)
    return lengths, jac


@kernel
def _length_hessian(arm, frames, i, length, e, dd, jac_row, p1, p2):
    """d2l_i/dq2 (7, 7) of muscle i from its path terms."""
    h = np.empty((7, 7))
    for r in range(7):
        for c in range(r + 1):
            v = (dd[0, r] * dd[0, c] + dd[1, r] * dd[1, c] + dd[2, r] * dd[2, c]
                 - jac_row[r] * jac_row[c]) / length
            h[r, c] = v
            h[c, r] = v
    h += projected_point_hessian(frames, arm.insertion_body[i], p2, e)
    h -= projected_point_hessian(frames, arm.origin_body[i], p1, e)
    return h


@kernel
def muscle_hessians(arm, frames):
    """Lengths (25,), Jacobian (25, 7) and length Hessians d2l/dq2 [m/rad^2] (25, 7, 7)."""
    p1, p2 = muscle_points(arm, frames)
    n = p1.shape[0]
    lengths, jac, hess = np.empty(n), np.empty((n, 7)), np.empty((n, 7, 7))
    for i in range(n):
        length, e, dd = _path(arm, frames, i, p1[i], p2[i])
        lengths[i] = length
        jac[i] = _project(e, dd)
        hess[i] = _length_hessian(arm, frames, i, length, e, dd, jac[i], p1[i], p2[i])
    return lengths, jac, hess


@kernel
def weighted_hessian(arm, frames, weights):
    r"""Lengths (25,), Jacobian (25, 7) and :math:`\sum_i w_i\,\partial^2 l_i/\partial q^2`
    (7, 7) for weights ``w`` (25,) (e.g. forces [N] -> [N m/rad]), without the (25, 7, 7) tensor."""
    p1, p2 = muscle_points(arm, frames)
    n = p1.shape[0]
    lengths, jac, total = np.empty(n), np.empty((n, 7)), np.zeros((7, 7))
    for i in range(n):
        length, e, dd = _path(arm, frames, i, p1[i], p2[i])
        lengths[i] = length
        jac[i] = _project(e, dd)
        if weights[i] != 0.0:
            total += weights[i] * _length_hessian(arm, frames, i, length, e, dd, jac[i],
                                                  p1[i], p2[i])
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
    for i in range(n):
        length, e, dd = _path(arm, frames, i, p1[i], p2[i])
        row = _project(e, dd)
        x = length / arm.optimal_length[i]
        force = arm.peak_force[i] * f3(x)
        stiffness = arm.peak_force[i] * df3(x) / arm.optimal_length[i]
        for r in range(7):
            grad[r] += row[r] * force
            for c in range(7):
                hess[r, c] += row[r] * stiffness * row[c]
        if exact:
            hess += force * _length_hessian(arm, frames, i, length, e, dd, row, p1[i], p2[i])
    return grad, hess
