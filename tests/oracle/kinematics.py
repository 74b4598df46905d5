r"""Forward kinematics of the 7-DOF arm in minimal coordinates, with exact derivatives.

Right arm, world = cockpit frame (REP 103: x forward, y left, z up). Joint coordinates
q (7,) in the thesis order (SPEC section 4):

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

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from arm_model.anthropometry import ArmParameters

from .rotations import rot_axis, rot_x, rot_y, rot_z

#: Position of each joint (q index) along the kinematic chain: q2, q3, q1, q4, q5, q6, q7.
CHAIN_RANK = np.array([2, 0, 1, 3, 4, 5, 6])
#: BODY_JOINTS[b, j]: body b (trunk, humerus, ulna, radius, hand) is moved by joint j.
BODY_JOINTS = np.array([
    [0, 0, 0, 0, 0, 0, 0],
    [1, 1, 1, 0, 0, 0, 0],
    [1, 1, 1, 1, 0, 0, 0],
    [1, 1, 1, 1, 1, 0, 0],
    [1, 1, 1, 1, 1, 1, 1],
], dtype=float)
#: EARLIER_OR_SAME[i, j]: joint j comes before joint i along the chain, or is joint i.
EARLIER_OR_SAME = CHAIN_RANK[None, :] <= CHAIN_RANK[:, None]
#: STRICTLY_EARLIER[i, j]: joint j comes strictly before joint i.
STRICTLY_EARLIER = CHAIN_RANK[None, :] < CHAIN_RANK[:, None]


@dataclass(frozen=True)
class ChainGeometry:
    """The constant geometry of the chain (right arm, SI).

    Attributes:
        humerus_length: L_h [m].
        forearm_length: L_f [m].
        axis_offset: d [m].
        pronation_axis: Unit axis of q5 in the ulna frame (positive = pronation), shape (3,).
        pronation_point: A point of that axis in the ulna frame [m], shape (3,).
        wrist_in_radius: Wrist centre in the radius frame [m], shape (3,).
        wrist_in_hand: Wrist centre in the hand frame [m], shape (3,).
        shoulder: Shoulder centre in the world frame [m], shape (3,).
        trunk_rotation: Orientation of the trunk (shoulder) frame in the world, shape (3, 3).
    """

    humerus_length: float
    forearm_length: float
    axis_offset: float
    pronation_axis: NDArray[np.float64]
    pronation_point: NDArray[np.float64]
    wrist_in_radius: NDArray[np.float64]
    wrist_in_hand: NDArray[np.float64]
    shoulder: NDArray[np.float64]
    trunk_rotation: NDArray[np.float64]

    @classmethod
    def from_parameters(cls, params: ArmParameters, shoulder: NDArray[np.float64],
                        trunk_rotation: NDArray[np.float64]) -> ChainGeometry:
        d, lf = params.axis_offset, params.forearm_length
        radial_head = np.array([0.0, -d, 0.0])
        distal_ulna = np.array([lf, d, 0.0])
        u = distal_ulna - radial_head
        # Pronation turns the radius about the radial-head -> distal-ulna line in the negative
        # sense (for the right arm, radius distal end moves up and medially from palm-up).
        return cls(
            humerus_length=params.humerus_length,
            forearm_length=lf,
            axis_offset=d,
            pronation_axis=-u / np.linalg.norm(u),
            pronation_point=radial_head,
            wrist_in_radius=np.array([lf, -d, 0.0]),
            wrist_in_hand=np.array([0.0, -d, 0.0]),
            shoulder=np.asarray(shoulder, dtype=float),
            trunk_rotation=np.asarray(trunk_rotation, dtype=float),
        )


@dataclass(frozen=True)
class Frames:
    """World poses of the 5 bodies and the world joint axes at one configuration.

    Attributes:
        rotation: Body orientations, shape (5, 3, 3) (trunk, humerus, ulna, radius, hand).
        origin: Body frame origins [m], shape (5, 3).
        axes: Unit joint axes in q order, shape (7, 3).
        anchors: A point on each joint axis [m], shape (7, 3).
    """

    rotation: NDArray[np.float64]
    origin: NDArray[np.float64]
    axes: NDArray[np.float64]
    anchors: NDArray[np.float64]

    def points(self, bodies: NDArray[np.int_], local: NDArray[np.float64]) -> NDArray[np.float64]:
        """World positions of body-fixed points: ``local[n]`` on body ``bodies[n]``, shape
        (n, 3)."""
        return self.origin[bodies] + np.einsum("nij,nj->ni", self.rotation[bodies], local)


def forward(geometry: ChainGeometry, q: NDArray[np.float64]) -> Frames:
    """Body poses and joint axes for joint coordinates ``q`` [rad], shape (7,)."""
    g = geometry
    rt = g.trunk_rotation
    a2 = rt @ rot_y(q[1])
    a3 = a2 @ rot_z(q[2])
    rh = a3 @ rot_x(q[0])
    elbow = g.shoulder + rh[:, 0] * g.humerus_length
    ru = rh @ rot_y(q[3])
    r_rel = rot_axis(g.pronation_axis, q[4])
    rr = ru @ r_rel
    radius_origin = elbow + ru @ (g.pronation_point - r_rel @ g.pronation_point)
    wrist = radius_origin + rr @ g.wrist_in_radius
    b6 = rr @ rot_z(q[5])
    rhand = b6 @ rot_y(q[6])
    hand_origin = wrist - rhand @ g.wrist_in_hand

    rotation = np.stack([rt, rh, ru, rr, rhand])
    origin = np.stack([g.shoulder, g.shoulder, elbow, radius_origin, hand_origin])
    axes = np.stack([a3[:, 0], rt[:, 1], a2[:, 2], rh[:, 1], ru @ g.pronation_axis,
                     rr[:, 2], b6[:, 1]])
    pron_anchor = elbow + ru @ g.pronation_point
    anchors = np.stack([g.shoulder, g.shoulder, g.shoulder, elbow, pron_anchor, wrist, wrist])
    return Frames(rotation=rotation, origin=origin, axes=axes, anchors=anchors)


def cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cross product over the last axis (size 3) with broadcasting; ``np.cross`` without its
    per-call axis bookkeeping, which dominates at these small sizes."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _moment_columns(frames: Frames, bodies: NDArray[np.int_],
                    points: NDArray[np.float64]) -> NDArray[np.float64]:
    """c[n, j] = a_j x (p_n - o_j) where joint j moves body[n], else 0; shape (n, 7, 3)."""
    r = points[:, None, :] - frames.anchors[None, :, :]
    c = cross(frames.axes[None, :, :], r)
    return c * BODY_JOINTS[bodies][:, :, None]


def point_jacobians(frames: Frames, bodies: NDArray[np.int_],
                    points: NDArray[np.float64]) -> NDArray[np.float64]:
    """dp/dq of world points ``points`` (n, 3) fixed to ``bodies`` (n,); shape (n, 3, 7) [m/rad]."""
    return _moment_columns(frames, bodies, points).transpose(0, 2, 1)


def point_hessians(frames: Frames, bodies: NDArray[np.int_],
                   points: NDArray[np.float64]) -> NDArray[np.float64]:
    """d2p/dq_i dq_j of body-fixed world points; shape (n, 3, 7, 7) [m/rad^2], symmetric in i, j."""
    c = _moment_columns(frames, bodies, points)  # (n, 7, 3)
    # a[n, i, j] = a_j x c[n, i]: correct where j is earlier than (or equal to) i.
    a = cross(frames.axes[None, None, :, :], c[:, :, None, :])
    h = np.where(EARLIER_OR_SAME[None, :, :, None], a, a.transpose(0, 2, 1, 3))
    h = h * BODY_JOINTS[bodies][:, None, :, None]  # joint j must move the body too
    return h.transpose(0, 3, 1, 2)


def projected_point_hessians(frames: Frames, bodies: NDArray[np.int_], points: NDArray[np.float64],
                             directions: NDArray[np.float64]) -> NDArray[np.float64]:
    r"""``u_n . d2p_n/dq_i dq_j`` for body-fixed points p_n and vectors u_n; shape (n, 7, 7).

    The same as contracting :func:`point_hessians` with ``directions`` (n, 3), without building
    the (n, 3, 7, 7) tensor: :math:`u \cdot (a_e \times c_l) = c_l \cdot (u \times a_e)`.
    """
    c = _moment_columns(frames, bodies, points)  # (n, 7, 3), c[n, l] = a_l x (p - o_l)
    b = cross(directions[:, None, :], frames.axes[None, :, :])  # (n, 7, 3), u x a_e
    t = np.einsum("nik,njk->nij", c, b)  # t[n, i, j] = c_i . (u x a_j): j earlier than i
    h = np.where(EARLIER_OR_SAME[None], t, t.transpose(0, 2, 1))
    return h * BODY_JOINTS[bodies][:, None, :]


def angular_jacobian(frames: Frames, body: int) -> NDArray[np.float64]:
    """Angular velocity Jacobian of ``body``, world frame, shape (3, 7) [rad/s per rad/s]."""
    return (frames.axes * BODY_JOINTS[body][:, None]).T


def angular_bias(frames: Frames, body: int, qd: NDArray[np.float64]) -> NDArray[np.float64]:
    r"""The :math:`\dot J_\omega \dot q` term of ``body`` [rad/s^2], shape (3,).

    :math:`\sum_{e<l} (a_e \times a_l)\,\dot q_e \dot q_l` over the joints moving the body.
    """
    w = frames.axes * (BODY_JOINTS[body] * qd)[:, None]  # (7, 3) a_j qd_j
    pair = cross(w[None, :, :], w[:, None, :])  # pair[l, e] = a_e qd_e x a_l qd_l
    return np.sum(pair * STRICTLY_EARLIER[:, :, None], axis=(0, 1))


def angular_jacobian_derivative(frames: Frames, body: int) -> NDArray[np.float64]:
    r"""d(J_w)/dq of ``body``: D[:, i, j] = d a_i / d q_j = a_j x a_i if joint j comes before
    joint i along the chain (and both move the body), else 0; shape (3, 7, 7) [1/rad]."""
    moving = BODY_JOINTS[body]
    a = frames.axes
    d = cross(a[None, :, :], a[:, None, :])  # d[i, j] = a_j x a_i
    d = d * (STRICTLY_EARLIER * np.outer(moving, moving))[:, :, None]
    return d.transpose(2, 0, 1)


def point_bias(hessians: NDArray[np.float64], qd: NDArray[np.float64]) -> NDArray[np.float64]:
    r""":math:`\dot J \dot q = \sum_{ij} \partial^2 p/\partial q_i \partial q_j \dot q_i \dot q_j`;
    shape (n, 3)."""
    return np.einsum("nkij,i,j->nk", hessians, qd, qd)
