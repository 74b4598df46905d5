"""The dynamics stage's per-sample topics, all sensor_msgs/JointState with the input sample's
stamp and ``frame_id`` = the cockpit frame:

- ``/arm/joint_torques``: ``name`` = the 7 joints, ``effort`` = the joint torques
  c = M q̈ + h + g [N m] the muscles (and reserves) produce;
- ``/arm/muscle_activations``: ``name`` = the 25 muscles, ``position`` = activation a in
  [0, 1], ``effort`` = muscle force F [N] (tension positive);
- ``/arm/reserve_torques``: ``name`` = the 7 joints, ``effort`` = the reserve actuators'
  torques [N m], the part of c the muscles cannot produce (zero to ~1e-11 N m when they can).

Position and velocity of the torque topics and velocity of the activations are empty.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from ..errors import MessageContractError
from ..stamps import ns_from_stamp
from ..topics import WORLD_FRAME
from . import wire


@dataclass(frozen=True)
class JointStateValues:
    """The values of one JointState: stamp [ns], names, position, velocity, effort (each
    (n,) or empty)."""

    stamp_ns: int
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def encode_torques(stamp_ns: int, joints: Sequence[str], torque: np.ndarray) -> bytes:
    """``/arm/joint_torques`` or ``/arm/reserve_torques``: effort = torque [N m] (7,)."""
    return wire.joint_state(stamp_ns, WORLD_FRAME, joints, (), (), torque)


def encode_activations(stamp_ns: int, muscles: Sequence[str], activation: np.ndarray,
                       force: np.ndarray) -> bytes:
    """``/arm/muscle_activations``: position = activation (25,), effort = force [N] (25,)."""
    return wire.joint_state(stamp_ns, WORLD_FRAME, muscles, activation, (), force)


def decode(data: bytes, topic: str) -> JointStateValues:
    """The values of a serialized JointState of ``topic`` (named in errors)."""
    try:
        msg = deserialize_message(bytes(data), JointState)
    except Exception as exc:
        raise MessageContractError(f"{topic}: cannot deserialize: {exc}") from None
    n = len(msg.name)
    for field in ("position", "velocity", "effort"):
        if len(getattr(msg, field)) not in (0, n):
            raise MessageContractError(f"{topic}: {field} has {len(getattr(msg, field))} "
                                       f"values for {n} names")
    return JointStateValues(ns_from_stamp(msg.header.stamp), tuple(msg.name),
                            np.array(msg.position), np.array(msg.velocity),
                            np.array(msg.effort))
