r"""URDF export of the rigid-body part of an :class:`~arm_model.model.ArmModel`.

:func:`to_urdf` (also :meth:`ArmModel.to_urdf`) writes one arm, the right or the left one, as
a URDF tree of revolute joints whose link frames are exactly the model's body frames, so that
a URDF consumer's forward kinematics reproduces :meth:`ArmModel.body_poses` and
:meth:`ArmModel.hand_pose` and its rigid-body dynamics uses the model's masses and inertias.
Muscles are not part of the URDF.

Contents
--------
Names carry the side, ``S`` = ``left`` or ``right``; the 7 revolute joints carry exactly
:attr:`ArmModel.joint_names`, so a ``sensor_msgs/JointState`` with those names and q [rad]
drives the URDF. Chain, root first::

    world
     └─ S_trunk_fixed (fixed: shoulder position, trunk rotation)       -> S_trunk
         └─ shoulder_extension (q2, y)                                  -> S_shoulder_cardan_1
             └─ shoulder_adduction (q3, z)                              -> S_shoulder_cardan_2
                 └─ shoulder_external_rotation (q1, x)                  -> S_humerus
                     └─ elbow_extension (q4, y; at the elbow centre)    -> S_ulna
                         └─ forearm_pronation (q5; at the radial head)  -> S_radius_pivot
                             └─ S_radius_fixed (fixed)                  -> S_radius
                                 └─ wrist_ulnar_deviation (q6, z; wrist) -> S_wrist_cardan
                                     └─ wrist_extension (q7, y)         -> S_hand_pivot
                                         └─ S_hand_fixed (fixed)        -> S_hand
                                             └─ S_grip_fixed (fixed)    -> S_grip

* ``S_trunk`` is the fixed shoulder (trunk) frame: origin at the shoulder centre
  (:attr:`ArmModel.shoulder`), orientation :attr:`ArmModel.trunk_rotation`, both in the world
  (cockpit) frame for either side; the joint ``S_trunk_fixed`` is the model's fixed base
  transform (SPEC section 4).
* ``S_humerus``, ``S_ulna``, ``S_radius``, ``S_hand`` are the model's body frames (thesis
  Table 4; :meth:`ArmModel.body_poses`), each with an ``<inertial>``: the body's mass [kg], its
  centre of mass (origin xyz in the body frame, rpy 0) and its principal moments about the
  centre of mass along the body axes (ixx, iyy, izz [kg m^2], products of inertia 0).
* ``S_shoulder_cardan_1``, ``S_shoulder_cardan_2`` (shoulder Cardan sequence
  :math:`R_y(q_2) R_z(q_3) R_x(q_1)`), ``S_wrist_cardan`` (wrist :math:`R_z(q_6) R_y(q_7)`)
  and the pivots ``S_radius_pivot``, ``S_hand_pivot`` are massless: they have no
  ``<inertial>`` element at all, so the URDF's dynamics is exactly the model's 4 bodies. A pivot
  is needed where the joint axis does not pass through the body frame's origin (a URDF joint
  axis passes through the child frame's origin): ``S_radius_pivot`` sits on the pronation axis
  at the radial head, ulna-frame point :math:`(0, -d, 0)`, and ``S_radius_fixed`` moves back by
  :math:`(0, d, 0)` to the radius frame; ``S_hand_pivot`` sits at the wrist centre and
  ``S_hand_fixed`` moves by :math:`(0, d, 0)` to the hand frame (whose point :math:`(0, -d, 0)`
  is the wrist centre).
* The pronation axis, in the ulna frame, is the unit vector from the distal ulna
  :math:`(L_f, d, 0)` to the radial head :math:`(0, -d, 0)` (positive q5 = pronation, see
  :mod:`arm_model.kinematics`); every other axis is a body axis.
* ``S_grip`` is the grip point (:attr:`ArmParameters.grip`, hand frame) with the hand's
  orientation: its pose is :meth:`ArmModel.hand_pose`.

Joint limits: lower/upper are :attr:`ArmModel.joint_limits` (the ranges of motion of
``data/joints.yaml``). URDF requires ``effort`` and ``velocity`` on a revolute joint; the model
itself uses neither. ``effort`` [N m] (:data:`JOINT_EFFORT`) is a round upper bound of the
isometric torque the model's muscles produce at full activation (all agonists of a direction
together, sampled over the range of motion) for every shipped preset up to the 90 kg endomorph,
e.g. 150 N m at the elbow against the thesis' 73 N m peak elbow-flexor moment. ``velocity``
[rad/s] (:data:`JOINT_VELOCITY`) is a round 20 rad/s, above the joint speeds of control inputs.

Frame conventions
-----------------
SI units (m, kg, kg m^2, rad). World = cockpit frame, REP 103 (x forward, y left, z up); the
URDF carries no gravity: the model's is world -z (:data:`arm_model.model.GRAVITY`). Positive
joint rotations are right-handed about the URDF axes and mean the anatomical motion their
names state on either side. The left arm is the mirror of the right arm through the sagittal
plane (:mod:`arm_model.model`): with :math:`S = \mathrm{diag}(1, -1, 1)` every body-frame point
and joint origin becomes :math:`S p` (y flips), every fixed rotation :math:`S R S`, and every
joint axis, a pseudo-vector, :math:`-S a` (so the x and z body axes of q1, q3, q6 flip sign and
the y axes of q2, q4, q7 do not); the left body frames keep x along the bone and z up, with y
lateral. Numbers are written with ``repr`` (shortest round-trip) precision, so a parser reads
back exactly the model's float64 values; the base rotation is written as URDF roll-pitch-yaw
(:math:`R = R_z(yaw) R_y(pitch) R_x(roll)`) by a conditioning-safe extraction (exact to
rounding also near pitch = ±90°).

Loading it
----------
The URDF uses only standard URDF elements (``robot``, ``material``/``color``, ``link``,
``inertial``/``origin``/``mass``/``inertia``, ``visual``/``geometry``/``cylinder``/``box``,
``joint``/``parent``/``child``/``origin``/``axis``/``limit``); no xacro, no ``gazebo`` or
``transmission`` tags, no meshes or ``package://`` URIs, so it loads without any other file:

* robot_state_publisher: pass the string as its ``robot_description`` parameter, e.g.
  ``ros2 run robot_state_publisher robot_state_publisher --ros-args -p
  robot_description:="$(python3 -c 'from arm_model import ArmModel;
  print(ArmModel.preset("collective_pilot", "left").to_urdf())')"``, and publish
  ``sensor_msgs/JointState`` on ``/joint_states`` with the names of
  :attr:`ArmModel.joint_names`; it broadcasts TF from ``world`` to every link (the fixed
  joints on ``/tf_static``). It republishes the URDF on ``/robot_description``.
* RViz: a *RobotModel* display on the ``/robot_description`` topic, fixed frame ``world``
  (the links carry simple cylinder/box visuals of the bones, see ``visuals``).
* Foxglove: the 3D panel loads the URDF (a custom URDF layer) from the ``/robot_description``
  topic or parameter, or from a file written with this string, and poses it from TF.
* Dynamics libraries (KDL, Pinocchio, ...) read the inertial elements; the massless
  intermediate links contribute nothing. Set their gravity to the model's (Pinocchio's
  default is 9.81 m/s^2, the model's 9.80665); loaded in Pinocchio 4.1
  (``buildModelFromXML``), poses, the grip Jacobian, M(q) and g(q) agree with
  :class:`ArmModel` to rounding (verified once by hand; not a test dependency). Simulators
  that insist on positive mass for every link on a movable joint (e.g. Gazebo) are not a
  target of this export.
"""

