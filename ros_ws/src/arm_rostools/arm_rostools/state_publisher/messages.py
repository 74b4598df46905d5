"""The messages a robot state publisher makes from a :class:`~.tree.KinematicTree`.

- :func:`moving_transforms`: one ``geometry_msgs/TransformStamped`` per moving joint a
  JointState names (and its mimic joints), stamped with the JointState's ``header.stamp``:
  ``header.frame_id`` the joint's parent link, ``child_frame_id`` its child link, the transform
  :meth:`.tree.Joint.transform` (robot_state_publisher's ``/tf`` content);
- :func:`fixed_transforms`: the same for every fixed joint (its ``/tf_static`` content);
- :func:`robot_description`: the URDF text as ``std_msgs/String`` (its ``/robot_description``).

robot_state_publisher sends the transforms as one ``tf2_msgs/TFMessage`` per JointState on
``/tf`` and one on ``/tf_static``; ``tf2_msgs`` has no wheel in this environment, so nothing here
builds or publishes a ``TFMessage`` (docs/rostools/state_publisher.md). No rclpy: message
classes only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from geometry_msgs.msg import TransformStamped
from numpy.typing import NDArray
from std_msgs.msg import String

from .tree import KinematicTree

__all__ = ["ROBOT_DESCRIPTION", "ROBOT_DESCRIPTION_TYPE", "fixed_transforms",
           "moving_transforms", "robot_description", "transform_stamped"]

#: robot_state_publisher's description topic and its type (published transient local).
ROBOT_DESCRIPTION = "/robot_description"
ROBOT_DESCRIPTION_TYPE = "std_msgs/msg/String"

_NS = 1_000_000_000


def transform_stamped(stamp_ns: int, parent: str, child: str, translation: NDArray[np.float64],
                      rotation: NDArray[np.float64]) -> TransformStamped:
    """A TransformStamped from ``parent`` to ``child`` at ``stamp_ns`` [ns]: ``translation``
    [m] (3,) and unit quaternion ``rotation`` (x, y, z, w), both in the parent frame."""
    msg = TransformStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(stamp_ns), _NS)
    msg.header.frame_id = parent
    msg.child_frame_id = child
    t = msg.transform.translation
    t.x, t.y, t.z = (float(v) for v in translation)
    r = msg.transform.rotation
    r.x, r.y, r.z, r.w = (float(v) for v in rotation)
    return msg


def moving_transforms(tree: KinematicTree, stamp_ns: int, names: Sequence[str],
                      positions: Sequence[float]) -> list[TransformStamped]:
    """The transforms of the moving joints a JointState (``name``, ``position`` [rad or m],
    ``header.stamp`` = ``stamp_ns``) sets, in tree order (:meth:`.tree.KinematicTree.positions`
    says which; raises :class:`~.tree.UrdfError` when the lengths differ)."""
    return [transform_stamped(stamp_ns, j.parent, j.child, t, r)
            for j, t, r in tree.moving_transforms(tree.positions(names, positions))]


def fixed_transforms(tree: KinematicTree, stamp_ns: int = 0) -> list[TransformStamped]:
    """The transforms of the fixed joints, in tree order, stamped ``stamp_ns`` [ns] (static
    transforms hold at every time in tf2; the stamp only says when they were sent)."""
    return [transform_stamped(stamp_ns, j.parent, j.child, t, r)
            for j, t, r in tree.fixed_transforms()]


def robot_description(urdf: str) -> String:
    """The URDF text as robot_state_publisher republishes it."""
    return String(data=urdf)
