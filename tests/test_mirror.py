"""Left arm = right arm mirrored through the sagittal plane y = 0 (SPEC 4).

With S = diag(1, -1, 1) and Sigma = diag(1, -1, 1, -1, 1, -1): points p_L = S p_R, rotations
R_L = S R_R S, twists / Jacobians J_L = Sigma J_R; joint-space quantities (muscle lengths and
their derivatives, torques, inverse dynamics) are identical for the same q. A right arm in a
mirrored cockpit (shoulder S s, trunk S R_t S) is the mirror of a left arm placed at (s, R_t).
The independent check builds the left humerus from the thesis' left-arm frames (x along the
bone, z up, y lateral): R = R_t Ry(q2) Rz(-q3) Rx(-q1).
Tolerances: 1e-12 absolute (same arithmetic up to sign flips and rounding).
"""

import numpy as np
import pytest

from arm_model import MIRROR, MIRROR6, ArmModel
from arm_model.rotations import rot_x, rot_y, rot_z

S = np.diag([1.0, -1.0, 1.0])
SIGMA = np.diag([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
TRUNK = rot_y(np.radians(-10.0)) @ rot_z(np.radians(-12.0)) @ rot_x(np.radians(4.0))
SHOULDER = np.array([0.3, 0.18, 0.55])
TOL = 1e-12


def test_mirror_constants():
    np.testing.assert_array_equal(MIRROR, S)
    np.testing.assert_array_equal(MIRROR6, SIGMA)


def _pairs():
    out = []
    for name in ("thesis_reference", "collective_pilot"):
        out.append((f"{name}-default", ArmModel.preset(name, "left"),
                    ArmModel.preset(name, "right")))
    out.append(("endomorph-placed",
                ArmModel.preset("endomorph", "left", shoulder=SHOULDER, trunk_rotation=TRUNK),
                ArmModel.preset("endomorph", "right", shoulder=S @ SHOULDER,
                                trunk_rotation=S @ TRUNK @ S)))
    return out


PAIRS = _pairs()


@pytest.fixture(params=range(len(PAIRS)), ids=[p[0] for p in PAIRS])
def pair(request):
    return PAIRS[request.param][1:]


def _qs(seed, n=6):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-np.pi, np.pi, 7) for _ in range(n)]


def test_hand_pose_and_jacobian_mirrored(pair):
    left, right = pair
    rng = np.random.default_rng(1)
    for q in _qs(2):
        pl, rl = left.hand_pose(q)
        pr, rr = right.hand_pose(q)
        np.testing.assert_allclose(pl, S @ pr, rtol=0, atol=TOL)
        np.testing.assert_allclose(rl, S @ rr @ S, rtol=0, atol=TOL)
        np.testing.assert_allclose(left.hand_jacobian(q), SIGMA @ right.hand_jacobian(q),
                                   rtol=0, atol=TOL)
        qd = rng.normal(size=7)
        np.testing.assert_allclose(left.hand_bias(q, qd), SIGMA @ right.hand_bias(q, qd),
                                   rtol=0, atol=TOL)


def test_body_and_muscle_points_mirrored(pair):
    left, right = pair
    for q in _qs(3, 3):
        ol, rl = left.body_poses(q)
        orr, rr = right.body_poses(q)
        np.testing.assert_allclose(ol, orr @ S, rtol=0, atol=TOL)
        np.testing.assert_allclose(rl, S @ rr @ S, rtol=0, atol=TOL)
        np.testing.assert_allclose(left.muscle_points(q), right.muscle_points(q) @ S,
                                   rtol=0, atol=TOL)


def test_joint_space_quantities_identical(pair):
    left, right = pair
    rng = np.random.default_rng(4)
    for q in _qs(5, 4):
        qd, qdd = rng.normal(size=7), rng.normal(size=7)
        a = rng.uniform(0, 1, 25)
        np.testing.assert_allclose(left.muscle_lengths(q), right.muscle_lengths(q),
                                   rtol=0, atol=TOL)
        np.testing.assert_allclose(left.muscle_length_jacobian(q), right.muscle_length_jacobian(q),
                                   rtol=0, atol=TOL)
        np.testing.assert_allclose(left.muscle_length_hessian(q), right.muscle_length_hessian(q),
                                   rtol=0, atol=TOL)
        np.testing.assert_allclose(left.muscle_torques(q, qd, a), right.muscle_torques(q, qd, a),
                                   rtol=0, atol=1e-9)  # N m, forces ~1e3 N
        np.testing.assert_allclose(left.mass_matrix(q), right.mass_matrix(q), rtol=0, atol=TOL)
        # gravity (-z) is its own mirror image
        np.testing.assert_allclose(left.inverse_dynamics(q, qd, qdd),
                                   right.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-11)
        # a lateral cockpit acceleration is mirrored too
        acc = np.array([0.5, 2.0, -1.0])
        np.testing.assert_allclose(left.inverse_dynamics(q, qd, qdd, acc),
                                   right.inverse_dynamics(q, qd, qdd, S @ acc), rtol=0, atol=1e-11)
        assert np.max(np.abs(left.inverse_dynamics(q, qd, qdd, acc)
                             - right.inverse_dynamics(q, qd, qdd, acc))) > 1e-3


def test_left_humerus_from_thesis_left_frames():
    rng = np.random.default_rng(6)
    arm = ArmModel.preset("collective_pilot", "left", shoulder=SHOULDER, trunk_rotation=TRUNK)
    lh = 0.297
    for _ in range(6):
        q = rng.uniform(-np.pi, np.pi, 7)
        expected = TRUNK @ rot_y(q[1]) @ rot_z(-q[2]) @ rot_x(-q[0])
        origins, rots = arm.body_poses(q)
        np.testing.assert_allclose(rots[1], expected, rtol=0, atol=1e-14)
        np.testing.assert_allclose(origins[1], SHOULDER, rtol=0, atol=1e-15)
        np.testing.assert_allclose(origins[2], SHOULDER + lh * expected[:, 0], rtol=0, atol=1e-12)
        # elbow: ulna = humerus turned by q4 about its y axis (a y-rotation is its own mirror)
        np.testing.assert_allclose(rots[2], expected @ rot_y(q[3]), rtol=0, atol=1e-14)


def test_left_arm_anatomical_directions():
    left = ArmModel.preset("thesis_reference", "left")
    # abduction (q3 < 0) carries the left elbow laterally, i.e. to +y
    q = np.zeros(7)
    q[2] = np.radians(-40.0)
    elbow = left.body_poses(q)[0][2]
    np.testing.assert_allclose(elbow, 0.3 * np.array([np.cos(0.6981317007977318),
                                                      np.sin(0.6981317007977318), 0.0]),
                               rtol=0, atol=1e-12)
    # the left radius lies laterally too (y = +16 mm at q = 0), the ulna medially
    o, r = left.body_poses(np.zeros(7))
    wrist = o[4] + r[4] @ [0.0, 0.016, 0.0]
    np.testing.assert_allclose(wrist, [0.55, 0.016, 0.0], rtol=0, atol=1e-12)
    # left body frames: x along the bone, z up, y lateral (+y world at q = 0): a proper rotation
    np.testing.assert_allclose(r[1], np.eye(3), atol=1e-15)
    for rot in left.body_poses(np.random.default_rng(7).uniform(-3, 3, 7))[1]:
        assert np.linalg.det(rot) == pytest.approx(1.0, abs=1e-12)
