"""Elementary rotations and small SO(3) helpers (right-handed, active rotations)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .kernels import so3 as _so3

# The formulas are the compiled kernels' (one source for the per-sample code and for the rest);
# these wrappers give them float64 contiguous arguments, so no call compiles a new variant.
# rpy and the polar decomposition below are not per-sample and stay numpy.


def rot_x(angle: float) -> NDArray[np.float64]:
    """Rotation matrix about x by ``angle`` [rad]."""
    return _so3.rot_x(float(angle))


def rot_y(angle: float) -> NDArray[np.float64]:
    """Rotation matrix about y by ``angle`` [rad]."""
    return _so3.rot_y(float(angle))


def rot_z(angle: float) -> NDArray[np.float64]:
    """Rotation matrix about z by ``angle`` [rad]."""
    return _so3.rot_z(float(angle))


def trunk_recline(pitch_deg: float) -> NDArray[np.float64]:
    """The trunk (shoulder frame) orientation of a seat back reclined by ``pitch_deg`` [deg]
    (positive = reclined back): Ry(-pitch). The one definition the cockpit loader and the
    stages after the IK share."""
    return rot_y(-np.radians(float(pitch_deg)))


def recline_of(trunk_rotation: NDArray[np.float64]) -> float:
    """The recline [deg] of a trunk orientation :func:`trunk_recline` built (its inverse)."""
    r = np.asarray(trunk_rotation, dtype=float)
    return float(-np.degrees(np.arctan2(r[0, 2], r[0, 0])))


def skew(w: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cross-product matrix: ``skew(w) @ v == np.cross(w, v)``."""
    return _so3.skew(np.ascontiguousarray(w, dtype=np.float64))


def rot_axis(axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """Rodrigues rotation about the unit vector ``axis`` by ``angle`` [rad]."""
    return _so3.rot_axis(np.ascontiguousarray(axis, dtype=np.float64), float(angle))


def log_so3(rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation vector (axis times angle, rad) of a rotation matrix; angle in [0, pi]."""
    return _so3.log_so3(np.ascontiguousarray(rotation, dtype=np.float64))


def rpy_from_matrix(rotation: NDArray[np.float64]) -> tuple[float, float, float]:
    r"""URDF roll, pitch, yaw of a rotation matrix: :math:`R = R_z(y) R_y(p) R_x(r)`.

    Well conditioned everywhere: roll is taken from the last row, then yaw and pitch from
    :math:`M = R R_x(r)^T = R_z(y) R_y(p)`, whose entries :math:`M_{01} = -\sin y`,
    :math:`M_{11} = \cos y`, :math:`M_{20} = -\sin p`, :math:`M_{22} = \cos p` determine them
    without the arcsin loss of accuracy near :math:`p = \pm 90°` (at the gimbal lock itself roll
    is 0 and yaw takes the whole rotation about z).
    """
    r = np.asarray(rotation, dtype=float)
    if np.hypot(r[2, 1], r[2, 2]) < 1e-300:
        roll = 0.0
    else:
        roll = float(np.arctan2(r[2, 1], r[2, 2]))
    c, s = np.cos(roll), np.sin(roll)
    # M = R Rx(-roll): column 1 of Rx(-roll) is (0, c, -s), column 2 is (0, s, c).
    m01 = r[0, 1] * c - r[0, 2] * s
    m11 = r[1, 1] * c - r[1, 2] * s
    m22 = r[2, 1] * s + r[2, 2] * c
    yaw = float(np.arctan2(-m01, m11))
    pitch = float(np.arctan2(-r[2, 0], m22))
    return roll, pitch, yaw


def nearest_rotation(matrix: NDArray[np.float64]) -> NDArray[np.float64]:
    """The rotation matrix closest to ``matrix`` in the Frobenius norm (polar decomposition)."""
    u, _, vt = np.linalg.svd(np.asarray(matrix, dtype=float))
    return u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
