r"""A URDF's kinematic tree and each joint's parent-to-child transform (no ROS, numpy only).

:class:`KinematicTree` reads the ``<joint>`` and ``<link>`` elements of a URDF (nothing else: no
xacro, no meshes, no inertials) and gives, for a joint position, the transform from the joint's
parent link frame to its child link frame, as robot_state_publisher publishes it on TF:

.. math::

    {}^{p}T_{c}(q) = T_{origin}\; M(q), \qquad
    T_{origin} = \bigl(R_z(\psi) R_y(\theta) R_x(\phi),\ t\bigr),

with ``<origin xyz="t" rpy="phi theta psi"/>`` (identity when absent) and the joint motion
:math:`M(q)` about or along the unit ``<axis>`` :math:`a` (default :math:`(1, 0, 0)`, normalised
as KDL does):

- ``revolute``, ``continuous``: :math:`M = (R_a(q), 0)`, :math:`q` [rad], right-handed about
  :math:`a`; limits are not applied (robot_state_publisher does not either);
- ``prismatic``: :math:`M = (I, q\,a)`, :math:`q` [m];
- ``fixed``: :math:`M = I`.

A ``<mimic joint="j" multiplier="m" offset="o"/>`` joint takes :math:`q = m\,q_j + o` when
:math:`q_j` is given and its own position is not (robot_state_publisher's rule). ``floating`` and
``planar`` joints (6 and 3 degrees of freedom, which a ``sensor_msgs/JointState`` position
cannot carry) are a :class:`UrdfError`, as are a tree with no root or several, a link with two
parents, a joint naming an unknown link, duplicate names and a zero axis.

Rotations are unit quaternions ``(x, y, z, w)`` (geometry_msgs' order), composed in closed form:
:math:`q_{rpy} = q_z(\psi) \otimes q_y(\theta) \otimes q_x(\phi)` (tf2's ``setRPY``) and
:math:`q(q) = q_{rpy} \otimes (a \sin\tfrac{q}{2}, \cos\tfrac{q}{2})`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import RosToolsError

__all__ = ["Joint", "KinematicTree", "UrdfError", "attach_under", "quaternion_from_rpy",
           "quaternion_multiply"]

#: Joint types with one degree of freedom or none.
SUPPORTED_TYPES = ("fixed", "revolute", "continuous", "prismatic")
#: Moving joints whose position is an angle [rad].
ANGULAR_TYPES = ("revolute", "continuous")


class UrdfError(RosToolsError, ValueError):
    """The URDF text is not a kinematic tree this reader supports (one line)."""


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> NDArray[np.float64]:
    r"""Unit quaternion ``(x, y, z, w)`` of :math:`R_z(yaw) R_y(pitch) R_x(roll)` [rad]."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    return np.array([sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy,
                     cr * cp * cy + sr * sp * sy])


