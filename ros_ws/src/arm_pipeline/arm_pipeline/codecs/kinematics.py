"""``/arm/joint_states`` and ``/arm/joint_kinematics``: the arm's joint motion per sample.

- ``/arm/joint_states``: sensor_msgs/JointState, ``position`` = q [rad], ``velocity`` = q̇
  [rad/s] of the 7 joints (for visualisers);
- ``/arm/joint_kinematics``: trajectory_msgs/JointTrajectory with one point, ``positions`` = q,
  ``velocities`` = q̇, ``accelerations`` = q̈ [rad/s^2];

both with the input sample's stamp and ``frame_id`` = the cockpit frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ..errors import MessageContractError
from ..stamps import ns_from_stamp, stamp_from_ns
from ..topics import JOINT_KINEMATICS, WORLD_FRAME
from . import wire


@dataclass(frozen=True)
class JointKinematics:
    """q [rad], q̇ [rad/s], q̈ [rad/s^2] (each shape (n,)) of named joints at ``stamp_ns``."""

    stamp_ns: int
    names: tuple[str, ...]
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


def joint_state(stamp_ns: int, names: Sequence[str], q: np.ndarray, qd: np.ndarray) -> JointState:
    """The ``/arm/joint_states`` message."""
    msg = JointState()
    msg.header.stamp = stamp_from_ns(stamp_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.name = list(names)
    msg.position = [float(x) for x in q]
    msg.velocity = [float(x) for x in qd]
    return msg


def to_message(k: JointKinematics) -> JointTrajectory:
    """The ``/arm/joint_kinematics`` message."""
    msg = JointTrajectory()
    msg.header.stamp = stamp_from_ns(k.stamp_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.joint_names = list(k.names)
    msg.points = [JointTrajectoryPoint(positions=[float(x) for x in k.q],
                                       velocities=[float(x) for x in k.qd],
                                       accelerations=[float(x) for x in k.qdd])]
    return msg


def from_message(msg: JointTrajectory) -> JointKinematics:
    """Inverse of :func:`to_message`; raises MessageContractError for another shape."""
    if len(msg.points) != 1:
        raise MessageContractError(f"{JOINT_KINEMATICS}: {len(msg.points)} trajectory points, "
                                   "expected 1")
    p, n = msg.points[0], len(msg.joint_names)
    for name in ("positions", "velocities", "accelerations"):
        if len(getattr(p, name)) != n:
            raise MessageContractError(f"{JOINT_KINEMATICS}: point.{name} has "
                                       f"{len(getattr(p, name))} values for {n} joints")
    return JointKinematics(ns_from_stamp(msg.header.stamp), tuple(msg.joint_names),
                           np.array(p.positions), np.array(p.velocities),
                           np.array(p.accelerations))


def encode_joint_state(stamp_ns: int, names: Sequence[str], q: np.ndarray,
                       qd: np.ndarray) -> bytes:
    """Canonical CDR bytes of :func:`joint_state` (written directly, see :mod:`.wire`)."""
    return wire.joint_state(stamp_ns, WORLD_FRAME, names, q, qd)


def encode(k: JointKinematics) -> bytes:
    """Canonical CDR bytes of :func:`to_message` (written directly, see :mod:`.wire`)."""
    return wire.joint_trajectory(k.stamp_ns, WORLD_FRAME, k.names, k.q, k.qd, k.qdd)


@lru_cache(maxsize=8)
def _layout(names: tuple[str, ...]) -> wire.TrajectoryLayout:
    return wire.TrajectoryLayout(WORLD_FRAME, names)


def decode(data: bytes, names: tuple[str, ...] | None = None) -> JointKinematics:
    """The joint kinematics in CDR bytes of a ``/arm/joint_kinematics`` message.

    ``names``: the joint names the caller expects, if it knows them; a message with exactly
    those names (as every message of one run has) is then read at fixed offsets."""
    if names is not None:
        fast = _layout(tuple(names)).read(data)
        if fast is not None:
            return JointKinematics(fast[0], tuple(names), *fast[1:])
    try:
        stamp_ns, _, names, q, qd, qdd, _, _ = wire.read_joint_trajectory(data)
    except wire.WireFormatError:
        return _decode_any(data)
    if not len(q) == len(qd) == len(qdd) == len(names):
        return _decode_any(data)  # the full path words the contract violation
    return JointKinematics(stamp_ns, tuple(names), q, qd, qdd)


def decode_arm(data: bytes, joints: tuple[str, ...]) -> JointKinematics:
    """:func:`decode` for a reader that knows the arm: the message must name exactly
    ``joints``, in order (the stages after the IK compute with their own model's joints and
    would otherwise read another arm's angles as theirs).

    Raises:
        MessageContractError: Other names, another count or another order, or bytes that
            are not a ``/arm/joint_kinematics`` message.
    """
    k = decode(data, joints)
    if k.names != joints:
        raise MessageContractError(
            f"{JOINT_KINEMATICS}: joint names {list(k.names)} are not the arm's "
            f"{len(joints)} joints {list(joints)}")
    return k


def _decode_any(data: bytes) -> JointKinematics:
    try:
        msg = deserialize_message(bytes(data), JointTrajectory)
    except Exception as exc:
        raise MessageContractError(f"{JOINT_KINEMATICS}: cannot deserialize: {exc}") from None
    return from_message(msg)
