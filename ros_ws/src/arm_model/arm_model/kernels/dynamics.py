r"""Rigid-body dynamics of the four moving bodies (humerus, ulna, radius, hand), compiled.

Equations of motion in minimal coordinates:

.. math::

    M(q)\,\ddot q + h(q, \dot q) + g(q) = \tau,

with, summing over bodies b with mass :math:`m_b`, world inertia about the CoM
:math:`I_b = R_b\,\mathrm{diag}(J_b)\,R_b^T`, CoM Jacobian :math:`J_{v,b}` and angular
Jacobian :math:`J_{\omega,b}`:

.. math::

    M &= \sum_b m_b J_{v,b}^T J_{v,b} + J_{\omega,b}^T I_b J_{\omega,b} \\
    h &= \sum_b m_b J_{v,b}^T (\dot J_{v,b}\dot q)
         + J_{\omega,b}^T \left(I_b \dot J_{\omega,b}\dot q + \omega_b \times I_b \omega_b\right) \\
    g &= -\sum_b m_b J_{v,b}^T \mathbf{f}

where :math:`\mathbf{f} = \mathbf{g} - \mathbf{a}_{base}` is the inertial field [m/s^2]: gravity,
minus an optional translational acceleration of the cockpit (airframe motion). Units: M
[kg m^2], h, g, tau [N m] (joint 1-7 torques about their axes).
"""

from __future__ import annotations

import numpy as np

from .jit import kernel
from .kinematics import angular_bias, angular_jacobian, body_point, point_bias, point_jacobian
from .linalg import dot, matvec, vecmat
from .so3 import cross, matvec3

#: Body index of the moving bodies, in the order of ArmData.mass: humerus, ulna, radius, hand.
MOVING_BODIES = np.array([1, 2, 3, 4])


@kernel
def _world_inertia(rotation, principal):
    """R diag(J) R^T (3, 3)."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = (rotation[i, 0] * principal[0] * rotation[j, 0]
                         + rotation[i, 1] * principal[1] * rotation[j, 1]
                         + rotation[i, 2] * principal[2] * rotation[j, 2])
    return out


@kernel
def _body(arm, frames, k):
    """(CoM [m] (3,), J_v (3, 7), J_w (3, 7), world inertia (3, 3)) of moving body k."""
    body = MOVING_BODIES[k]
    com = body_point(frames, body, arm.com[k])
    return (com, point_jacobian(frames, body, com), angular_jacobian(frames, body),
            _world_inertia(frames.rotation[body], arm.inertia[k]))


@kernel
def _add_mass(m, mass, jv, jw, iw):
    """m += mass J_v^T J_v + J_w^T I J_w (in place)."""
    iwjw = np.empty((3, 7))
    for r in range(3):
        for c in range(7):
            iwjw[r, c] = iw[r, 0] * jw[0, c] + iw[r, 1] * jw[1, c] + iw[r, 2] * jw[2, c]
    for i in range(7):
        for j in range(7):
            s = 0.0
            for r in range(3):
                s += mass * jv[r, i] * jv[r, j] + jw[r, i] * iwjw[r, j]
            m[i, j] += s


@kernel
def mass_matrix(arm, frames):
    """Joint-space mass matrix M(q) [kg m^2] (7, 7), symmetric positive definite."""
    m = np.zeros((7, 7))
    for k in range(4):
        _, jv, jw, iw = _body(arm, frames, k)
        _add_mass(m, arm.mass[k], jv, jw, iw)
    return 0.5 * (m + m.T)


@kernel
def _gravity(arm, frames, field):
    g = np.zeros(7)
    for k in range(4):
        _, jv, _, _ = _body(arm, frames, k)
        g -= arm.mass[k] * vecmat(field, jv)
    return g


@kernel
def gravity_torque(arm, frames, field):
    """Generalized inertial-field torque g(q) = -sum m J_v^T f [N m] (7,), f [m/s^2] (3,)."""
    return _gravity(arm, frames, field)


@kernel
def inverse_dynamics(arm, frames, qd, qdd, field):
    """(tau, M, h, g): the joint torques M qdd + h + g [N m] (7,) and their parts, for joint
    rates ``qd`` [rad/s] (7,), accelerations ``qdd`` [rad/s^2] (7,) and field f [m/s^2] (3,)."""
    m = np.zeros((7, 7))
    h = np.zeros(7)
    g = np.zeros(7)
    for k in range(4):
        body = MOVING_BODIES[k]
        com, jv, jw, iw = _body(arm, frames, k)
        _add_mass(m, arm.mass[k], jv, jw, iw)
        hv = point_bias(frames, body, com, qd)
        w = matvec(jw, qd)
        torque = matvec3(iw, angular_bias(frames, body, qd)) + cross(w, matvec3(iw, w))
        h += arm.mass[k] * vecmat(hv, jv) + vecmat(torque, jw)
        g -= arm.mass[k] * vecmat(field, jv)
    m = 0.5 * (m + m.T)
    return matvec(m, qdd) + h + g, m, h, g


@kernel
def kinetic_energy(arm, frames, qd):
    """Kinetic energy 1/2 sum(m v^2 + w^T I w) [J], computed body by body (not from M)."""
    total = 0.0
    for k in range(4):
        _, jv, jw, iw = _body(arm, frames, k)
        v, w = matvec(jv, qd), matvec(jw, qd)
        total += arm.mass[k] * dot(v, v) + dot(w, matvec3(iw, w))
    return 0.5 * total


@kernel
def potential_energy(arm, frames, gravity):
    """Gravitational potential energy -sum m g . p_com [J]."""
    total = 0.0
    for k in range(4):
        com = body_point(frames, MOVING_BODIES[k], arm.com[k])
        total -= arm.mass[k] * dot(com, gravity)
    return total
