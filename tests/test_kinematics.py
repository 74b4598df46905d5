"""Kinematics of ArmModel: exact derivatives against finite differences, and analytic postures.

Finite differences are central with h = 1e-6 rad; the angular part of the hand Jacobian is
log_so3(R(q+h) R(q-h)^T) / (2h). Their own error is O(h^2) + O(eps |x| / h) ~ 1e-10 for the
quantities here (lengths <= 1 m, Jacobians <= 1 m/rad), so the tolerances are absolute:
    hand Jacobian, hand bias, muscle length Jacobian:   1e-8
    muscle length Hessian (difference of Jacobians):     1e-8
    Hessian symmetry:                                    1e-14
    analytic postures (closed-form positions):           1e-12 m
"""

import numpy as np
import pytest

from arm_model import ArmModel
from arm_model.rotations import log_so3, rot_x, rot_y, rot_z

H = 1e-6
FD_TOL = 1e-8
TRUNK = rot_z(np.radians(25.0)) @ rot_y(np.radians(-10.0)) @ rot_x(np.radians(7.0))
SHOULDER = np.array([0.12, -0.23, 0.41])


def _models():
    out = []
    for side in ("right", "left"):
        out.append((f"thesis_reference-{side}", ArmModel.preset("thesis_reference", side)))
        out.append((f"collective_pilot-{side}-placed",
                    ArmModel.preset("collective_pilot", side, shoulder=SHOULDER,
                                    trunk_rotation=TRUNK)))
    return out


MODELS = _models()
IDS = [name for name, _ in MODELS]


@pytest.fixture(params=range(len(MODELS)), ids=IDS)
def arm(request):
    return MODELS[request.param][1]


def postures(arm, seed, n_limits=4, n_free=3):
    """Seeded postures: some inside the joint limits, some arbitrary in [-pi, pi]."""
    rng = np.random.default_rng(seed)
    lim = arm.joint_limits
    qs = [rng.uniform(lim[:, 0], lim[:, 1]) for _ in range(n_limits)]
    qs += [rng.uniform(-np.pi, np.pi, 7) for _ in range(n_free)]
    return qs


def fd_hand_jacobian(arm, q, h=H):
    j = np.zeros((6, 7))
    for k in range(7):
        dq = np.zeros(7)
        dq[k] = h
        pp, rp = arm.hand_pose(q + dq)
        pm, rm = arm.hand_pose(q - dq)
        j[:3, k] = (pp - pm) / (2 * h)
        j[3:, k] = log_so3(rp @ rm.T) / (2 * h)
    return j


def test_hand_jacobian_matches_finite_differences(arm):
    for q in postures(arm, 1):
        np.testing.assert_allclose(arm.hand_jacobian(q), fd_hand_jacobian(arm, q), rtol=0,
                                   atol=FD_TOL)


def test_hand_bias_matches_derivative_of_jacobian(arm):
    rng = np.random.default_rng(2)
    for q in postures(arm, 3):
        qd = rng.uniform(-2.0, 2.0, 7)
        jdot = (arm.hand_jacobian(q + H * qd) - arm.hand_jacobian(q - H * qd)) / (2 * H)
        np.testing.assert_allclose(arm.hand_bias(q, qd), jdot @ qd, rtol=0, atol=FD_TOL)


def test_hand_acceleration_is_second_derivative_of_pose(arm):
    # along q(t) = q0 + qd t + qdd t^2 / 2: p''(0) = J qdd + Jdot qd (linear part)
    rng = np.random.default_rng(4)
    q = postures(arm, 5, 1, 0)[0]
    qd, qdd = rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7)
    dt = 1e-4
    p = [arm.hand_pose(q + qd * t + 0.5 * qdd * t * t)[0] for t in (-dt, 0.0, dt)]
    acc = (p[0] - 2 * p[1] + p[2]) / dt**2
    expected = arm.hand_jacobian(q) @ qdd + arm.hand_bias(q, qd)
    np.testing.assert_allclose(expected[:3], acc, rtol=0, atol=1e-6)  # O(dt^2) + eps/dt^2


