"""``/inceptor/collective`` messages: trajectory_msgs/JointTrajectory with one point.

The message for one sample of a :class:`~arm_bringup.logs.CollectiveTrace`:

- ``header.stamp`` = the sample time (log time), ``header.frame_id`` = ``""``;
- ``joint_names`` = ``["collective"]``;
- ``points`` = one JointTrajectoryPoint with ``positions = [angle]`` (lever angle above horizontal,
  rad), ``velocities = [rate]`` (rad/s), ``accelerations = [acceleration]`` (rad/s^2),
  ``effort = []`` and ``time_from_start = 0``.

Serialization is CDR through ``rclpy.serialization`` (the bytes a publisher sends and rosbag2
stores). rclpy (Fast CDR) leaves the alignment padding bytes, and the tail it pads the buffer
with, uninitialised: two serializations of one message can differ in those bytes (and they can
carry stale memory). :func:`serialize_collective` therefore writes canonical bytes
(:func:`arm_bringup.cdr.canonical`: padding zeroed, tail cut), so the bytes are a function of
the sample alone: an import is reproducible byte for byte, and decodes exactly as rclpy's own.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Iterator

import numpy as np
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from . import cdr
from .errors import CollectiveMessageError
from .logs import CollectiveTrace

TOPIC = "/inceptor/collective"
MSG_TYPE = "trajectory_msgs/msg/JointTrajectory"
JOINT_NAME = "collective"

__all__ = ["JOINT_NAME", "MSG_TYPE", "TOPIC", "CollectiveSample", "deserialize_collective",
           "from_joint_trajectory", "samples_to_trace", "serialize_collective",
           "to_joint_trajectory", "trace_messages"]

_NS = 1_000_000_000


@dataclass(frozen=True)
class CollectiveSample:
    """One sample: stamp [ns], angle [rad], rate [rad/s], acceleration [rad/s^2]."""

    stamp_ns: int
    angle: float
    rate: float
    acceleration: float


def to_joint_trajectory(stamp_ns: int, angle: float, rate: float,
                        acceleration: float) -> JointTrajectory:
    """The documented one-point JointTrajectory for a sample (see the module docstring)."""
    stamp_ns = int(stamp_ns)
    if stamp_ns < 0:
        raise CollectiveMessageError(f"negative stamp {stamp_ns} ns")
    msg = JointTrajectory()
    msg.header.stamp.sec = stamp_ns // _NS
    msg.header.stamp.nanosec = stamp_ns % _NS
    msg.joint_names = [JOINT_NAME]
    msg.points = [JointTrajectoryPoint(positions=[float(angle)], velocities=[float(rate)],
                                       accelerations=[float(acceleration)])]
    return msg


def from_joint_trajectory(msg: JointTrajectory) -> CollectiveSample:
    """Inverse of :func:`to_joint_trajectory`; raises CollectiveMessageError for another shape."""
    if list(msg.joint_names) != [JOINT_NAME]:
        raise CollectiveMessageError(f"{TOPIC}: joint_names {list(msg.joint_names)!r}, "
                                     f"expected [{JOINT_NAME!r}]")
    if len(msg.points) != 1:
        raise CollectiveMessageError(f"{TOPIC}: {len(msg.points)} trajectory points, expected 1")
    p = msg.points[0]
    for field in ("positions", "velocities", "accelerations"):
        if len(getattr(p, field)) != 1:
            raise CollectiveMessageError(f"{TOPIC}: point.{field} has "
                                         f"{len(getattr(p, field))} values, expected 1")
    stamp = msg.header.stamp
    return CollectiveSample(stamp_ns=stamp.sec * _NS + stamp.nanosec, angle=float(p.positions[0]),
                            rate=float(p.velocities[0]), acceleration=float(p.accelerations[0]))


def serialize_collective(stamp_ns: int, angle: float, rate: float, acceleration: float) -> bytes:
    """CDR bytes of :func:`to_joint_trajectory` (rclpy serialization, padding zeroed)."""
    return cdr.serialize(to_joint_trajectory(stamp_ns, angle, rate, acceleration))


def deserialize_collective(data: bytes) -> CollectiveSample:
    """Sample from CDR bytes of a collective JointTrajectory."""
    try:
        msg = deserialize_message(bytes(data), JointTrajectory)
    except Exception as exc:  # rclpy raises a bare RuntimeError-like error on bad CDR
        raise CollectiveMessageError(f"{TOPIC}: cannot deserialize {MSG_TYPE}: {exc}") from None
    return from_joint_trajectory(msg)


def trace_messages(trace: CollectiveTrace) -> Iterator[tuple[int, bytes]]:
    """``(stamp_ns, serialized JointTrajectory)`` for every sample of ``trace``, in time order."""
    stamps = trace.stamps_ns
    for k in range(len(trace)):
        yield int(stamps[k]), serialize_collective(stamps[k], trace.angle[k], trace.rate[k],
                                                   trace.acceleration[k])


def samples_to_trace(samples: Iterable[CollectiveSample],
                     source: dict[str, str] | None = None) -> CollectiveTrace:
    """Arrays back from samples (e.g. read from a bag); no airframe data."""
    s = list(samples)
    return CollectiveTrace(
        t=np.array([x.stamp_ns for x in s], dtype=np.int64) / 1e9,
        angle=np.array([x.angle for x in s], dtype=float),
        rate=np.array([x.rate for x in s], dtype=float),
        acceleration=np.array([x.acceleration for x in s], dtype=float),
        source=dict(source or {}))
