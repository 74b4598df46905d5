"""robot_state_publisher's computation, without ROS: a URDF's kinematic tree and its TF content.

- :mod:`.tree`: :class:`KinematicTree` (the URDF's joints: fixed, revolute, continuous,
  prismatic, mimic; each joint's parent-to-child transform at a position),
  :func:`attach_under` (hang a URDF under a frame of the graph); numpy only;
- :mod:`.messages`: the ``geometry_msgs/TransformStamped`` of the moving joints a JointState
  sets and of the fixed joints, and the ``std_msgs/String`` of ``/robot_description``.

Nothing of a particular robot: the URDF is the caller's. The ``tf2_msgs/TFMessage`` that
robot_state_publisher puts these transforms in has no wheel here, so there is no node and no
bag writer yet (``docs/rostools/state_publisher.md``). The message names are imported on first
use (module ``__getattr__``), so the tree imports without the message packages.
"""

from __future__ import annotations

from typing import Any

from .tree import (
    Joint,
    KinematicTree,
    UrdfError,
    attach_under,
    quaternion_from_rpy,
    quaternion_multiply,
)

#: Names of :mod:`.messages` (imports geometry_msgs and std_msgs), resolved by __getattr__.
_MESSAGE_NAMES = ("ROBOT_DESCRIPTION", "ROBOT_DESCRIPTION_TYPE", "fixed_transforms",
                  "moving_transforms", "robot_description", "transform_stamped")

__all__ = ["Joint", "KinematicTree", "UrdfError", "attach_under", "quaternion_from_rpy",
           "quaternion_multiply", *_MESSAGE_NAMES]


def __getattr__(name: str) -> Any:
    if name in _MESSAGE_NAMES:
        from . import messages
        return getattr(messages, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
