"""``/inceptor/collective``: trajectory_msgs/JointTrajectory with one point.

The message for one lever sample:

- ``header.stamp`` = the sample time (log time), ``header.frame_id`` = ``""``;
- ``joint_names`` = ``["collective"]``;
- ``points`` = one JointTrajectoryPoint with ``positions = [angle]`` (lever angle above
  horizontal, rad), ``velocities = [rate]`` (rad/s), ``accelerations = [acceleration]``
  (rad/s^2), ``effort = []`` and ``time_from_start = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from arm_rostools import cdr

from ..errors import MessageContractError
from . import wire
from ..stamps import ns_from_stamp, stamp_from_ns
from ..topics import COLLECTIVE, contract

TOPIC = COLLECTIVE
MSG_TYPE = contract(COLLECTIVE).type_name
JOINT_NAME = "collective"


@dataclass(frozen=True)
class CollectiveSample:
    """One lever sample: stamp [ns], angle [rad], rate [rad/s], acceleration [rad/s^2]."""

    stamp_ns: int
    angle: float
    rate: float
    acceleration: float


def to_message(sample: CollectiveSample) -> JointTrajectory:
    """The documented one-point JointTrajectory of a sample (see the module docstring)."""
    if int(sample.stamp_ns) < 0:
        raise MessageContractError(f"{TOPIC}: negative stamp {sample.stamp_ns} ns")
    msg = JointTrajectory()
    msg.header.stamp = stamp_from_ns(sample.stamp_ns)
    msg.joint_names = [JOINT_NAME]
    msg.points = [JointTrajectoryPoint(positions=[float(sample.angle)],
                                       velocities=[float(sample.rate)],
                                       accelerations=[float(sample.acceleration)])]
    return msg


def from_message(msg: JointTrajectory) -> CollectiveSample:
    """Inverse of :func:`to_message`; raises MessageContractError for another shape."""
    if list(msg.joint_names) != [JOINT_NAME]:
        raise MessageContractError(f"{TOPIC}: joint_names {list(msg.joint_names)!r}, "
                                   f"expected [{JOINT_NAME!r}]")
    if len(msg.points) != 1:
        raise MessageContractError(f"{TOPIC}: {len(msg.points)} trajectory points, expected 1")
    p = msg.points[0]
    for name in ("positions", "velocities", "accelerations"):
        if len(getattr(p, name)) != 1:
            raise MessageContractError(f"{TOPIC}: point.{name} has "
                                       f"{len(getattr(p, name))} values, expected 1")
    return CollectiveSample(stamp_ns=ns_from_stamp(msg.header.stamp), angle=float(p.positions[0]),
                            rate=float(p.velocities[0]), acceleration=float(p.accelerations[0]))


def encode(sample: CollectiveSample) -> bytes:
    """Canonical CDR bytes of :func:`to_message` (written directly, see :mod:`.wire`)."""
    if int(sample.stamp_ns) < 0:
        raise MessageContractError(f"{TOPIC}: negative stamp {sample.stamp_ns} ns")
    return wire.joint_trajectory(sample.stamp_ns, "", (JOINT_NAME,), (float(sample.angle),),
                                 (float(sample.rate),), (float(sample.acceleration),))


def decode(data: bytes) -> CollectiveSample:
    """The sample in CDR bytes of a collective JointTrajectory."""
    try:
        stamp_ns, _, names, pos, vel, acc, _, _ = wire.read_joint_trajectory(data)
    except wire.WireFormatError:
        return _decode_any(data)  # another valid encoding, or an invalid one: the full path
    if names != [JOINT_NAME] or len(pos) != 1 or len(vel) != 1 or len(acc) != 1:
        return _decode_any(data)  # the full path words the contract violation
    return CollectiveSample(stamp_ns, float(pos[0]), float(vel[0]), float(acc[0]))


def _decode_any(data: bytes) -> CollectiveSample:
    try:
        msg = deserialize_message(bytes(data), JointTrajectory)
    except Exception as exc:  # rclpy raises a bare RuntimeError-like error on bad CDR
        raise MessageContractError(f"{TOPIC}: cannot deserialize {MSG_TYPE}: {exc}") from None
    return from_message(msg)