from __future__ import annotations

from typing import TYPE_CHECKING
from xml.sax.saxutils import quoteattr

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .rotations import rpy_from_matrix

if TYPE_CHECKING:  # pragma: no cover
    from .model import ArmModel

#: Effort limits [N m] of the revolute joints, by joint name (see the module docstring).
JOINT_EFFORT = {
    "shoulder_external_rotation": 100.0,
    "shoulder_extension": 250.0,
    "shoulder_adduction": 250.0,
    "elbow_extension": 150.0,
    "forearm_pronation": 50.0,
    "wrist_ulnar_deviation": 30.0,
    "wrist_extension": 20.0,
}
#: Velocity limit [rad/s] of every revolute joint (see the module docstring).
JOINT_VELOCITY = 20.0

#: Joints (q indices, 0-based) in chain order: q2, q3, q1, q4, q5, q6, q7.
CHAIN_ORDER = (1, 2, 0, 3, 4, 5, 6)

_MIRROR = np.diag([1.0, -1.0, 1.0])
_BONE_RGBA = (0.89, 0.85, 0.76, 1.0)
_HAND_RGBA = (0.85, 0.65, 0.55, 1.0)


def fmt(value: float) -> str:
    """A float as the shortest string that reads back exactly (``-0`` written as ``0``)."""
    return repr(float(value) + 0.0)


