r"""Forward kinematics and the derivatives of body-fixed points, compiled (thesis 2.2, SPEC 4).

Joint coordinates q (7,) [rad] in the order of ``joint_names``; all vectors in the internal
right-arm world frame [m].

* Humerus: :math:`R_h = R_{trunk} R_y(q_2) R_z(q_3) R_x(q_1)`, origin at the shoulder centre.
* Ulna: :math:`R_u = R_h R_y(q_4)` about the elbow centre (humerus distal end).
* Radius: rotation by :math:`q_5` about the pronation axis through the radial head
  (ulna-frame point (0, -d, 0)) and the distal ulna ((L_f, +d, 0)); positive = pronation.
* Hand: :math:`R_{hand} = R_{radius} R_z(q_6) R_y(q_7)` about the wrist centre (radius distal
  end, radius-frame (L_f, -d, 0)); the hand frame's point (0, -d, 0) is the wrist centre.

Every joint is a revolute joint whose world axis :math:`a_j` passes through the anchor
:math:`o_j`. Along the chain the joints come in the order q2, q3, q1, q4, q5, q6, q7
(:data:`CHAIN_RANK`). For a point p fixed to a body moved by joints i and j:

.. math::

    \partial p / \partial q_i = a_i \times (p - o_i), \qquad
    \partial^2 p / \partial q_i \partial q_j = a_e \times (a_l \times (p - o_l)),

with e the earlier and l the later of i, j along the chain (e = l allowed), and
:math:`\partial a_l / \partial q_e = a_e \times a_l`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .arm import HAND
from .jit import kernel
from .so3 import cross, matmul3, matvec3, rot_axis, rot_x, rot_y, rot_z

#: Position of each joint (q index) along the kinematic chain: q2, q3, q1, q4, q5, q6, q7.
CHAIN_RANK = np.array([2, 0, 1, 3, 4, 5, 6])
#: BODY_JOINTS[b, j] = 1 where body b (trunk, humerus, ulna, radius, hand) is moved by joint j.
BODY_JOINTS = np.array([
    [0, 0, 0, 0, 0, 0, 0],
    [1, 1, 1, 0, 0, 0, 0],
    [1, 1, 1, 1, 0, 0, 0],
    [1, 1, 1, 1, 1, 0, 0],
    [1, 1, 1, 1, 1, 1, 1],
], dtype=np.float64)


class Frames(NamedTuple):
    """World poses of the 5 bodies and the world joint axes at one configuration.

    Attributes:
        rotation: Body orientations, (5, 3, 3) (trunk, humerus, ulna, radius, hand).
        origin: Body frame origins [m], (5, 3).
        axes: Unit joint axes in q order, (7, 3).
        anchors: A point on each joint axis [m], (7, 3).
    """

    rotation: np.ndarray
    origin: np.ndarray
    axes: np.ndarray
    anchors: np.ndarray


@kernel
def forward(arm, q):
    """Body poses and joint axes (:class:`Frames`) of ``arm`` at ``q`` [rad] (7,)."""
    rt = arm.trunk_rotation
    a2 = matmul3(rt, rot_y(q[1]))
    a3 = matmul3(a2, rot_z(q[2]))
    rh = matmul3(a3, rot_x(q[0]))
    elbow = arm.shoulder + rh[:, 0] * arm.humerus_length
    ru = matmul3(rh, rot_y(q[3]))
    r_rel = rot_axis(arm.pronation_axis, q[4])
    rr = matmul3(ru, r_rel)
    radius_origin = elbow + matvec3(ru, arm.pronation_point - matvec3(r_rel, arm.pronation_point))
    wrist = radius_origin + matvec3(rr, arm.wrist_in_radius)
    b6 = matmul3(rr, rot_z(q[5]))
    rhand = matmul3(b6, rot_y(q[6]))
    hand_origin = wrist - matvec3(rhand, arm.wrist_in_hand)

    rotation = np.empty((5, 3, 3))
    rotation[0], rotation[1], rotation[2], rotation[3], rotation[4] = rt, rh, ru, rr, rhand
    origin = np.empty((5, 3))
    origin[0], origin[1], origin[2] = arm.shoulder, arm.shoulder, elbow
    origin[3], origin[4] = radius_origin, hand_origin
    axes = np.empty((7, 3))
    axes[0], axes[1], axes[2], axes[3] = a3[:, 0], rt[:, 1], a2[:, 2], rh[:, 1]
    axes[4], axes[5], axes[6] = matvec3(ru, arm.pronation_axis), rr[:, 2], b6[:, 1]
    anchors = np.empty((7, 3))
    anchors[0], anchors[1], anchors[2] = arm.shoulder, arm.shoulder, arm.shoulder
    anchors[3] = elbow
    anchors[4] = elbow + matvec3(ru, arm.pronation_point)
    anchors[5], anchors[6] = wrist, wrist
    return Frames(rotation, origin, axes, anchors)


@kernel.inlined
def body_point_into(frames, body, local, out):
    """out = world position [m] (3,) of the point ``local`` (3,) of body ``body``."""
    r, o = frames.rotation[body], frames.origin[body]
    for k in range(3):
        out[k] = o[k] + r[k, 0] * local[0] + r[k, 1] * local[1] + r[k, 2] * local[2]


@kernel
def body_point(frames, body, local):
    """World position [m] (3,) of the point ``local`` (3,) of body ``body``."""
    out = np.empty(3)
    body_point_into(frames, body, local, out)
    return out


# The per-point kernels below run 50-100 times per IK sample (25 muscles, two ends, several
# Newton iterations), so they write scalars into one output array instead of building
# temporaries: a heap allocation costs more than the arithmetic at these sizes.

@kernel.inlined
def moment_columns_into(frames, body, p, out):
    """out[j] = a_j x (p - o_j) where joint j moves ``body``, else 0; ``out`` (7, 3) [m/rad]."""
    axes, anchors = frames.axes, frames.anchors
    for j in range(7):
        if BODY_JOINTS[body, j] != 0.0:
            rx, ry, rz = p[0] - anchors[j, 0], p[1] - anchors[j, 1], p[2] - anchors[j, 2]
            ax, ay, az = axes[j, 0], axes[j, 1], axes[j, 2]
            out[j, 0] = ay * rz - az * ry
            out[j, 1] = az * rx - ax * rz
            out[j, 2] = ax * ry - ay * rx
        else:
            out[j, 0] = out[j, 1] = out[j, 2] = 0.0


@kernel
def moment_columns(frames, body, p):
    """c[j] = a_j x (p - o_j) where joint j moves ``body``, else 0; (7, 3) [m/rad]."""
    c = np.empty((7, 3))
    moment_columns_into(frames, body, p, c)
    return c


@kernel.inlined
def point_jacobian_add(axes, anchors, body, p, sign, out):
    """out += sign * dp/dq (3, 7) for the world point ``p`` (3,) fixed to ``body``, from the
    joint ``axes`` and ``anchors`` (7, 3) of :class:`Frames` (passed apart: handing a tuple of
    arrays to a kernel costs a reference-count update per array, per call)."""
    for j in range(7):
        if BODY_JOINTS[body, j] != 0.0:
            rx, ry, rz = p[0] - anchors[j, 0], p[1] - anchors[j, 1], p[2] - anchors[j, 2]
            ax, ay, az = axes[j, 0], axes[j, 1], axes[j, 2]
            out[0, j] += sign * (ay * rz - az * ry)
            out[1, j] += sign * (az * rx - ax * rz)
            out[2, j] += sign * (ax * ry - ay * rx)


@kernel
def point_jacobian(frames, body, p):
    """dp/dq [m/rad] (3, 7) of the world point ``p`` (3,) fixed to ``body``."""
    out = np.zeros((3, 7))
    point_jacobian_add(frames.axes, frames.anchors, body, p, 1.0, out)
    return out


@kernel.inlined
def _earlier_later(i, j):
    if CHAIN_RANK[j] <= CHAIN_RANK[i]:
        return j, i
    return i, j


@kernel
def point_hessian(frames, body, p):
    """d2p/dq_i dq_j [m/rad^2] (3, 7, 7), symmetric in i, j, of a point fixed to ``body``."""
    c = moment_columns(frames, body, p)
    h = np.zeros((3, 7, 7))
    for i in range(7):
        for j in range(i + 1):
            e, l = _earlier_later(i, j)
            if BODY_JOINTS[body, l] != 0.0:
                v = cross(frames.axes[e], c[l])
                h[:, i, j] = v
                h[:, j, i] = v
    return h


@kernel
def point_bias(frames, body, p, qd):
    r""":math:`\dot J \dot q = \sum_{ij} \partial^2 p/\partial q_i \partial q_j\,\dot q_i
    \dot q_j` [m/s^2] (3,) of a point fixed to ``body``, for joint rates ``qd`` [rad/s] (7,).

    With the Hessian above, pairs (e, l), e earlier, count twice when e != l:
    :math:`\sum_l \dot q_l\,\Omega_l \times c_l`, :math:`\Omega_l = \dot q_l a_l +
    2 \sum_{e<l} \dot q_e a_e` (7 cross products instead of 49)."""
    c = moment_columns(frames, body, p)
    axes = frames.axes
    out = np.zeros(3)
    for l in range(7):
        if BODY_JOINTS[body, l] == 0.0 or qd[l] == 0.0:
            continue
        ox, oy, oz = qd[l] * axes[l, 0], qd[l] * axes[l, 1], qd[l] * axes[l, 2]
        for e in range(7):
            if CHAIN_RANK[e] < CHAIN_RANK[l]:
                w = 2.0 * qd[e]
                ox, oy, oz = ox + w * axes[e, 0], oy + w * axes[e, 1], oz + w * axes[e, 2]
        out[0] += qd[l] * (oy * c[l, 2] - oz * c[l, 1])
        out[1] += qd[l] * (oz * c[l, 0] - ox * c[l, 2])
        out[2] += qd[l] * (ox * c[l, 1] - oy * c[l, 0])
    return out


@kernel
def _add_projected_curvature(axes, d, u, weight, out):
    r"""out[i, j] += weight * d[:, l] . (u x a_e), (e, l) the earlier and later of (i, j): the
    projection on u of :math:`a_e \times d_l` for the columns d (3, 7) of a point Jacobian
    (zero columns give zero entries)."""
    b = np.empty((7, 3))
    for e in range(7):
        b[e, 0] = u[1] * axes[e, 2] - u[2] * axes[e, 1]
        b[e, 1] = u[2] * axes[e, 0] - u[0] * axes[e, 2]
        b[e, 2] = u[0] * axes[e, 1] - u[1] * axes[e, 0]
    for i in range(7):
        for j in range(i + 1):
            e, l = _earlier_later(i, j)
            v = weight * (d[0, l] * b[e, 0] + d[1, l] * b[e, 1] + d[2, l] * b[e, 2])
            out[i, j] += v
            if i != j:
                out[j, i] += v


@kernel
def projected_point_hessian_add(frames, body, p, u, weight, jac, out):
    r"""out += weight * (u . d2p/dq_i dq_j) (7, 7) for the point ``p`` of ``body`` and a
    vector ``u`` (3,): :math:`u \cdot (a_e \times c_l) = c_l \cdot (u \times a_e)`, without
    the (3, 7, 7) tensor. ``jac`` (3, 7) is scratch space (it ends as dp/dq)."""
    jac[:, :] = 0.0
    point_jacobian_add(frames.axes, frames.anchors, body, p, 1.0, jac)
    _add_projected_curvature(frames.axes, jac, u, weight, out)


@kernel
def projected_point_hessian(frames, body, p, u):
    r"""``u . d2p/dq_i dq_j`` (7, 7) for the point ``p`` of ``body`` and a vector ``u`` (3,)."""
    h = np.zeros((7, 7))
    projected_point_hessian_add(frames, body, p, u, 1.0, np.empty((3, 7)), h)
    return h


@kernel
def angular_jacobian(frames, body):
    """Angular velocity Jacobian of ``body`` (3, 7): column j is a_j if joint j moves it."""
    out = np.zeros((3, 7))
    for j in range(7):
        if BODY_JOINTS[body, j] != 0.0:
            out[:, j] = frames.axes[j]
    return out


@kernel
def angular_bias(frames, body, qd):
    r""":math:`\dot J_\omega \dot q = \sum_{e<l} (a_e \dot q_e) \times (a_l \dot q_l)` [rad/s^2]
    (3,) over the joints moving ``body`` (e strictly earlier than l along the chain)."""
    axes = frames.axes
    out = np.zeros(3)
    for l in range(7):
        if BODY_JOINTS[body, l] == 0.0:
            continue
        sx = sy = sz = 0.0  # sum of a_e qd_e over the joints before l
        for e in range(7):
            if CHAIN_RANK[e] < CHAIN_RANK[l]:
                sx += qd[e] * axes[e, 0]
                sy += qd[e] * axes[e, 1]
                sz += qd[e] * axes[e, 2]
        wx, wy, wz = qd[l] * axes[l, 0], qd[l] * axes[l, 1], qd[l] * axes[l, 2]
        out[0] += sy * wz - sz * wy
        out[1] += sz * wx - sx * wz
        out[2] += sx * wy - sy * wx
    return out


@kernel
def angular_jacobian_derivative(frames, body):
    r"""d(J_w)/dq of ``body`` (3, 7, 7): D[:, i, j] = d a_i / d q_j = a_j x a_i if joint j comes
    strictly before joint i along the chain and both move the body, else 0 [1/rad]."""
    d = np.zeros((3, 7, 7))
    for i in range(7):
        for j in range(7):
            if CHAIN_RANK[j] < CHAIN_RANK[i] and BODY_JOINTS[body, i] * BODY_JOINTS[body, j] != 0.0:
                d[:, i, j] = cross(frames.axes[j], frames.axes[i])
    return d


# ----------------------------------------------------------------------------- the hand

@kernel
def grip_point(arm, frames):
    """World position [m] (3,) of the grip point."""
    return body_point(frames, HAND, arm.grip)


@kernel
def hand_jacobian(arm, frames):
    """Hand Jacobian [v; w] at the grip point (6, 7) [m/rad; rad/rad]."""
    j = np.empty((6, 7))
    j[:3] = point_jacobian(frames, HAND, grip_point(arm, frames))
    j[3:] = angular_jacobian(frames, HAND)
    return j


@kernel
def hand_bias(arm, frames, qd):
    """The J-dot q-dot term of the hand [m/s^2; rad/s^2] (6,) for ``qd`` [rad/s] (7,)."""
    out = np.empty(6)
    out[:3] = point_bias(frames, HAND, grip_point(arm, frames), qd)
    out[3:] = angular_bias(frames, HAND, qd)
    return out


@kernel
def hand_jacobian_derivative(arm, frames):
    """D[k, i, j] = d J[k, i] / d q_j of the hand Jacobian (6, 7, 7); ``D @ qd`` is J-dot."""
    d = np.empty((6, 7, 7))
    d[:3] = point_hessian(frames, HAND, grip_point(arm, frames))
    d[3:] = angular_jacobian_derivative(frames, HAND)
    return d


@kernel
def hand_curvature(arm, frames, multipliers):
    r""":math:`\sum_k \lambda_k\,\partial J_{k\cdot}/\partial q` (7, 7) for ``multipliers``
    :math:`\lambda` (6,): the constraint part of a Lagrangian's Hessian. The linear rows give
    the grip's Hessian projected on :math:`\lambda_{1:3}`; the angular rows
    :math:`\lambda_{4:6} \cdot (a_j \times a_i)` for j strictly before i."""
    out = np.zeros((7, 7))
    projected_point_hessian_add(frames, HAND, grip_point(arm, frames), multipliers[:3], 1.0,
                                np.empty((3, 7)), out)
    axes, u = frames.axes, multipliers[3:]
    for i in range(7):
        for j in range(7):
            if CHAIN_RANK[j] < CHAIN_RANK[i]:
                # u . (a_j x a_i)
                out[i, j] += (u[0] * (axes[j, 1] * axes[i, 2] - axes[j, 2] * axes[i, 1])
                              + u[1] * (axes[j, 2] * axes[i, 0] - axes[j, 0] * axes[i, 2])
                              + u[2] * (axes[j, 0] * axes[i, 1] - axes[j, 1] * axes[i, 0]))
    return out
