"""URDF export (arm_model.urdf): structure, inertials, limits, and forward kinematics and mass
matrix recomputed from the parsed XML alone against the model."""

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from arm_model import ArmModel
from arm_model.rotations import rot_x, rot_y, rot_z
from arm_model.rotations import rpy_from_matrix as rpy_from_rotation
from arm_model.urdf import JOINT_EFFORT, JOINT_VELOCITY, to_urdf

S = np.diag([1.0, -1.0, 1.0])
BODIES = ("trunk", "humerus", "ulna", "radius", "hand")
MASSLESS = ("shoulder_cardan_1", "shoulder_cardan_2", "radius_pivot", "wrist_cardan",
            "hand_pivot")
CHAIN = ("shoulder_extension", "shoulder_adduction", "shoulder_external_rotation",
         "elbow_extension", "forearm_pronation", "wrist_ulnar_deviation", "wrist_extension")
STANDARD_TAGS = {"robot", "material", "color", "link", "inertial", "origin", "mass", "inertia",
                 "visual", "geometry", "cylinder", "box", "joint", "parent", "child", "axis",
                 "limit"}


def _models():
    return {
        "right": ArmModel.preset("collective_pilot", "right"),
        "left": ArmModel.preset("collective_pilot", "left"),
        "left_placed": ArmModel.preset("collective_pilot", "left", shoulder=[0.1, 0.3, 0.5],
                                       trunk_rotation=rot_y(0.17)),
        "right_placed": ArmModel.preset("thesis_reference", "right", shoulder=[-0.2, 0.1, 0.9],
                                        trunk_rotation=rot_z(0.4) @ rot_x(-0.3) @ rot_y(0.2)),
    }


MODELS = _models()


@pytest.fixture(params=sorted(MODELS))
def model(request):
    return MODELS[request.param]


# --------------------------------------------------------------------------- a small URDF reader
def _floats(text):
    return np.array([float(v) for v in text.split()])


def _origin(element):
    """4x4 transform of an <origin> child of ``element`` (identity if absent)."""
    t = np.eye(4)
    o = element.find("origin")
    if o is not None:
        roll, pitch, yaw = _floats(o.get("rpy", "0 0 0"))
        t[:3, :3] = rot_z(yaw) @ rot_y(pitch) @ rot_x(roll)
        t[:3, 3] = _floats(o.get("xyz", "0 0 0"))
    return t


def _axis_angle(axis, angle):
    a = np.asarray(axis) / np.linalg.norm(axis)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    t = np.eye(4)
    t[:3, :3] = np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)
    return t


class Urdf:
    """The parts of a URDF the tests need, read with xml.etree only."""

    def __init__(self, text):
        self.root = ET.fromstring(text)
        self.links = {e.get("name"): e for e in self.root.findall("link")}
        self.joints = {e.get("name"): e for e in self.root.findall("joint")}
        self.parent_joint = {j.find("child").get("link"): j for j in self.joints.values()}
        roots = [name for name in self.links if name not in self.parent_joint]
        assert len(roots) == 1, roots
        self.base = roots[0]

    def joint_chain(self, link):
        """Joints from the root to ``link``."""
        chain = []
        while link != self.base:
            j = self.parent_joint[link]
            chain.append(j)
            link = j.find("parent").get("link")
        return chain[::-1]

    def pose(self, link, q_by_name):
        """World transform of ``link`` for joint values {name: angle}."""
        t = np.eye(4)
        for j in self.joint_chain(link):
            t = t @ _origin(j)
            if j.get("type") == "revolute":
                t = t @ _axis_angle(_floats(j.find("axis").get("xyz")), q_by_name[j.get("name")])
        return t

    def revolute_frames(self, q_by_name):
        """{joint name: (world axis, world anchor)} of the revolute joints."""
        out = {}
        for name, j in self.joints.items():
            if j.get("type") != "revolute":
                continue
            parent = j.find("parent").get("link")
            t = self.pose(parent, q_by_name) @ _origin(j)
            axis = _floats(j.find("axis").get("xyz"))
            out[name] = (t[:3, :3] @ axis / np.linalg.norm(axis), t[:3, 3])
        return out

    def inertial(self, link):
        e = self.links[link].find("inertial")
        if e is None:
            return None
        i = e.find("inertia").attrib
        tensor = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]],
                           [i["ixz"], i["iyz"], i["izz"]]], dtype=float)
        return float(e.find("mass").get("value")), _origin(e), tensor


def _parse(m):
    return Urdf(m.to_urdf())


def _random_q(m, rng):
    lim = m.joint_limits
    return rng.uniform(lim[:, 0], lim[:, 1])