def _vec(values: ArrayLike) -> str:
    return " ".join(fmt(v) for v in np.asarray(values, dtype=float).ravel())


class _Writer:
    """Builds the XML text; mirrors the right-arm geometry for the left arm."""

    def __init__(self, left: bool) -> None:
        self.left = left
        self.lines: list[str] = []

    # -- mirroring (identity for the right arm)
    def point(self, p: ArrayLike) -> NDArray[np.float64]:
        p = np.asarray(p, dtype=float)
        return _MIRROR @ p if self.left else p

    def rotation(self, r: ArrayLike) -> NDArray[np.float64]:
        r = np.asarray(r, dtype=float)
        return _MIRROR @ r @ _MIRROR if self.left else r

    def axis(self, a: ArrayLike) -> NDArray[np.float64]:
        a = np.asarray(a, dtype=float)
        return -(_MIRROR @ a) if self.left else a

    # -- elements
    def origin(self, xyz: ArrayLike, rotation: ArrayLike | None = None, indent: str = "    ",
               mirror: bool = True) -> str:
        xyz = self.point(xyz) if mirror else np.asarray(xyz, dtype=float)
        rpy = (0.0, 0.0, 0.0)
        if rotation is not None:
            rot = self.rotation(rotation) if mirror else np.asarray(rotation, dtype=float)
            rpy = rpy_from_matrix(rot)
        return f'{indent}<origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>'

    def link(self, name: str, inertial: tuple | None = None, visuals: list[str] = ()) -> None:
        if inertial is None and not visuals:
            self.lines.append(f"  <link name={quoteattr(name)}/>")
            return
        self.lines.append(f"  <link name={quoteattr(name)}>")
        if inertial is not None:
            mass, com, inertia = inertial
            ixx, iyy, izz = (fmt(v) for v in inertia)
            self.lines += [
                "    <inertial>",
                self.origin(com, indent="      "),
                f'      <mass value="{fmt(mass)}"/>',
                f'      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>',
                "    </inertial>",
            ]
        self.lines += visuals
        self.lines.append("  </link>")

    def joint(self, name: str, kind: str, parent: str, child: str, xyz: ArrayLike,
              rotation: ArrayLike | None = None, axis: ArrayLike | None = None,
              limit: tuple[float, float, float, float] | None = None,
              mirror: bool = True) -> None:
        self.lines += [
            f"  <joint name={quoteattr(name)} type={quoteattr(kind)}>",
            f"    <parent link={quoteattr(parent)}/>",
            f"    <child link={quoteattr(child)}/>",
            self.origin(xyz, rotation, mirror=mirror),
        ]
        if axis is not None:
            self.lines.append(f'    <axis xyz="{_vec(self.axis(axis))}"/>')
        if limit is not None:
            lo, hi, effort, velocity = limit
            self.lines.append(f'    <limit lower="{fmt(lo)}" upper="{fmt(hi)}" '
                              f'effort="{fmt(effort)}" velocity="{fmt(velocity)}"/>')
        self.lines.append("  </joint>")

    def cylinder(self, start: ArrayLike, length: float, radius: float, material: str) -> str:
        """A cylinder along the body x axis from ``start`` (body frame), as a <visual>."""
        centre = np.asarray(start, dtype=float) + [0.5 * length, 0.0, 0.0]
        along_x = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # Ry(pi/2)
        return "\n".join([
            "    <visual>",
            self.origin(centre, along_x, indent="      "),
            f'      <geometry><cylinder radius="{fmt(radius)}" length="{fmt(length)}"/></geometry>',
            f"      <material name={quoteattr(material)}/>",
            "    </visual>",
        ])

    def box(self, centre: ArrayLike, size: ArrayLike, material: str) -> str:
        return "\n".join([
            "    <visual>",
            self.origin(centre, indent="      "),
            f'      <geometry><box size="{_vec(size)}"/></geometry>',
            f"      <material name={quoteattr(material)}/>",
            "    </visual>",
        ])


def link_names(side: str) -> dict[str, str]:
    """The URDF link names of an arm of ``side``, by role."""
    roles = ("trunk", "shoulder_cardan_1", "shoulder_cardan_2", "humerus", "ulna",
             "radius_pivot", "radius", "wrist_cardan", "hand_pivot", "hand", "grip")
    return {"world": "world", **{role: f"{side}_{role}" for role in roles}}


