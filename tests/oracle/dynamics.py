r"""Rigid-body dynamics of the four moving bodies (humerus, ulna, radius, hand).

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
    g &= -\sum_b m_b J_{v,b}^T (\mathbf{g} - \mathbf{a}_{base})

where :math:`\mathbf{g}` is the gravity vector [m/s^2] and :math:`\mathbf{a}_{base}` an
optional translational acceleration of the cockpit (airframe motion), which acts as an
extra inertial field. Units: M [kg m^2], h, g, tau [N m] (joint 1-7 torques about their axes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .kinematics import (
    Frames,
    angular_bias,
    angular_jacobian,
    point_bias,
    point_hessians,
    point_jacobians,
)

MOVING_BODIES = np.array([1, 2, 3, 4])  # humerus, ulna, radius, hand


@dataclass(frozen=True)
class InertialParameters:
    """Masses [kg] (4,), principal inertias about the CoM [kg m^2] (4, 3), CoMs in body frames
    (4, 3)."""

    mass: NDArray[np.float64]
    inertia: NDArray[np.float64]
    com: NDArray[np.float64]


def _body_terms(frames: Frames, inertial: InertialParameters):
    com_world = frames.points(MOVING_BODIES, inertial.com)
    jv = point_jacobians(frames, MOVING_BODIES, com_world)  # (4, 3, 7)
    jw = np.stack([angular_jacobian(frames, b) for b in MOVING_BODIES])  # (4, 3, 7)
    rot = frames.rotation[MOVING_BODIES]
    iw = np.einsum("bij,bj,bkj->bik", rot, inertial.inertia, rot)  # (4, 3, 3)
    return com_world, jv, jw, iw


def _mass(inertial: InertialParameters, jv, jw, iw) -> NDArray[np.float64]:
    m = np.einsum("b,bki,bkj->ij", inertial.mass, jv, jv)
    m += np.einsum("bki,bkl,blj->ij", jw, iw, jw)
    return 0.5 * (m + m.T)


def _gravity(inertial: InertialParameters, jv, gravity, base_acceleration) -> NDArray[np.float64]:
    field = np.asarray(gravity, dtype=float)
    if base_acceleration is not None:
        field = field - np.asarray(base_acceleration, dtype=float)
    return -np.einsum("b,bki,k->i", inertial.mass, jv, field)


def mass_matrix(frames: Frames, inertial: InertialParameters) -> NDArray[np.float64]:
    """Joint-space mass matrix M(q) [kg m^2], shape (7, 7), symmetric positive definite."""
    _, jv, jw, iw = _body_terms(frames, inertial)
    return _mass(inertial, jv, jw, iw)


def gravity_torque(frames: Frames, inertial: InertialParameters, gravity: NDArray[np.float64],
                   base_acceleration: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Generalized gravity (and base-acceleration) torque g(q) [N m], shape (7,)."""
    _, jv, _, _ = _body_terms(frames, inertial)
    return _gravity(inertial, jv, gravity, base_acceleration)


def inverse_dynamics(frames: Frames, inertial: InertialParameters, qd: NDArray[np.float64],
                     qdd: NDArray[np.float64], gravity: NDArray[np.float64],
                     base_acceleration: NDArray[np.float64] | None = None
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                                NDArray[np.float64]]:
    """Return (tau, M, h, g): joint torques M qdd + h + g and their parts (SI, see module doc)."""
    com_world, jv, jw, iw = _body_terms(frames, inertial)
    m = _mass(inertial, jv, jw, iw)
    hv = point_bias(point_hessians(frames, MOVING_BODIES, com_world), qd)  # (4, 3)
    h = np.einsum("b,bki,bk->i", inertial.mass, jv, hv)
    for k, body in enumerate(MOVING_BODIES):
        w = jw[k] @ qd
        h += jw[k].T @ (iw[k] @ angular_bias(frames, body, qd) + np.cross(w, iw[k] @ w))
    g = _gravity(inertial, jv, gravity, base_acceleration)
    return m @ qdd + h + g, m, h, g


def kinetic_energy(frames: Frames, inertial: InertialParameters, qd: NDArray[np.float64]) -> float:
    """Kinetic energy 1/2 sum(m v^2 + w^T I w) [J], computed body by body (not from M)."""
    com_world, jv, jw, iw = _body_terms(frames, inertial)
    v = np.einsum("bki,i->bk", jv, qd)
    w = np.einsum("bki,i->bk", jw, qd)
    return 0.5 * float(np.einsum("b,bk,bk->", inertial.mass, v, v)
                       + np.einsum("bk,bkl,bl->", w, iw, w))


def potential_energy(frames: Frames, inertial: InertialParameters,
                     gravity: NDArray[np.float64]) -> float:
    """Gravitational potential energy -sum(m g . p_com) [J]."""
    com_world = frames.points(MOVING_BODIES, inertial.com)
    return -float(np.einsum("b,bk,k->", inertial.mass, com_world, gravity))