# --------------------------------------------------------------------------- structure
def test_well_formed_tree_with_world_root(model):
    text = model.to_urdf()
    assert text == to_urdf(model)
    assert text.startswith('<?xml version="1.0"?>')
    u = Urdf(text)
    assert u.root.tag == "robot" and u.root.get("name") == f"{model.name}_{model.side}_arm"
    assert u.base == "world"
    assert len(u.links) == len(u.root.findall("link")), "duplicate link names"
    assert len(u.joints) == len(u.root.findall("joint")), "duplicate joint names"
    children = [j.find("child").get("link") for j in u.joints.values()]
    assert len(children) == len(set(children)), "a link with two parents"
    assert len(u.joints) == len(u.links) - 1
    for j in u.joints.values():
        assert j.find("parent").get("link") in u.links
        assert j.find("child").get("link") in u.links
    for name in u.links:  # every link reaches the root without a cycle
        assert len(u.joint_chain(name)) <= len(u.joints)
    tags = {e.tag for e in u.root.iter()}
    assert tags <= STANDARD_TAGS, tags - STANDARD_TAGS


def test_link_and_joint_names(model):
    u = _parse(model)
    side = model.side
    expected_links = {"world"} | {f"{side}_{n}" for n in BODIES + MASSLESS + ("grip",)}
    assert set(u.links) == expected_links
    revolute = [n for n, j in u.joints.items() if j.get("type") == "revolute"]
    fixed = [n for n, j in u.joints.items() if j.get("type") == "fixed"]
    assert set(revolute) == set(model.joint_names) and len(revolute) == 7
    assert len(fixed) == len(u.joints) - 7
    chain = [j.get("name") for j in u.joint_chain(f"{side}_grip") if j.get("type") == "revolute"]
    assert chain == list(CHAIN)
    assert [j.get("name") for j in u.joint_chain(f"{side}_trunk")] == [f"{side}_trunk_fixed"]
    assert u.parent_joint[f"{side}_grip"].find("parent").get("link") == f"{side}_hand"


def test_joint_axes(model):
    u = _parse(model)
    p = model.params
    d, lf = p.axis_offset, p.forearm_length
    pron = -np.array([lf, 2.0 * d, 0.0]) / np.hypot(lf, 2.0 * d)
    right = {"shoulder_external_rotation": [1, 0, 0], "shoulder_extension": [0, 1, 0],
             "shoulder_adduction": [0, 0, 1], "elbow_extension": [0, 1, 0],
             "forearm_pronation": pron, "wrist_ulnar_deviation": [0, 0, 1],
             "wrist_extension": [0, 1, 0]}
    for name, a in right.items():
        a = np.asarray(a, dtype=float)
        expected = -S @ a if model.side == "left" else a
        axis = _floats(u.joints[name].find("axis").get("xyz"))
        np.testing.assert_allclose(axis, expected, rtol=0, atol=1e-15, err_msg=name)
    if model.side == "left":  # the pseudo-vector flips: q1, q3, q6 about -x, -z, -z
        assert _floats(u.joints["shoulder_external_rotation"].find("axis").get("xyz"))[0] == -1
        assert _floats(u.joints["shoulder_adduction"].find("axis").get("xyz"))[2] == -1
    # The pronation joint sits at the radial head, ulna-frame (0, -d, 0) (mirrored: (0, d, 0)).
    xyz = _floats(u.joints["forearm_pronation"].find("origin").get("xyz"))
    assert list(xyz) == [0.0, d if model.side == "left" else -d, 0.0]


def test_joint_limits(model):
    u = _parse(model)
    lim = model.joint_limits
    for i, name in enumerate(model.joint_names):
        e = u.joints[name].find("limit")
        assert float(e.get("lower")) == lim[i, 0], name
        assert float(e.get("upper")) == lim[i, 1], name
        assert float(e.get("effort")) == JOINT_EFFORT[name] > 0
        assert float(e.get("velocity")) == JOINT_VELOCITY > 0
    for name, j in u.joints.items():
        if j.get("type") == "fixed":
            assert j.find("limit") is None and j.find("axis") is None, name


def test_inertials_equal_model_parameters(model):
    u = _parse(model)
    p = model.params
    mirror = S if model.side == "left" else np.eye(3)
    for b, body in enumerate(BODIES[1:]):
        mass, origin, tensor = u.inertial(f"{model.side}_{body}")
        assert mass == p.mass[b]
        assert np.array_equal(origin[:3, 3], mirror @ p.com[b]), body
        assert np.array_equal(origin[:3, :3], np.eye(3)), body
        assert np.array_equal(tensor, np.diag(p.inertia[b])), body
    for name in ("world", "trunk", "grip") + MASSLESS:
        link = name if name == "world" else f"{model.side}_{name}"
        assert u.inertial(link) is None, link
    total = sum(u.inertial(f"{model.side}_{b}")[0] for b in BODIES[1:])
    assert total == pytest.approx(p.mass.sum(), rel=1e-15)


# --------------------------------------------------------------------------- kinematics
def test_forward_kinematics_matches_model(model):
    u = _parse(model)
    rng = np.random.default_rng(12345)
    for _ in range(20):
        q = _random_q(model, rng)
        q_by_name = dict(zip(model.joint_names, q))
        origins, rotations = model.body_poses(q)
        for b, body in enumerate(BODIES):
            t = u.pose(f"{model.side}_{body}", q_by_name)
            np.testing.assert_allclose(t[:3, 3], origins[b], rtol=0, atol=1e-12, err_msg=body)
            np.testing.assert_allclose(t[:3, :3], rotations[b], rtol=0, atol=1e-12, err_msg=body)
        grip, rot = model.hand_pose(q)
        t = u.pose(f"{model.side}_grip", q_by_name)
        np.testing.assert_allclose(t[:3, 3], grip, rtol=0, atol=1e-12)
        np.testing.assert_allclose(t[:3, :3], rot, rtol=0, atol=1e-12)


