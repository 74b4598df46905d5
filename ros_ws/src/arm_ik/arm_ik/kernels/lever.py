r"""The imposed grip motion of a lever that turns about the y axis, compiled (SPEC 4, 9).

With the lever angle :math:`\theta` (positive when the grip rises), a rotation by
:math:`-\theta` about +y:

.. math::

    p(\theta) = p_{pivot} + R_y(-\theta)\, r u_0, \qquad R(\theta) = R_y(-\theta) R_0,

    \omega = -\dot\theta\, e_y,\quad v = \omega \times \rho,\qquad
    \alpha = -\ddot\theta\, e_y,\quad a = \alpha \times \rho + \omega \times (\omega \times \rho),

:math:`\rho = p - p_{pivot}`. The same formulas hold in the mirrored (internal left-arm) world,
where a rotation about y stays a rotation about y by the same angle.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from arm_model.kernels.so3 import cross, matmul3, matvec3, rot_y

from .jit import kernel


class LeverData(NamedTuple):
    """A lever: pivot [m] (3,), radius [m], unit direction u0 at angle 0 (3,), hand orientation
    R0 at angle 0 (3, 3)."""

    pivot: np.ndarray
    radius: float
    direction: np.ndarray
    hand_rotation: np.ndarray


@kernel
def _arm_vector(lever, angle):
    return matvec3(rot_y(-angle), lever.radius * lever.direction)


@kernel
def grip_pose(lever, angle):
    """Imposed grip position [m] (3,) and hand orientation (3, 3) at ``angle`` [rad]."""
    rot = rot_y(-angle)
    return lever.pivot + matvec3(rot, lever.radius * lever.direction), \
        matmul3(rot, lever.hand_rotation)


@kernel
def grip_twist(lever, angle, rate):
    """Imposed hand twist [v; w] [m/s; rad/s] (6,) at ``angle`` [rad], ``rate`` [rad/s]."""
    rho = _arm_vector(lever, angle)
    omega = np.array([0.0, -rate, 0.0])
    out = np.empty(6)
    out[:3] = cross(omega, rho)
    out[3:] = omega
    return out


@kernel
def grip_acceleration(lever, angle, rate, acceleration):
    """Imposed grip acceleration [a; alpha] [m/s^2; rad/s^2] (6,)."""
    rho = _arm_vector(lever, angle)
    omega = np.array([0.0, -rate, 0.0])
    alpha = np.array([0.0, -acceleration, 0.0])
    out = np.empty(6)
    out[:3] = cross(alpha, rho) + cross(omega, cross(omega, rho))
    out[3:] = alpha
    return out
