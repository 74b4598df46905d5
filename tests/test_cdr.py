"""Canonical CDR (arm_rostools.cdr): the bytes rclpy writes with every alignment gap zeroed
and the tail cut, checked against an independent serializer (rosbags) on messages that
exercise every layout rule: nested messages, sequences of messages, strings and string
sequences, fixed arrays, empty sequences, 1/2/4/8-byte alignment."""

from __future__ import annotations

import pytest
from rclpy.serialization import deserialize_message

from arm_rostools.cdr import CdrLayoutError, canonical, serialize
from arm_rostools.msgtypes import type_name_of


def _messages():
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import Point
    from sensor_msgs.msg import CameraInfo, Imu, JointState
    from std_msgs.msg import ColorRGBA, Empty, Float64MultiArray, MultiArrayDimension, String
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    from visualization_msgs.msg import Marker, MarkerArray

    js = JointState(name=["a", "bc", "def"], position=[1.0, 2.0, 3.0], velocity=[0.5],
                    effort=[])
    js.header.stamp = Time(sec=3, nanosec=7)
    js.header.frame_id = "cockpit"
    jt = JointTrajectory(joint_names=["collective"], points=[
        JointTrajectoryPoint(positions=[0.3], velocities=[-1e-3], accelerations=[9.8]),
        JointTrajectoryPoint(positions=[], effort=[1.0, 2.0])])
    status = DiagnosticStatus(level=DiagnosticStatus.WARN, name="x", message="odd length",
                              hardware_id="h", values=[KeyValue(key="k", value="v" * 5)])
    marker = Marker(ns="arm/muscles", id=1, type=Marker.LINE_LIST, text="t",
                    points=[Point(x=1.0, y=2.0, z=3.0)] * 3,
                    colors=[ColorRGBA(r=1.0, g=0.5, b=0.0, a=1.0)] * 3)
    array = Float64MultiArray(data=[float(i) for i in range(36)])
    array.layout.dim = [MultiArrayDimension(label="rows", size=6, stride=36),
                        MultiArrayDimension(label="cols", size=6, stride=6)]
    camera = CameraInfo(distortion_model="plumb_bob", d=[0.1] * 5)
    return [js, jt, DiagnosticArray(status=[status, DiagnosticStatus()]),
            MarkerArray(markers=[marker, Marker()]), array, Imu(), camera, String(data="é"),
            Empty()]


@pytest.mark.parametrize("msg", _messages(), ids=lambda m: type(m).__name__)
def test_canonical_bytes_equal_an_independent_serializer(msg):
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    name = type_name_of(type(msg))
    ours = serialize(msg)
    theirs = store.serialize_cdr(store.deserialize_cdr(ours, name), name)
    assert ours == bytes(theirs)
    assert deserialize_message(ours, type(msg)) == msg
    assert canonical(ours, type(msg)) == ours  # idempotent


def test_garbage_in_padding_and_tail_is_removed():
    from sensor_msgs.msg import JointState

    msg = _messages()[0]
    clean = serialize(msg)

    def poisoned(positions) -> bytes:
        out = bytearray(clean)
        for i in positions:
            out[i] = 0xAB
        return bytes(out)

    def restored(i: int) -> bool:
        try:
            return canonical(poisoned([i]), JointState) == clean
        except CdrLayoutError:  # a poisoned length: not a gap
            return False

    gaps = [i for i in range(4, len(clean)) if restored(i)]
    # "a\0" leaves 2 gap bytes before the next length, "bc\0" 1: padding exists and is found
    assert len(gaps) >= 3 and all(clean[i] == 0 for i in gaps)
    assert canonical(poisoned(gaps) + b"\x55" * 3, JointState) == clean  # gaps zeroed, tail cut
    assert deserialize_message(poisoned(gaps), JointState) == msg  # they really are padding


def test_layout_errors():
    from trajectory_msgs.msg import JointTrajectory

    data = serialize(_messages()[1])
    with pytest.raises(CdrLayoutError, match="truncated"):
        canonical(data[:30], JointTrajectory)
    with pytest.raises(CdrLayoutError, match="encapsulation"):
        canonical(b"\x07\x01\x00\x00" + data[4:], JointTrajectory)
