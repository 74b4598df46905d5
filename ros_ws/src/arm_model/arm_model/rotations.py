"""Elementary rotations and small SO(3) helpers (numpy, right-handed, active rotations)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def rot_x(angle: float) -> NDArray[np.float64]:
    """Rotation matrix about x by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> NDArray[np.float64]:
    """Rotation matrix about y by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> NDArray[np.float64]:
    """Rotation matrix about z by ``angle`` [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def skew(w: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cross-product matrix: ``skew(w) @ v == np.cross(w, v)``."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rot_axis(axis: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """Rodrigues rotation about the unit vector ``axis`` by ``angle`` [rad]."""
    k = skew(axis)
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def log_so3(rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation vector (axis times angle, rad) of a rotation matrix; angle in [0, pi]."""
    cos_angle = np.clip(0.5 * (np.trace(rotation) - 1.0), -1.0, 1.0)
    angle = np.arccos(cos_angle)
    w = 0.5 * np.array([rotation[2, 1] - rotation[1, 2], rotation[0, 2] - rotation[2, 0],
                        rotation[1, 0] - rotation[0, 1]])
    if angle < 1e-8:
        return w
    if np.pi - angle < 1e-6:
        # Near pi the antisymmetric part vanishes: take the axis from the symmetric part.
        b = 0.5 * (rotation + np.eye(3))
        axis = b[np.argmax(np.diag(b))]
        axis = axis / np.linalg.norm(axis)
        return axis * angle
    return w * (angle / np.sin(angle))


def rpy_from_matrix(rotation: NDArray[np.float64]) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (fixed axes x, y, z: R = Rz(yaw) Ry(pitch) Rx(roll))."""
    pitch = np.arcsin(np.clip(-rotation[2, 0], -1.0, 1.0))
    if abs(np.cos(pitch)) > 1e-9:
        roll = np.arctan2(rotation[2, 1], rotation[2, 2])
        yaw = np.arctan2(rotation[1, 0], rotation[0, 0])
    else:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = np.arctan2(-rotation[0, 1], rotation[1, 1])
    return float(roll), float(pitch), float(yaw)


def matrix_from_rpy(roll: float, pitch: float, yaw: float) -> NDArray[np.float64]:
    """Inverse of :func:`rpy_from_matrix`."""
    return rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)
