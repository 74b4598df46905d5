"""``/arm/muscles/markers`` (visualization_msgs/MarkerArray): bones and muscle lines.

Three markers in the cockpit frame: ``arm/bones`` (LINE_STRIP through the joint centres to
the grip), ``arm/muscles`` (LINE_LIST, one segment per muscle from origin to insertion,
coloured by a per-muscle value) and ``arm/joints`` (SPHERE_LIST at the body origins).
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from .codecs import wire
from .stamps import stamp_from_ns
from .topics import WORLD_FRAME


def colour(value: float, low: float = 0.6, high: float = 1.4) -> ColorRGBA:
    """Blue (``value`` <= low) through green (mid-way) to red (>= high); see :func:`colours`."""
    r, g, b, a = (float(c) for c in colours(np.array([value]), low, high)[0])
    return ColorRGBA(r=r, g=g, b=b, a=a)


def colours(values: np.ndarray, low: float = 0.6, high: float = 1.4) -> np.ndarray:
    """RGBA (n, 4), float32 as ColorRGBA holds it: blue (value <= low) through green
    (mid-way) to red (>= high)."""
    u = np.clip((np.asarray(values, dtype=float) - low) / (high - low), 0.0, 1.0)
    rgba = np.stack([np.maximum(0.0, 2 * u - 1), 1.0 - np.abs(2 * u - 1),
                     np.maximum(0.0, 1 - 2 * u), np.ones_like(u)], axis=-1)
    return rgba.astype(np.float32)


def _points(xyz: np.ndarray) -> list[Point]:
    return [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in xyz]


def _marker(stamp, namespace: str, ident: int, kind: int) -> Marker:
    m = Marker()
    m.header.stamp, m.header.frame_id = stamp, WORLD_FRAME
    m.ns, m.id, m.type, m.action = namespace, ident, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    return m


def arm_markers(stamp_ns: int, body_origins: np.ndarray, joint_points: np.ndarray,
                muscle_points: np.ndarray, muscle_values: np.ndarray, *, low: float = 0.6,
                high: float = 1.4, namespace: str = "arm") -> MarkerArray:
    """Bones through ``joint_points`` (n, 3) [m], muscles from ``muscle_points`` (25, 2, 3) [m]
    coloured by ``muscle_values`` (25,) on the scale ``low``..``high`` (l/L0 0.6..1.4 by
    default; activations 0..1 once they exist), joints at ``body_origins`` (k, 3) [m]."""
    stamp = stamp_from_ns(stamp_ns)
    bones = _marker(stamp, f"{namespace}/bones", 0, Marker.LINE_STRIP)
    bones.scale.x = 0.015
    bones.color = ColorRGBA(r=0.9, g=0.9, b=0.85, a=1.0)
    bones.points = _points(joint_points)
    muscles = _marker(stamp, f"{namespace}/muscles", 1, Marker.LINE_LIST)
    muscles.scale.x = 0.004
    muscles.points = _points(muscle_points.reshape(-1, 3))
    muscles.colors = [c for v in muscle_values for c in (colour(v, low, high),) * 2]
    joints = _marker(stamp, f"{namespace}/joints", 2, Marker.SPHERE_LIST)
    joints.scale.x = joints.scale.y = joints.scale.z = 0.03
    joints.color = ColorRGBA(r=0.3, g=0.3, b=0.3, a=1.0)
    joints.points = _points(body_origins)
    return MarkerArray(markers=[bones, muscles, joints])


_BONE_COLOUR = (0.9, 0.9, 0.85, 1.0)
_JOINT_COLOUR = (0.3, 0.3, 0.3, 1.0)
_IDENTITY_POSE = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)


def _write_marker(w: wire.Writer, stamp_ns: int, namespace: str, ident: int, kind: int,
                  scale, colour_rgba, points: np.ndarray, point_colours=None) -> None:
    """One visualization_msgs/Marker, ADD, identity pose, nothing else set (the defaults)."""
    w.header(stamp_ns, WORLD_FRAME)
    w.string(namespace)
    w.i32(ident)
    w.i32(kind)
    w.i32(Marker.ADD)
    w.block(_IDENTITY_POSE, "<f8")  # pose: position, orientation
    w.block(scale, "<f8")
    w.block(colour_rgba, "<f4")
    w.time(0)  # lifetime
    w.u8(0)  # frame_locked
    w.sequence(points, "<f8")
    w.sequence(np.zeros((0, 4)) if point_colours is None else point_colours, "<f4")
    w.string("")  # texture_resource
    w.header(0, "")  # texture: sensor_msgs/CompressedImage
    w.string("")
    w.u32(0)
    w.u32(0)  # uv_coordinates
    w.string("")  # text
    w.string("")  # mesh_resource
    w.string("")  # mesh_file: filename, data
    w.u32(0)
    w.u8(0)  # mesh_use_embedded_materials


def encode_arm_markers(stamp_ns: int, body_origins: np.ndarray, joint_points: np.ndarray,
                       muscle_points: np.ndarray, muscle_values: np.ndarray, *,
                       low: float = 0.6, high: float = 1.4, namespace: str = "arm") -> bytes:
    """Canonical CDR of :func:`arm_markers` with the same arguments, written directly (the
    message objects and their serialization cost about 1 ms per array; tests compare bytes)."""
    w = wire.Writer()
    w.u32(3)
    _write_marker(w, stamp_ns, f"{namespace}/bones", 0, Marker.LINE_STRIP,
                  (0.015, 0.0, 0.0), _BONE_COLOUR, joint_points)
    _write_marker(w, stamp_ns, f"{namespace}/muscles", 1, Marker.LINE_LIST,
                  (0.004, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0), muscle_points.reshape(-1, 3),
                  np.repeat(colours(muscle_values, low, high), 2, axis=0))
    _write_marker(w, stamp_ns, f"{namespace}/joints", 2, Marker.SPHERE_LIST,
                  (0.03, 0.03, 0.03), _JOINT_COLOUR, body_origins)
    return w.bytes()