def test_base_transform_is_shoulder_and_trunk(model):
    u = _parse(model)
    t = u.pose(f"{model.side}_trunk", {})
    np.testing.assert_allclose(t[:3, 3], model.shoulder, rtol=0, atol=1e-15)
    np.testing.assert_allclose(t[:3, :3], model.trunk_rotation, rtol=0, atol=1e-15)


def test_left_is_mirror_of_right():
    right = Urdf(ArmModel.preset("ectomorph", "right").to_urdf())
    left = Urdf(ArmModel.preset("ectomorph", "left").to_urdf())
    q = _random_q(ArmModel.preset("ectomorph", "right"), np.random.default_rng(7))
    qn = dict(zip(ArmModel.preset("ectomorph", "right").joint_names, q))
    for body in BODIES + ("grip",):
        tr, tl = right.pose(f"right_{body}", qn), left.pose(f"left_{body}", qn)
        np.testing.assert_allclose(tl[:3, 3], S @ tr[:3, 3], rtol=0, atol=1e-14)
        np.testing.assert_allclose(tl[:3, :3], S @ tr[:3, :3] @ S, rtol=0, atol=1e-14)


@pytest.mark.parametrize("trunk", [rot_y(np.pi / 2), rot_y(-np.pi / 2) @ rot_x(0.3),
                                   rot_z(0.8) @ rot_y(np.pi / 2 - 1e-7) @ rot_x(-1.1),
                                   rot_z(np.pi) @ rot_x(np.pi - 1e-9)])
def test_base_rotation_near_gimbal_lock(trunk):
    m = ArmModel.preset("thesis_reference", "left", shoulder=[0.0, 0.2, 0.0],
                        trunk_rotation=trunk)
    t = _parse(m).pose("left_trunk", {})
    np.testing.assert_allclose(t[:3, :3], trunk, rtol=0, atol=1e-15)
    roll, pitch, yaw = rpy_from_rotation(trunk)
    np.testing.assert_allclose(rot_z(yaw) @ rot_y(pitch) @ rot_x(roll), trunk, rtol=0, atol=1e-15)


# --------------------------------------------------------------------------- dynamics
def test_mass_matrix_from_urdf_matches_model(model):
    """Composite M(q) from the parsed inertials and joint axes equals the model's M(q)."""
    u = _parse(model)
    rng = np.random.default_rng(99)
    for _ in range(5):
        q = _random_q(model, rng)
        qn = dict(zip(model.joint_names, q))
        frames = u.revolute_frames(qn)
        m = np.zeros((7, 7))
        for link in u.links:
            inertial = u.inertial(link)
            if inertial is None:
                continue
            mass, origin, tensor = inertial
            t = u.pose(link, qn) @ origin
            com, rot = t[:3, 3], t[:3, :3]
            moved = {j.get("name") for j in u.joint_chain(link)}
            jv, jw = np.zeros((3, 7)), np.zeros((3, 7))
            for i, name in enumerate(model.joint_names):
                if name in moved:
                    axis, anchor = frames[name]
                    jv[:, i] = np.cross(axis, com - anchor)
                    jw[:, i] = axis
            m += mass * jv.T @ jv + jw.T @ rot @ tensor @ rot.T @ jw
        np.testing.assert_allclose(m, model.mass_matrix(q), rtol=1e-12, atol=1e-14)


def test_numbers_read_back_exactly():
    m = MODELS["left_placed"]
    u = _parse(m)
    xyz = _floats(u.joints["left_trunk_fixed"].find("origin").get("xyz"))
    assert list(xyz) == list(m.shoulder)
    grip = _floats(u.joints["left_grip_fixed"].find("origin").get("xyz"))
    assert list(grip) == list(S @ m.params.grip)
    assert not re.search(r'[" ]-0[" ]', m.to_urdf()), "negative zero written"
    elbow = _floats(u.joints["elbow_extension"].find("origin").get("xyz"))
    assert list(elbow) == [m.params.humerus_length, 0.0, 0.0]


def test_visuals_optional():
    m = MODELS["right"]
    bare = Urdf(to_urdf(m, visuals=False))
    assert bare.root.find(".//visual") is None
    full = _parse(m)
    assert {link.get("name") for link in full.root.findall("link") if link.find("visual")
            is not None} == {f"right_{b}" for b in BODIES[1:]}
    q = _random_q(m, np.random.default_rng(3))
    qn = dict(zip(m.joint_names, q))
    for body in BODIES + ("grip",):
        assert np.array_equal(bare.pose(f"right_{body}", qn), full.pose(f"right_{body}", qn))