def quaternion_multiply(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    r"""Hamilton product :math:`a \otimes b` of quaternions ``(x, y, z, w)``: the rotation
    :math:`R_a R_b` (first ``b``, then ``a``, in the fixed frame)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz])


def _rotate(q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    r"""``v`` rotated by the unit quaternion ``q``: :math:`v + 2 u \times (u \times v + w v)`."""
    u, w = q[:3], q[3]
    return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)


@dataclass(frozen=True)
class Joint:
    """One URDF joint.

    Attributes:
        name, kind: ``<joint name type>``; ``kind`` is one of :data:`SUPPORTED_TYPES`.
        parent, child: The link names.
        translation: Origin xyz [m], shape (3,), in the parent link frame.
        rotation: Origin rotation, unit quaternion ``(x, y, z, w)``, shape (4,).
        axis: Unit joint axis in the child frame at q = 0 (= the joint frame), shape (3,).
        mimic: ``(joint, multiplier, offset)`` of a ``<mimic>`` element, else None.
    """

    name: str
    kind: str
    parent: str
    child: str
    translation: NDArray[np.float64]
    rotation: NDArray[np.float64]
    axis: NDArray[np.float64]
    mimic: tuple[str, float, float] | None = None

    @property
    def moving(self) -> bool:
        return self.kind != "fixed"

    def transform(self, position: float = 0.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(translation (3,) [m], rotation (x, y, z, w))`` from the parent link frame to the
        child link frame at joint position ``position`` [rad or m] (module docstring)."""
        if self.kind in ANGULAR_TYPES:
            half = 0.5 * float(position)
            motion = np.array([*(math.sin(half) * self.axis), math.cos(half)])
            rotation = quaternion_multiply(self.rotation, motion)
            return self.translation.copy(), rotation / np.linalg.norm(rotation)
        if self.kind == "prismatic":
            offset = _rotate(self.rotation, float(position) * self.axis)
            return self.translation + offset, self.rotation.copy()
        return self.translation.copy(), self.rotation.copy()


def _floats(element: ET.Element, attribute: str, default: str, where: str) -> NDArray:
    text = element.get(attribute, default)
    try:
        values = np.array([float(v) for v in text.split()])
    except ValueError:
        raise UrdfError(f"{where}: {attribute}={text!r} is not a list of numbers") from None
    if values.shape != (3,):
        raise UrdfError(f"{where}: {attribute}={text!r} needs 3 numbers")
    return values


def _joint(element: ET.Element) -> Joint:
    name = element.get("name") or ""
    where = f"joint '{name}'"
    if not name:
        raise UrdfError("a <joint> without a name")
    kind = element.get("type", "")
    if kind not in SUPPORTED_TYPES:
        raise UrdfError(f"{where}: type '{kind}' is not supported (supported: "
                        f"{', '.join(SUPPORTED_TYPES)}; a JointState position cannot drive "
                        "a floating or planar joint)")
    links = []
    for tag in ("parent", "child"):
        e = element.find(tag)
        link = e.get("link") if e is not None else None
        if not link:
            raise UrdfError(f"{where}: no <{tag} link=...>")
        links.append(link)
    origin = element.find("origin")
    if origin is None:
        origin = ET.Element("origin")
    translation = _floats(origin, "xyz", "0 0 0", where)
    rotation = quaternion_from_rpy(*_floats(origin, "rpy", "0 0 0", where))
    axis_element = element.find("axis")
    axis = _floats(axis_element if axis_element is not None else ET.Element("axis"), "xyz",
                   "1 0 0", where)
    norm = float(np.linalg.norm(axis))
    if kind != "fixed" and norm == 0.0:
        raise UrdfError(f"{where}: the axis is zero")
    mimic = None
    m = element.find("mimic")
    if m is not None and kind != "fixed":
        if not m.get("joint"):
            raise UrdfError(f"{where}: <mimic> without joint=")
        try:
            mimic = (m.get("joint"), float(m.get("multiplier", "1")), float(m.get("offset", "0")))
        except ValueError:
            raise UrdfError(f"{where}: <mimic> multiplier or offset is not a number") from None
    return Joint(name, kind, links[0], links[1], translation, rotation,
                 axis / norm if norm else axis, mimic)


class KinematicTree:
    """The joints of a URDF, root first (see the module docstring).

    Attributes:
        name: ``<robot name>``.
        root: The one link that is no joint's child.
        links: Every link name, in document order.
        joints: Every joint, breadth first from the root (document order among siblings).
    """

    def __init__(self, name: str, links: Sequence[str], joints: Iterable[Joint]) -> None:
        self.name = name
        self.links = tuple(links)
        joints = list(joints)
        self._by_name = {j.name: j for j in joints}
        if len(self._by_name) != len(joints):
            raise UrdfError(f"robot '{name}': duplicate joint names")
        if len(set(self.links)) != len(self.links):
            raise UrdfError(f"robot '{name}': duplicate link names")
        known = set(self.links)
        parent_of: dict[str, Joint] = {}
        for j in joints:
            for link in (j.parent, j.child):
                if link not in known:
                    raise UrdfError(f"joint '{j.name}' names link '{link}', which the URDF "
                                    "does not define")
            if j.child in parent_of:
                raise UrdfError(f"link '{j.child}' has two parent joints: "
                                f"'{parent_of[j.child].name}' and '{j.name}'")
            parent_of[j.child] = j
        roots = [link for link in self.links if link not in parent_of]
        if len(roots) != 1:
            raise UrdfError(f"robot '{name}': {len(roots)} root links "
                            f"({', '.join(roots) or 'a cycle'}); a tree has exactly one")
        self.root = roots[0]
        order: list[Joint] = []
        frontier = [self.root]
        children: dict[str, list[Joint]] = {}
        for j in joints:
            children.setdefault(j.parent, []).append(j)
        while frontier:
            link = frontier.pop(0)
            for j in children.get(link, ()):
                order.append(j)
                frontier.append(j.child)
        if len(order) != len(joints):  # a cycle detached from the root
            raise UrdfError(f"robot '{name}': the joints do not form a tree")
        for j in order:
            if j.mimic is not None and j.mimic[0] not in self._by_name:
                raise UrdfError(f"joint '{j.name}' mimics unknown joint '{j.mimic[0]}'")
        self.joints: tuple[Joint, ...] = tuple(order)

    @classmethod
    def from_urdf(cls, text: str) -> KinematicTree:
        """Read URDF text (raises :class:`UrdfError` for malformed XML or an unsupported
        tree)."""
        try:
            root = ET.fromstring(text)
        except ET.ParseError as exc:
            raise UrdfError(f"URDF is not well-formed XML: {exc}") from None
        if root.tag != "robot":
            raise UrdfError(f"URDF root element is <{root.tag}>, not <robot>")
        links = [e.get("name") or "" for e in root.findall("link")]
        if "" in links:
            raise UrdfError("a <link> without a name")
        return cls(root.get("name", ""), links, (_joint(e) for e in root.findall("joint")))

    def joint(self, name: str) -> Joint:
        return self._by_name[name]

    @property
    def moving_joints(self) -> tuple[Joint, ...]:
        return tuple(j for j in self.joints if j.moving)

    @property
    def fixed_joints(self) -> tuple[Joint, ...]:
        return tuple(j for j in self.joints if not j.moving)

    def positions(self, names: Sequence[str], positions: Sequence[float]) -> dict[str, float]:
        """``{moving joint: position}`` from a JointState's ``name`` and ``position``: the named
        moving joints of this tree (other names are ignored, a later duplicate wins), then the
        mimic joints whose leader is among them and which are not named themselves.

        Raises :class:`UrdfError` when the two sequences differ in length (robot_state_publisher
        ignores such a message)."""
        if len(names) != len(positions):
            raise UrdfError(f"JointState has {len(names)} name(s) and {len(positions)} "
                            "position(s)")
        out = {}
        for name, value in zip(names, positions):
            j = self._by_name.get(name)
            if j is not None and j.moving:
                out[name] = float(value)
        for j in self.moving_joints:
            if j.mimic is not None and j.name not in out and j.mimic[0] in out:
                out[j.name] = j.mimic[1] * out[j.mimic[0]] + j.mimic[2]
        return out

    def moving_transforms(self, positions: Mapping[str, float]
                          ) -> list[tuple[Joint, NDArray[np.float64], NDArray[np.float64]]]:
        """``(joint, translation, rotation)`` of every moving joint in ``positions``, in tree
        order (a joint without a position gets no transform: its TF frame keeps its last
        one, as with robot_state_publisher)."""
        return [(j, *j.transform(positions[j.name])) for j in self.moving_joints
                if j.name in positions]

    def fixed_transforms(self) -> list[tuple[Joint, NDArray[np.float64], NDArray[np.float64]]]:
        """``(joint, translation, rotation)`` of every fixed joint, in tree order."""
        return [(j, *j.transform()) for j in self.fixed_joints]


def attach_under(urdf: str, frame: str, joint_name: str | None = None) -> str:
    """``urdf`` with one more link ``frame`` as its new root and a fixed joint with identity
    origin from ``frame`` to the old root, so that the robot's frames hang under a frame the
    rest of a graph uses (a marker topic's ``header.frame_id``) in TF and in a viewer that reads
    the URDF (Foxglove adds the URDF's own joints to its transform tree).

    The text is kept as it is up to the closing ``</robot>``, where the two elements are added.
    Raises :class:`UrdfError` when ``urdf`` is not a supported tree or already has a link
    ``frame``.
    """
    tree = KinematicTree.from_urdf(urdf)
    if frame in tree.links:
        raise UrdfError(f"the URDF already has a link '{frame}'")
    name = joint_name or f"{frame}_to_{tree.root}"
    if any(j.name == name for j in tree.joints):
        raise UrdfError(f"the URDF already has a joint '{name}'")
    end = urdf.rfind("</robot>")
    if end < 0:
        raise UrdfError("the URDF has no closing </robot> tag to add the link before")
    added = ET.Element("link", name=frame)
    joint = ET.Element("joint", name=name, type="fixed")
    ET.SubElement(joint, "parent", link=frame)
    ET.SubElement(joint, "child", link=tree.root)
    ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
    text = "".join(f"  {ET.tostring(e, encoding='unicode')}\n" for e in (added, joint))
    out = urdf[:end] + text + urdf[end:]
    KinematicTree.from_urdf(out)  # the result is a tree with the new root
    return out
