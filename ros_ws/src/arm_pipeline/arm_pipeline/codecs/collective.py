"""``/inceptor/collective``: trajectory_msgs/JointTrajectory with one point.

The message for one lever sample:

- ``header.stamp`` = the sample time (log time), ``header.frame_id`` = ``""``;
- ``joint_names`` = ``["collective"]``;
- ``points`` = one JointTrajectoryPoint with ``positions = [angle]`` (lever angle above
  horizontal, rad), ``velocities = [rate]`` (rad/s), ``accelerations = [acceleration]``
  (rad/s^2), ``effort = []`` and ``time_from_start = 0``.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ..errors import MessageContractError
from ..stamps import NS_PER_S, ns_from_stamp, stamp_from_ns
from ..topics import COLLECTIVE, contract
from . import wire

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


def _fixed_layout():
    """Our canonical encoding has one length and fixed bytes but for the stamp and the three
    values: (length, offsets of angle/rate/acceleration, the constant spans between them)."""
    values = (1.25, 2.5, 3.75)
    data = encode(CollectiveSample(0, *values))
    offsets = [data.index(struct.pack("<d", v)) for v in values]
    bounds = [12, *[o for off in offsets for o in (off, off + 8)], len(data)]
    spans = [(a, data[a:b]) for a, b in zip(bounds[::2], bounds[1::2])]
    return len(data), offsets, spans


def decode(data: bytes) -> CollectiveSample:
    """The sample in CDR bytes of a collective JointTrajectory.

    Our own canonical encoding is read at fixed offsets (one comparison per constant span);
    any other encoding, valid or not, goes through the full rclpy path."""
    if len(data) == _LENGTH and data[:4] == wire.CDR_LE \
            and all(data[a:a + len(span)] == span for a, span in _SPANS):
        sec, nanosec = _STAMP.unpack_from(data, 4)
        if nanosec < NS_PER_S:
            return CollectiveSample(sec * NS_PER_S + nanosec,
                                    *(_DOUBLE.unpack_from(data, o)[0] for o in _OFFSETS))
    return _decode_any(data)


def _decode_any(data: bytes) -> CollectiveSample:
    try:
        msg = deserialize_message(bytes(data), JointTrajectory)
    except Exception as exc:  # rclpy raises a bare RuntimeError-like error on bad CDR
        raise MessageContractError(f"{TOPIC}: cannot deserialize {MSG_TYPE}: {exc}") from None
    return from_message(msg)


_STAMP, _DOUBLE = struct.Struct("<iI"), struct.Struct("<d")
_LENGTH, _OFFSETS, _SPANS = _fixed_layout()