def test_muscle_length_jacobian_matches_finite_differences(arm):
    for q in postures(arm, 6):
        fd = np.zeros((25, 7))
        for k in range(7):
            dq = np.zeros(7)
            dq[k] = H
            fd[:, k] = (arm.muscle_lengths(q + dq) - arm.muscle_lengths(q - dq)) / (2 * H)
        np.testing.assert_allclose(arm.muscle_length_jacobian(q), fd, rtol=0, atol=FD_TOL)


def test_muscle_length_hessian_matches_finite_differences(arm):
    for q in postures(arm, 7, 3, 2):
        hess = arm.muscle_length_hessian(q)
        np.testing.assert_allclose(hess, hess.transpose(0, 2, 1), rtol=0, atol=1e-14)
        for k in range(7):
            dq = np.zeros(7)
            dq[k] = H
            fd = (arm.muscle_length_jacobian(q + dq) - arm.muscle_length_jacobian(q - dq)) / (2 * H)
            np.testing.assert_allclose(hess[:, :, k], fd, rtol=0, atol=FD_TOL)


def test_muscle_geometry_consistent_with_separate_calls(arm):
    q = postures(arm, 8, 1, 0)[0]
    geo = arm.muscle_geometry(q)
    np.testing.assert_array_equal(geo.lengths, arm.muscle_lengths(q))
    np.testing.assert_allclose(geo.jacobian, arm.muscle_length_jacobian(q), rtol=0, atol=1e-15)
    pts = arm.muscle_points(q)
    np.testing.assert_allclose(np.linalg.norm(pts[:, 1] - pts[:, 0], axis=1), geo.lengths,
                               rtol=0, atol=1e-15)


# ----------------------------------------------------------------------------- analytic postures
def _placement(arm):
    """(shoulder, trunk rotation) of the arm in the world, as the test built it."""
    return arm.shoulder, arm.trunk_rotation