def to_urdf(model: ArmModel, visuals: bool = True) -> str:
    """The URDF (XML text) of ``model``'s rigid-body chain; see the module docstring.

    Args:
        model: The arm (preset, side and placement in the cockpit).
        visuals: Add schematic bone shapes (cylinders along the bone axes, a box for the hand)
            for RViz/Foxglove; they do not affect kinematics or dynamics.
    """
    p = model.params
    side = model.side
    names = model.joint_names
    limits = model.joint_limits
    link = link_names(side)
    w = _Writer(left=(side == "left"))

    lh, lf, lhand, d = p.humerus_length, p.forearm_length, p.hand_length, p.axis_offset
    radial_head = np.array([0.0, -d, 0.0])
    distal_ulna = np.array([lf, d, 0.0])
    u = distal_ulna - radial_head
    pronation_axis = -u / np.linalg.norm(u)  # as arm_model.kinematics: positive = pronation
    wrist_in_radius = np.array([lf, -d, 0.0])
    wrist_in_hand = np.array([0.0, -d, 0.0])
    ex, ey, ez = np.eye(3)

    def inertial(body: int) -> tuple:
        return p.mass[body], p.com[body], p.inertia[body]

    def shapes(*items: str) -> list[str]:
        return list(items) if visuals else []

    def limit(q_index: int) -> tuple[float, float, float, float]:
        name = names[q_index]
        return (limits[q_index, 0], limits[q_index, 1], JOINT_EFFORT[name], JOINT_VELOCITY)

    # Links (parents before children).
    w.link(link["world"])
    w.link(link["trunk"])
    w.link(link["shoulder_cardan_1"])
    w.link(link["shoulder_cardan_2"])
    w.link(link["humerus"], inertial(0),
           shapes(w.cylinder([0.0, 0.0, 0.0], lh, 0.06 * lh, "bone")))
    w.link(link["ulna"], inertial(1),
           shapes(w.cylinder([0.0, d, 0.0], lf, 0.03 * lf, "bone")))
    w.link(link["radius_pivot"])
    w.link(link["radius"], inertial(2),
           shapes(w.cylinder([0.0, -d, 0.0], lf, 0.03 * lf, "bone")))
    w.link(link["wrist_cardan"])
    w.link(link["hand_pivot"])
    w.link(link["hand"], inertial(3),
           shapes(w.box([0.5 * lhand, 0.0, 0.0], [lhand, 0.8 * lhand, 0.25 * lhand], "hand")))
    w.link(link["grip"])

    # Joints, in chain order.
    w.joint(f"{side}_trunk_fixed", "fixed", link["world"], link["trunk"],
            model.shoulder, model.trunk_rotation, mirror=False)  # already world-frame values
    w.joint(names[1], "revolute", link["trunk"], link["shoulder_cardan_1"], [0, 0, 0],
            axis=ey, limit=limit(1))
    w.joint(names[2], "revolute", link["shoulder_cardan_1"], link["shoulder_cardan_2"],
            [0, 0, 0], axis=ez, limit=limit(2))
    w.joint(names[0], "revolute", link["shoulder_cardan_2"], link["humerus"], [0, 0, 0],
            axis=ex, limit=limit(0))
    w.joint(names[3], "revolute", link["humerus"], link["ulna"], [lh, 0.0, 0.0],
            axis=ey, limit=limit(3))
    w.joint(names[4], "revolute", link["ulna"], link["radius_pivot"], radial_head,
            axis=pronation_axis, limit=limit(4))
    w.joint(f"{side}_radius_fixed", "fixed", link["radius_pivot"], link["radius"], -radial_head)
    w.joint(names[5], "revolute", link["radius"], link["wrist_cardan"], wrist_in_radius,
            axis=ez, limit=limit(5))
    w.joint(names[6], "revolute", link["wrist_cardan"], link["hand_pivot"], [0, 0, 0],
            axis=ey, limit=limit(6))
    w.joint(f"{side}_hand_fixed", "fixed", link["hand_pivot"], link["hand"], -wrist_in_hand)
    w.joint(f"{side}_grip_fixed", "fixed", link["hand"], link["grip"], p.grip)

    robot = f"{model.name}_{side}_arm"
    header = [
        '<?xml version="1.0"?>',
        f"<!-- arm_model {robot}: rigid-body chain of the pilot's {side} arm (SI units). "
        "Generated by arm_model.urdf.to_urdf; joint names = ArmModel.joint_names. -->",
        f"<robot name={quoteattr(robot)}>",
        f'  <material name="bone"><color rgba="{_vec(_BONE_RGBA)}"/></material>',
        f'  <material name="hand"><color rgba="{_vec(_HAND_RGBA)}"/></material>',
    ]
    return "\n".join(header + w.lines + ["</robot>", ""])
