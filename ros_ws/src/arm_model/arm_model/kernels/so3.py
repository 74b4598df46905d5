r"""3-vectors and rotations, compiled: elementary rotations, Rodrigues, the SO(3) logarithm and
the 3x3 products the kernels use (hand-written: a BLAS call costs more than the product).

Right-handed, active rotations; angles in rad. Arrays: vectors (3,), matrices (3, 3), float64.
"""

from __future__ import annotations

import numpy as np

from .jit import kernel


@kernel.inlined
def rot_x(angle):
    """Rotation matrix about x by ``angle`` [rad], shape (3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    r = np.zeros((3, 3))
    r[0, 0] = 1.0
    r[1, 1], r[1, 2] = c, -s
    r[2, 1], r[2, 2] = s, c
    return r


@kernel.inlined
def rot_y(angle):
    """Rotation matrix about y by ``angle`` [rad], shape (3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    r = np.zeros((3, 3))
    r[0, 0], r[0, 2] = c, s
    r[1, 1] = 1.0
    r[2, 0], r[2, 2] = -s, c
    return r


@kernel.inlined
def rot_z(angle):
    """Rotation matrix about z by ``angle`` [rad], shape (3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    r = np.zeros((3, 3))
    r[0, 0], r[0, 1] = c, -s
    r[1, 0], r[1, 1] = s, c
    r[2, 2] = 1.0
    return r


@kernel.inlined
def skew(w):
    """Cross-product matrix of ``w`` (3,): ``skew(w) @ v == w x v``."""
    k = np.zeros((3, 3))
    k[0, 1], k[0, 2] = -w[2], w[1]
    k[1, 0], k[1, 2] = w[2], -w[0]
    k[2, 0], k[2, 1] = -w[1], w[0]
    return k


@kernel.inlined
def cross(a, b):
    """a x b for 3-vectors."""
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@kernel.inlined
def dot3(a, b):
    """a . b for 3-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel.inlined
def matmul3(a, b):
    """a @ b for 3x3 matrices."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
    return out


@kernel.inlined
def matvec3(a, v):
    """a @ v for a 3x3 matrix and a 3-vector."""
    out = np.empty(3)
    for i in range(3):
        out[i] = a[i, 0] * v[0] + a[i, 1] * v[1] + a[i, 2] * v[2]
    return out


@kernel
def rot_axis(axis, angle):
    r"""Rodrigues: rotation about the unit ``axis`` (3,) by ``angle`` [rad],
    :math:`I + \sin\theta\,K + (1 - \cos\theta) K^2`, K = skew(axis)."""
    k = skew(axis)
    k2 = matmul3(k, k)
    s, c1 = np.sin(angle), 1.0 - np.cos(angle)
    r = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            r[i, j] = (1.0 if i == j else 0.0) + s * k[i, j] + c1 * k2[i, j]
    return r


@kernel
def log_so3(rotation):
    r"""Rotation vector (axis times angle [rad], angle in [0, pi]) of a rotation matrix.

    :math:`\theta = \arccos((\mathrm{tr} R - 1)/2)`, :math:`w = \theta/(2\sin\theta)\,
    (R_{21} - R_{12}, R_{02} - R_{20}, R_{10} - R_{01})`; below 1e-8 rad the first-order
    vector itself; within 1e-6 rad of pi the axis from the symmetric part (R + I)/2.
    """
    cos_angle = 0.5 * (rotation[0, 0] + rotation[1, 1] + rotation[2, 2] - 1.0)
    cos_angle = min(1.0, max(-1.0, cos_angle))
    angle = np.arccos(cos_angle)
    w = np.empty(3)
    w[0] = 0.5 * (rotation[2, 1] - rotation[1, 2])
    w[1] = 0.5 * (rotation[0, 2] - rotation[2, 0])
    w[2] = 0.5 * (rotation[1, 0] - rotation[0, 1])
    if angle < 1e-8:
        return w
    if np.pi - angle < 1e-6:
        best = 0
        for i in range(1, 3):
            if rotation[i, i] > rotation[best, best]:
                best = i
        axis = np.empty(3)
        for j in range(3):
            axis[j] = 0.5 * (rotation[best, j] + (1.0 if best == j else 0.0))
        return axis * (angle / np.sqrt(dot3(axis, axis)))
    return w * (angle / np.sin(angle))
