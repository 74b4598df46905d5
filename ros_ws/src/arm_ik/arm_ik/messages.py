"""Conversions between the IK's numpy results and common_interfaces messages (no rclpy).

Topics (SPEC section 10): ``/arm/joint_states`` (sensor_msgs/JointState: q, qd),
``/arm/joint_kinematics`` (trajectory_msgs/JointTrajectory, one point: q, qd, qdd), both with
the input sample's stamp; ``/arm/muscles/markers`` (visualization_msgs/MarkerArray: bones and
muscle lines, world frame ``cockpit``); ``/diagnostics`` (diagnostic_msgs/DiagnosticArray).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

#: Frame id of the cockpit (world) frame in every message.
WORLD_FRAME = "cockpit"


def stamp_from_ns(ns: int) -> Time:
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def ns_from_stamp(stamp: Time) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def joint_state(stamp_ns: int, names: Sequence[str], q: np.ndarray, qd: np.ndarray) -> JointState:
    msg = JointState()
    msg.header.stamp = stamp_from_ns(stamp_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.name = list(names)
    msg.position = [float(x) for x in q]
    msg.velocity = [float(x) for x in qd]
    return msg


def joint_kinematics(stamp_ns: int, names: Sequence[str], q: np.ndarray, qd: np.ndarray,
                     qdd: np.ndarray) -> JointTrajectory:
    msg = JointTrajectory()
    msg.header.stamp = stamp_from_ns(stamp_ns)
    msg.header.frame_id = WORLD_FRAME
    msg.joint_names = list(names)
    point = JointTrajectoryPoint()
    point.positions = [float(x) for x in q]
    point.velocities = [float(x) for x in qd]
    point.accelerations = [float(x) for x in qdd]
    msg.points = [point]
    return msg


def kinematics_arrays(msg: JointTrajectory) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """(stamp ns, q, qd, qdd) of a /arm/joint_kinematics message."""
    p = msg.points[0]
    return (ns_from_stamp(msg.header.stamp), np.array(p.positions), np.array(p.velocities),
            np.array(p.accelerations))


def _colour(value: float) -> ColorRGBA:
    """Blue (short, l/L0 <= 0.6) through green (1.0) to red (long, >= 1.4)."""
    u = float(np.clip((value - 0.6) / 0.8, 0.0, 1.0))
    return ColorRGBA(r=max(0.0, 2 * u - 1), g=1.0 - abs(2 * u - 1), b=max(0.0, 1 - 2 * u), a=1.0)


def _points(xyz: np.ndarray) -> list[Point]:
    return [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in xyz]


def arm_markers(stamp_ns: int, body_origins: np.ndarray, joint_points: np.ndarray,
                muscle_points: np.ndarray, muscle_values: np.ndarray,
                namespace: str = "arm") -> MarkerArray:
    """Bones as one LINE_STRIP through ``joint_points`` (n, 3) and muscles as a LINE_LIST of
    ``muscle_points`` (25, 2, 3), each muscle coloured by ``muscle_values`` (l/L0 until
    activations exist)."""
    stamp = stamp_from_ns(stamp_ns)
    bones = Marker()
    bones.header.stamp, bones.header.frame_id = stamp, WORLD_FRAME
    bones.ns, bones.id, bones.type, bones.action = f"{namespace}/bones", 0, Marker.LINE_STRIP, Marker.ADD
    bones.scale.x = 0.015
    bones.color = ColorRGBA(r=0.9, g=0.9, b=0.85, a=1.0)
    bones.pose.orientation.w = 1.0
    bones.points = _points(joint_points)
    muscles = Marker()
    muscles.header.stamp, muscles.header.frame_id = stamp, WORLD_FRAME
    muscles.ns, muscles.id, muscles.type, muscles.action = f"{namespace}/muscles", 1, Marker.LINE_LIST, Marker.ADD
    muscles.scale.x = 0.004
    muscles.pose.orientation.w = 1.0
    muscles.points = _points(muscle_points.reshape(-1, 3))
    muscles.colors = [c for v in muscle_values for c in (_colour(v), _colour(v))]
    joints = Marker()
    joints.header.stamp, joints.header.frame_id = stamp, WORLD_FRAME
    joints.ns, joints.id, joints.type, joints.action = f"{namespace}/joints", 2, Marker.SPHERE_LIST, Marker.ADD
    joints.scale.x = joints.scale.y = joints.scale.z = 0.03
    joints.color = ColorRGBA(r=0.3, g=0.3, b=0.3, a=1.0)
    joints.pose.orientation.w = 1.0
    joints.points = _points(body_origins)
    return MarkerArray(markers=[bones, muscles, joints])


LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN,
          "ERROR": DiagnosticStatus.ERROR, "STALE": DiagnosticStatus.STALE}


def diagnostics(stamp_ns: int, name: str, hardware_id: str, level: str, message: str,
                values: dict[str, object]) -> DiagnosticArray:
    status = DiagnosticStatus()
    status.level = LEVELS[level]
    status.name = name
    status.message = message
    status.hardware_id = hardware_id
    status.values = [KeyValue(key=k, value=(f"{v:.3e}" if isinstance(v, float) else str(v)))
                     for k, v in values.items()]
    msg = DiagnosticArray()
    msg.header.stamp = stamp_from_ns(stamp_ns)
    msg.status = [status]
    return msg