def test_reference_posture_grip_straight_ahead(arm):
    p = arm.params
    shoulder, rt = _placement(arm)
    pos, rot = arm.hand_pose(np.zeros(7))
    reach = p.humerus_length + p.forearm_length + p.grip[0]
    np.testing.assert_allclose(pos, shoulder + rt @ [reach, 0.0, 0.0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(rot, rt, rtol=0, atol=1e-14)


def test_reference_posture_reach_by_hand():
    # thesis_reference: L_h + L_f + grip_x = 300 + 250 + 51 mm; collective_pilot 297 + 261 + 51*0.68
    pos, _ = ArmModel.preset("thesis_reference").hand_pose(np.zeros(7))
    np.testing.assert_allclose(pos, [0.601, 0.0, 0.0], rtol=0, atol=1e-12)
    pos, _ = ArmModel.preset("collective_pilot", "left").hand_pose(np.zeros(7))
    np.testing.assert_allclose(pos, [0.297 + 0.261 + 0.051 * 0.68, 0.0, 0.0], rtol=0, atol=1e-12)


def test_arm_hanging_points_down(arm):
    shoulder, rt = _placement(arm)
    lh = arm.params.humerus_length
    for q1 in (0.0, 0.4, -1.0):  # humeral rotation about the long axis does not move the elbow
        q = np.array([q1, np.pi / 2, 0, 0, 0, 0, 0])
        origins, rots = arm.body_poses(q)
        np.testing.assert_allclose(rots[1][:, 0], rt @ [0.0, 0.0, -1.0], rtol=0, atol=1e-15)
        np.testing.assert_allclose(origins[2], shoulder + rt @ [0.0, 0.0, -lh], rtol=0, atol=1e-12)


def test_elbow_flexion_raises_forearm():
    arm = ArmModel.preset("thesis_reference")
    lh, lf = arm.params.humerus_length, arm.params.forearm_length
    for deg in (30.0, 90.0, 140.0):
        t = np.radians(deg)
        origins, rots = arm.body_poses(np.array([0, 0, 0, -t, 0, 0, 0]))
        np.testing.assert_allclose(rots[2][:, 0], [np.cos(t), 0.0, np.sin(t)], rtol=0, atol=1e-15)
        # hand frame origin sits at the forearm's distal end on the centre line
        np.testing.assert_allclose(origins[4], [lh + lf * np.cos(t), 0.0, lf * np.sin(t)],
                                   rtol=0, atol=1e-12)
    # and positive q4 (hyper-extension) lowers it
    _, rots = arm.body_poses(np.array([0, 0, 0, 0.2, 0, 0, 0]))
    assert rots[2][2, 0] < 0


def _wrist_terms(arm, q):
    """(d, L_f, origins, rotations) with d signed for the side: the left arm's body frames are
    the mirror images of the right arm's (y lateral), so the right-arm local point (x, y, z)
    is (x, -y, z) in a left body frame."""
    p = arm.params
    d = p.axis_offset * (-1.0 if arm.side == "left" else 1.0)
    origins, rots = arm.body_poses(q)
    return d, p.forearm_length, origins, rots


def test_wrist_centre_stays_at_radius_distal_end(arm):
    for q in postures(arm, 9):
        d, lf, origins, rots = _wrist_terms(arm, q)
        radius_distal = origins[3] + rots[3] @ [lf, -d, 0.0]
        hand_proximal = origins[4] + rots[4] @ [0.0, -d, 0.0]
        np.testing.assert_allclose(hand_proximal, radius_distal, rtol=0, atol=1e-12)
        # the radius is rigid: radial head to wrist centre is the forearm length
        radial_head = origins[2] + rots[2] @ [0.0, -d, 0.0]
        assert np.linalg.norm(radius_distal - radial_head) == pytest.approx(lf, abs=1e-12)


def test_pronation_axis_points_do_not_move(arm):
    rng = np.random.default_rng(10)
    for q in postures(arm, 11, 2, 1):
        d, lf, o_ref, r_ref = _wrist_terms(arm, np.concatenate([q[:4], [0.0], q[5:]]))
        # at q5 = 0 the radius and ulna frames coincide
        np.testing.assert_allclose(o_ref[3], o_ref[2], rtol=0, atol=1e-12)
        np.testing.assert_allclose(r_ref[3], r_ref[2], rtol=0, atol=1e-14)
        for q5 in rng.uniform(-np.pi, np.pi, 3):
            qq = q.copy()
            qq[4] = q5
            _, _, o, r = _wrist_terms(arm, qq)
            # the ulna does not move with q5 at all
            np.testing.assert_allclose(o[2], o_ref[2], rtol=0, atol=1e-12)
            np.testing.assert_allclose(r[2], r_ref[2], rtol=0, atol=1e-14)
            # the radius points on the pronation axis stay where the ulna's are:
            # distal ulna (L_f, +d, 0) and radial head (0, -d, 0)
            for point in ([lf, d, 0.0], [0.0, -d, 0.0]):
                np.testing.assert_allclose(o[3] + r[3] @ point, o[2] + r[2] @ point,
                                           rtol=0, atol=1e-12)


def test_half_turn_of_pronation_moves_wrist_by_twice_its_axis_distance():
    # Wrist centre (L_f, -d, 0) vs axis through (0, -d, 0) along (L_f, 2d, 0): distance
    # L_f 2d / sqrt(L_f^2 + 4 d^2) = 0.25 * 0.032 / sqrt(0.0625 + 0.001024) = 0.0317409...
    arm = ArmModel.preset("thesis_reference")
    dist = 0.25 * 0.032 / np.sqrt(0.0625 + 0.001024)
    w0 = arm.body_poses(np.zeros(7))[0][4] + [0.0, -0.016, 0.0]
    q = np.zeros(7)
    q[4] = np.pi
    o, r = arm.body_poses(q)
    w1 = o[4] + r[4] @ [0.0, -0.016, 0.0]
    assert np.linalg.norm(w1 - w0) == pytest.approx(2 * dist, abs=1e-12)


def test_pronation_direction_right_arm():
    # Arm straight ahead, palm up (q = 0); pronation (q5 > 0) lifts the radius distal end and
    # carries it medially (+y for the right arm); at q5 = 170 deg the palm faces down.
    arm = ArmModel.preset("thesis_reference")
    d = arm.params.axis_offset
    q = np.zeros(7)
    q[4] = np.radians(90.0)
    o, r = arm.body_poses(q)
    wrist = o[3] + r[3] @ [arm.params.forearm_length, -d, 0.0]
    assert wrist[2] > 0.02 and wrist[1] > -d
    q[4] = np.radians(170.0)
    _, r = arm.body_poses(q)
    assert r[4][2, 2] < -0.9  # hand z (palmar at q = 0, up) now points down


def test_wrist_angle_directions_right_arm():
    arm = ArmModel.preset("thesis_reference")
    base = arm.hand_pose(np.zeros(7))[0]
    q = np.zeros(7)
    q[5] = 0.3  # ulnar deviation: toward the ulna side, +y (medial) for the right arm, palm up
    assert arm.hand_pose(q)[0][1] > 0
    q = np.zeros(7)
    q[6] = 0.3  # extension: palm up, the hand tips toward the dorsum (down)
    assert arm.hand_pose(q)[0][2] < base[2]
    np.testing.assert_allclose(arm.hand_pose(q)[0] - [0.55, 0, 0],
                               0.051 * np.array([np.cos(0.3), 0.0, -np.sin(0.3)]),
                               rtol=0, atol=1e-12)


def test_placement_is_a_rigid_motion():
    rng = np.random.default_rng(12)
    for side in ("right", "left"):
        base = ArmModel.preset("ectomorph", side)
        placed = ArmModel.preset("ectomorph", side, shoulder=SHOULDER, trunk_rotation=TRUNK)
        for _ in range(3):
            q = rng.uniform(-np.pi, np.pi, 7)
            p0, r0 = base.hand_pose(q)
            p1, r1 = placed.hand_pose(q)
            np.testing.assert_allclose(p1, SHOULDER + TRUNK @ p0, rtol=0, atol=1e-12)
            np.testing.assert_allclose(r1, TRUNK @ r0, rtol=0, atol=1e-14)
            j0, j1 = base.hand_jacobian(q), placed.hand_jacobian(q)
            np.testing.assert_allclose(j1[:3], TRUNK @ j0[:3], rtol=0, atol=1e-13)
            np.testing.assert_allclose(j1[3:], TRUNK @ j0[3:], rtol=0, atol=1e-13)
            # muscles are intrinsic: lengths do not depend on where the arm is
            np.testing.assert_allclose(placed.muscle_lengths(q), base.muscle_lengths(q),
                                       rtol=0, atol=1e-13)


def test_the_left_arm_s_skeleton_is_the_right_arm_s_mirror():
    """The marker bone points (shoulder, elbow, wrist, grip) of the left arm are the right
    arm's mirrored in the sagittal plane (y → −y), as its bodies and grip are. The wrist was
    2d (3.1 cm) off before its forearm-frame offset was mirrored like the frames."""
    from arm_model import ArmModel

    left = ArmModel.preset("collective_pilot", "left")
    right = ArmModel.preset("collective_pilot", "right")
    mirror = np.diag([1.0, -1.0, 1.0])
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(-0.5, 0.8, 7)
        np.testing.assert_allclose(left.skeleton(q)[1], right.skeleton(q)[1] @ mirror,
                                   rtol=0, atol=1e-14)
        np.testing.assert_allclose(left.hand_pose(q)[0], mirror @ right.hand_pose(q)[0],
                                   rtol=0, atol=1e-14)
