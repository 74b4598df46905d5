"""robot_state_publisher's computation (arm_rostools.state_publisher): the TF chain of a URDF for a
JointState, checked against the arm model's own kinematics, against closed forms for every
joint type, and against the markers' cockpit frame; and its one-line errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arm_model import ArmModel
from arm_model.rotations import rot_x, rot_y, rot_z
from arm_model.seat import seated_arm
from arm_model.urdf import link_names
from arm_rostools.errors import RosToolsError
from arm_rostools.state_publisher import (
    ROBOT_DESCRIPTION,
    ROBOT_DESCRIPTION_TYPE,
    KinematicTree,
    UrdfError,
    attach_under,
    fixed_transforms,
    moving_transforms,
    quaternion_from_rpy,
    robot_description,
)

BODIES = ("trunk", "humerus", "ulna", "radius", "hand")


def _matrix(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w), written out (not the code's)."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _homogeneous(msg) -> np.ndarray:
    t, r = msg.transform.translation, msg.transform.rotation
    out = np.eye(4)
    out[:3, :3] = _matrix((r.x, r.y, r.z, r.w))
    out[:3, 3] = (t.x, t.y, t.z)
    return out


def _compose(messages, root: str) -> dict[str, np.ndarray]:
    """{frame: 4x4 pose in ``root``} from TransformStamped messages, as a TF listener chains
    them (each child's transform from its ``header.frame_id``)."""
    parent = {m.child_frame_id: m for m in messages}
    assert len(parent) == len(messages), "a frame with two parents"
    poses = {root: np.eye(4)}

    def pose(frame: str) -> np.ndarray:
        if frame not in poses:
            msg = parent[frame]
            poses[frame] = pose(msg.header.frame_id) @ _homogeneous(msg)
        return poses[frame]

    for frame in parent:
        pose(frame)
    return poses


def _postures(model: ArmModel, n: int, seed: int) -> np.ndarray:
    lim = model.joint_limits
    rng = np.random.default_rng(seed)
    return np.vstack([lim[:, 0], lim[:, 1], np.zeros(7), rng.uniform(lim[:, 0], lim[:, 1],
                                                                      (n, 7))])


# --------------------------------------------------------------------------- the arm
MODELS = {
    "seated_left_10deg": seated_arm("collective_pilot", "left", 10.0),
    "seated_right_0deg": seated_arm("collective_pilot", "right", 0.0),
    "placed_right_thesis": ArmModel.preset(
        "thesis_reference", "right", shoulder=[-0.2, 0.1, 0.9],
        trunk_rotation=rot_z(0.4) @ rot_x(-0.3) @ rot_y(0.2)),
}


@pytest.mark.parametrize("key", sorted(MODELS))
def test_the_tf_chain_of_the_arm_urdf_is_the_model_kinematics(key):
    """For each posture, /tf_static + /tf composed from the world (a TF listener's view) give
    every body frame of ArmModel.body_poses and the grip of ArmModel.hand_pose to 1e-12."""
    model = MODELS[key]
    tree = KinematicTree.from_urdf(model.to_urdf())
    assert tree.root == "world"
    assert [j.name for j in tree.moving_joints] == [
        "shoulder_extension", "shoulder_adduction", "shoulder_external_rotation",
        "elbow_extension", "forearm_pronation", "wrist_ulnar_deviation", "wrist_extension"]
    assert {j.name for j in tree.moving_joints} == set(model.joint_names)
    static = fixed_transforms(tree)
    names = link_names(model.side)
    for k, q in enumerate(_postures(model, 20, seed=7)):
        dynamic = moving_transforms(tree, 1000 + k, model.joint_names, q)
        assert len(dynamic) == 7
        poses = _compose(static + dynamic, "world")
        origins, rotations = model.body_poses(q)
        for i, body in enumerate(BODIES):
            pose = poses[names[body]]
            np.testing.assert_allclose(pose[:3, 3], origins[i], rtol=0, atol=1e-12)
            np.testing.assert_allclose(pose[:3, :3], rotations[i], rtol=0, atol=1e-12)
        grip, hand = model.hand_pose(q)
        np.testing.assert_allclose(poses[names["grip"]][:3, 3], grip, rtol=0, atol=1e-12)
        np.testing.assert_allclose(poses[names["grip"]][:3, :3], hand, rtol=0, atol=1e-12)


def test_the_arm_under_the_cockpit_frame_meets_the_markers():
    """The run's arm (seated_arm from the run settings, as the dynamics stage places it for
    /arm/muscles/markers) hung under the markers' frame: the TF frames of shoulder, elbow,
    wrist and grip in the cockpit frame are the marker bone points (ArmModel.skeleton)."""
    from arm_bringup.stages import settings
    from arm_pipeline.topics import WORLD_FRAME

    s = settings()
    model = seated_arm(s["preset"], s["side"], s["trunk_pitch_deg"])
    urdf = attach_under(model.to_urdf(), WORLD_FRAME)
    tree = KinematicTree.from_urdf(urdf)
    assert tree.root == WORLD_FRAME
    names = link_names(model.side)
    mirror = np.diag([1.0, -1.0, 1.0]) if model.side == "left" else np.eye(3)
    wrist_in_hand = mirror @ [0.0, -model.params.axis_offset, 0.0]
    for q in _postures(model, 10, seed=3):
        poses = _compose(fixed_transforms(tree) + moving_transforms(
            tree, 0, model.joint_names, q), WORLD_FRAME)
        _, bones = model.skeleton(q)
        # shoulder, elbow and grip: the marker bone points
        for role, point in zip(("humerus", "ulna", "grip"), bones[[0, 1, 3]]):
            np.testing.assert_allclose(poses[names[role]][:3, 3], point, rtol=0, atol=1e-12)
        # the wrist: the marker's bone point, and the model's hand frame
        origins, rotations = model.body_poses(q)
        np.testing.assert_allclose(poses[names["hand_pivot"]][:3, 3],
                                   origins[4] + rotations[4] @ wrist_in_hand, rtol=0, atol=1e-12)
        np.testing.assert_allclose(poses[names["hand_pivot"]][:3, 3], bones[2], rtol=0,
                                   atol=1e-12)
    # the added joint is the identity from the cockpit to the URDF's world
    first = fixed_transforms(tree)[0]
    assert (first.header.frame_id, first.child_frame_id) == (WORLD_FRAME, "world")
    np.testing.assert_array_equal(_homogeneous(first), np.eye(4))
    # and nothing else of the text changed
    assert urdf.startswith(model.to_urdf().removesuffix("</robot>\n"))


# --------------------------------------------------------------------------- closed forms
ANALYTIC = """<?xml version="1.0"?>
<robot name="toy">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <link name="e"/>
  <joint name="spin" type="continuous">
    <parent link="base"/><child link="a"/>
    <origin xyz="1 2 3"/>
    <axis xyz="0 0 2"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="a"/><child link="b"/>
    <origin xyz="0.5 0 0" rpy="0 0 1.5707963267948966"/>
    <limit lower="0" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="bolt" type="fixed">
    <parent link="b"/><child link="c"/>
    <origin xyz="0 0 0.25" rpy="0.1 0.2 0.3"/>
  </joint>
  <joint name="hinge" type="revolute">
    <parent link="base"/><child link="d"/>
    <origin rpy="0.3 -0.4 0.5"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="follower" type="revolute">
    <parent link="d"/><child link="e"/>
    <axis xyz="1 0 0"/>
    <mimic joint="hinge" multiplier="2" offset="0.1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def _by_child(messages):
    return {m.child_frame_id: m for m in messages}


def test_each_joint_type_against_its_closed_form():
    tree = KinematicTree.from_urdf(ANALYTIC)
    assert tree.root == "base" and tree.name == "toy"
    # breadth first from the root: base's joints in document order, then their children's
    assert [j.name for j in tree.joints] == ["spin", "hinge", "slide", "follower", "bolt"]
    q_spin, q_slide, q_hinge = 0.7, 0.3, -0.45
    out = _by_child(moving_transforms(
        tree, 0, ["slide", "hinge", "bolt", "unknown", "spin"], [q_slide, q_hinge, 9.0, 9.0,
                                                               q_spin]))
    assert set(out) == {"a", "b", "d", "e"}  # fixed and unknown names set nothing
    # continuous about z (the axis 0 0 2 normalised): Rz(q), origin translation only
    np.testing.assert_allclose(_homogeneous(out["a"])[:3, :3], rot_z(q_spin), atol=1e-15)
    np.testing.assert_array_equal(_homogeneous(out["a"])[:3, 3], [1, 2, 3])
    # prismatic along the default axis x of the joint frame, turned by the origin's yaw of 90 deg
    np.testing.assert_allclose(_homogeneous(out["b"])[:3, 3], [0.5, q_slide, 0], atol=1e-15)
    np.testing.assert_allclose(_homogeneous(out["b"])[:3, :3], rot_z(math.pi / 2), atol=1e-15)
    # revolute: origin Rz(yaw) Ry(pitch) Rx(roll), then Ry(q)
    np.testing.assert_allclose(_homogeneous(out["d"])[:3, :3],
                               rot_z(0.5) @ rot_y(-0.4) @ rot_x(0.3) @ rot_y(q_hinge), atol=1e-15)
    # mimic: q = 2 q_hinge + 0.1 about x
    np.testing.assert_allclose(_homogeneous(out["e"])[:3, :3], rot_x(2 * q_hinge + 0.1),
                               atol=1e-15)
    # a mimic joint named in the message keeps its own position
    own = _by_child(moving_transforms(tree, 0, ["hinge", "follower"], [q_hinge, -1.0]))
    np.testing.assert_allclose(_homogeneous(own["e"])[:3, :3], rot_x(-1.0), atol=1e-15)
    # without its leader a mimic joint gets no transform, and neither do unnamed joints
    assert set(_by_child(moving_transforms(tree, 0, ["spin"], [0.0]))) == {"a"}
    # the fixed joint: translation and rpy as written
    (bolt,) = fixed_transforms(tree)
    np.testing.assert_allclose(_homogeneous(bolt)[:3, :3],
                               rot_z(0.3) @ rot_y(0.2) @ rot_x(0.1), atol=1e-15)
    np.testing.assert_array_equal(_homogeneous(bolt)[:3, 3], [0, 0, 0.25])


@pytest.mark.parametrize("rpy", [(0.0, 0.0, 0.0), (0.3, -1.2, 2.9), (-3.0, 1.5707963, 0.4),
                                 (1.0, -1.5707963267948966, -2.0)])
def test_rpy_quaternions_are_the_urdf_rotation(rpy):
    q = quaternion_from_rpy(*rpy)
    assert abs(np.linalg.norm(q) - 1.0) < 1e-15
    np.testing.assert_allclose(_matrix(q), rot_z(rpy[2]) @ rot_y(rpy[1]) @ rot_x(rpy[0]),
                               atol=1e-15)


def test_stamps_frames_and_the_messages_survive_cdr():
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import String

    from arm_rostools.cdr import serialize

    tree = KinematicTree.from_urdf(ANALYTIC)
    stamp_ns = 1_234_567_890_123
    moving = moving_transforms(tree, stamp_ns, ["spin", "hinge"], [0.25, -0.5])
    assert [(m.header.frame_id, m.child_frame_id) for m in moving] == [
        ("base", "a"), ("base", "d"), ("d", "e")]
    for m in moving:
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == (1234, 567_890_123)
        assert deserialize_message(serialize(m), TransformStamped) == m
    (static,) = fixed_transforms(tree)
    assert (static.header.stamp.sec, static.header.stamp.nanosec) == (0, 0)
    assert (static.header.frame_id, static.child_frame_id) == ("b", "c")
    description = robot_description(ANALYTIC)
    assert deserialize_message(serialize(description), String).data == ANALYTIC
    assert (ROBOT_DESCRIPTION, ROBOT_DESCRIPTION_TYPE) == ("/robot_description",
                                                           "std_msgs/msg/String")


# --------------------------------------------------------------------------- errors
def _robot(body: str) -> str:
    return f'<robot name="r">{body}</robot>'


_TWO = '<link name="p"/><link name="c"/>'
BAD = {
    "not xml": "<robot",
    "not a robot": "<model/>",
    "floating": _robot(_TWO + '<joint name="j" type="floating"><parent link="p"/>'
                              '<child link="c"/></joint>'),
    "two roots": _robot(_TWO),
    "unknown link": _robot(_TWO + '<joint name="j" type="fixed"><parent link="p"/>'
                                  '<child link="x"/></joint>'),
    "two parents": _robot(
        _TWO + '<link name="q"/>'
        '<joint name="j" type="fixed"><parent link="p"/><child link="c"/></joint>'
        '<joint name="k" type="fixed"><parent link="q"/><child link="c"/></joint>'),
    "cycle": _robot(_TWO + '<link name="r0"/>'
                    '<joint name="j" type="fixed"><parent link="p"/><child link="c"/></joint>'
                    '<joint name="k" type="fixed"><parent link="c"/><child link="p"/></joint>'),
    "zero axis": _robot(_TWO + '<joint name="j" type="revolute"><parent link="p"/>'
                               '<child link="c"/><axis xyz="0 0 0"/></joint>'),
    "bad origin": _robot(_TWO + '<joint name="j" type="fixed"><parent link="p"/>'
                                '<child link="c"/><origin xyz="1 2"/></joint>'),
    "duplicate joint": _robot(_TWO + '<link name="d"/>'
                              '<joint name="j" type="fixed"><parent link="p"/><child link="c"/>'
                              '</joint><joint name="j" type="fixed"><parent link="c"/>'
                              '<child link="d"/></joint>'),
    "mimic unknown": _robot(_TWO + '<joint name="j" type="revolute"><parent link="p"/>'
                                   '<child link="c"/><mimic joint="nope"/></joint>'),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_unsupported_urdfs_are_one_line_errors(case):
    with pytest.raises(UrdfError) as err:
        KinematicTree.from_urdf(BAD[case])
    assert isinstance(err.value, RosToolsError)
    assert "\n" not in str(err.value) and str(err.value)


def test_a_jointstate_with_unequal_lengths_and_a_taken_frame_are_errors():
    tree = KinematicTree.from_urdf(ANALYTIC)
    with pytest.raises(UrdfError, match="2 name"):
        moving_transforms(tree, 0, ["spin", "hinge"], [0.1])
    with pytest.raises(UrdfError, match="already has a link 'b'"):
        attach_under(ANALYTIC, "b")
    assert KinematicTree.from_urdf(attach_under(ANALYTIC, "cockpit")).root == "cockpit"
