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
from .so3 import cross, dot3, matmul3, matvec3, rot_axis, rot_x, rot_y, rot_z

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


@kernel
def body_point(frames, body, local):
    """World position [m] (3,) of the point ``local`` (3,) of body ``body``."""
    return frames.origin[body] + matvec3(frames.rotation[body], local)


@kernel
def moment_columns(frames, body, p):
    """c[j] = a_j x (p - o_j) where joint j moves ``body``, else 0; (7, 3) [m/rad]."""
    c = np.zeros((7, 3))
    for j in range(7):
        if BODY_JOINTS[body, j] != 0.0:
            c[j] = cross(frames.axes[j], p - frames.anchors[j])
    return c


@kernel
def point_jacobian(frames, body, p):
    """dp/dq [m/rad] (3, 7) of the world point ``p`` (3,) fixed to ``body``."""
    return moment_columns(frames, body, p).T.copy()


@kernel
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
    \dot q_j` [m/s^2] (3,) of a point fixed to ``body``, for joint rates ``qd`` [rad/s] (7,)."""
    h = point_hessian(frames, body, p)
    out = np.zeros(3)
    for i in range(7):
        for j in range(7):
            out += h[:, i, j] * (qd[i] * qd[j])
    return out


@kernel
def projected_point_hessian(frames, body, p, u):
    r"""``u . d2p/dq_i dq_j`` (7, 7) for the point ``p`` of ``body`` and a vector ``u`` (3,):
    :math:`u \cdot (a_e \times c_l) = c_l \cdot (u \times a_e)`, without the (3, 7, 7) tensor."""
    c = moment_columns(frames, body, p)
    b = np.empty((7, 3))
    for j in range(7):
        b[j] = cross(u, frames.axes[j])
    h = np.zeros((7, 7))
    for i in range(7):
        for j in range(i + 1):
            e, l = _earlier_later(i, j)
            if BODY_JOINTS[body, l] != 0.0:
                v = dot3(c[l], b[e])
                h[i, j] = v
                h[j, i] = v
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
    w = np.zeros((7, 3))
    for j in range(7):
        w[j] = frames.axes[j] * (BODY_JOINTS[body, j] * qd[j])
    out = np.zeros(3)
    for l in range(7):
        for e in range(7):
            if CHAIN_RANK[e] < CHAIN_RANK[l]:
                out += cross(w[e], w[l])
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
    :math:`\lambda` (6,): the constraint part of a Lagrangian's Hessian."""
    d = hand_jacobian_derivative(arm, frames)
    out = np.zeros((7, 7))
    for k in range(6):
        out += multipliers[k] * d[k]
    return out
