"""Presets against the thesis tables, the scaling rule, and the SPEC 4 sanity anchors.

Thesis tables (English part of seed/000_1a2c15d0f77642d0.txt) are hard-coded here in their
printed units (mm, kg, kg mm^2) and converted in the test. Tolerances: table values at 1e-12
relative (a unit conversion only); scaled quantities at 1e-12 relative.
"""

import numpy as np
import pytest

from arm_model import ArmModel, preset_names

# (length mm, mass kg, Jxx, Jyy, Jzz kg mm^2) per segment, thesis order of rows
THESIS_SEGMENTS = {
    # Table 3 (inertial properties) + Table 4 (lengths 300 / 250 / 100 mm); 180 cm, 80 kg
    "thesis_reference": (180, 80, {
        "humerus": (300, 2.09, 3119, 18325, 15763.2),
        "radius": (250, 0.66, 480, 3568, 3409),
        "ulna": (250, 0.87, 300, 5352, 5133),
        "hand": (100, 0.53, 807, 3949, 4262),
    }),
    # Table 14: 170 cm, 70 kg
    "collective_pilot": (170, 70, {
        "humerus": (297, 2.02, 2555.2, 14411.2, 16228.9),
        "radius": (261, 0.61, 388.2, 2662, 2717),
        "ulna": (261, 0.59, 582.2, 3994, 4076),
        "hand": (68, 0.43, 195.4, 724, 724),
    }),
    # Table 15 A (ectomorph; 1.60 m, 60 kg from section 4.3.5)
    "ectomorph": (160, 60, {
        "humerus": (278, 1.81, 1984, 13059, 14133),
        "radius": (244, 0.56, 296, 2372, 2454),
        "ulna": (244, 0.71, 444, 3557, 3680),
        "hand": (66, 0.38, 167.4, 508, 642),
    }),
    # Table 15 B (endomorph; 1.90 m, 90 kg)
    "endomorph": (190, 90, {
        "humerus": (334, 2.47, 3686, 17112, 20420),
        "radius": (293, 0.72, 572, 3244, 3244),
        "ulna": (293, 0.95, 858, 4866, 4866),
        "hand": (73, 0.53, 251, 808, 890),
    }),
}
MOVING = ("humerus", "ulna", "radius", "hand")  # the model's body order

# Tables 5 and 6: number -> (L0 mm, F0 N, P1 mm, P2 mm, origin body, insertion body)
THESIS_MUSCLES = {
    1: (197, 242.5, (20, 30, 35), (174, 21, 0), "trunk", "humerus"),          # coracobrachialis
    3: (159, 1142.6, (35, -22, 20), (136, -24, 18), "trunk", "humerus"),      # deltoid middle
    9: (388, 624.3, (0, -15, 10), (34, 16, 0), "trunk", "radius"),            # biceps long
    13: (211, 1248.6, (112, 0, -28), (-27, 0, -6), "humerus", "ulna"),        # triceps lat/med
    21: (307, 74, (275, 27, -7), (3, -20, 32), "humerus", "hand"),            # flexor carpi rad.
    24: (61, 476, (13, 17, -8), (28, 13, -24), "ulna", "radius"),             # supinator
    25: (202, 59.5, (115, -21, -5), (3, -18, 23), "ulna", "hand"),            # abductor poll. l.
}
BODY = {"trunk": 0, "humerus": 1, "ulna": 2, "radius": 3, "hand": 4}
# Tables 5-6 measure from each bone's proximal condyle (thesis 2.2), which Table 4 puts at
# y = +16 mm (ulna) and y = -16 mm (radius, hand) of the body frames (geometry.yaml).
CONDYLE_Y_MM = {"trunk": 0, "humerus": 0, "ulna": 16, "radius": -16, "hand": -16}


def test_shipped_presets():
    assert set(preset_names()) >= set(THESIS_SEGMENTS)


@pytest.mark.parametrize("name", list(THESIS_SEGMENTS))
def test_segments_reproduce_thesis_tables(name):
    stature_cm, mass_kg, rows = THESIS_SEGMENTS[name]
    p = ArmModel.preset(name).params
    assert p.preset.stature == pytest.approx(stature_cm / 100.0, rel=1e-12)
    assert p.preset.body_mass == pytest.approx(mass_kg, rel=1e-12)
    for seg, (length, mass, jxx, jyy, jzz) in rows.items():
        s = p.preset.segments[seg]
        assert s.length == pytest.approx(length * 1e-3, rel=1e-12), seg
        assert s.mass == pytest.approx(mass, rel=1e-12), seg
        np.testing.assert_allclose(s.inertia, np.array([jxx, jyy, jzz]) * 1e-6, rtol=1e-12)
    np.testing.assert_allclose(p.mass, [rows[b][1] for b in MOVING], rtol=1e-12)
    np.testing.assert_allclose(p.inertia, [np.array(rows[b][2:]) * 1e-6 for b in MOVING],
                               rtol=1e-12)
    assert p.humerus_length == pytest.approx(rows["humerus"][0] * 1e-3, rel=1e-12)
    assert p.forearm_length == pytest.approx(rows["radius"][0] * 1e-3, rel=1e-12)
    assert p.hand_length == pytest.approx(rows["hand"][0] * 1e-3, rel=1e-12)


def test_thesis_reference_muscle_table():
    arm = ArmModel.preset("thesis_reference")
    p = arm.params
    for number, (l0, f0, p1, p2, origin, insertion) in THESIS_MUSCLES.items():
        i = number - 1
        assert arm.optimal_lengths[i] == pytest.approx(l0 * 1e-3, rel=1e-12), number
        assert arm.peak_forces[i] == pytest.approx(f0, rel=1e-12), number
        at1 = np.array(p1) + [0, CONDYLE_Y_MM[origin], 0]
        at2 = np.array(p2) + [0, CONDYLE_Y_MM[insertion], 0]
        np.testing.assert_allclose(p.p1[i], at1 * 1e-3, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(p.p2[i], at2 * 1e-3, rtol=1e-12, atol=1e-15)
        assert p.muscle_origin[i] == BODY[origin] and p.muscle_insertion[i] == BODY[insertion]
    assert arm.muscle_names[0] == "coracobrachialis"
    assert arm.muscle_names[23] == "supinator"
    assert arm.muscle_names[24] == "abductor_pollicis_longus"
    assert len(arm.muscle_names) == 25


def test_thesis_reference_geometry_table_4():
    p = ArmModel.preset("thesis_reference").params
    assert p.axis_offset == pytest.approx(0.016, rel=1e-12)
    np.testing.assert_allclose(p.com, [[0.150, 0, 0], [0.078, 0, 0], [0.159, 0, 0], [0.051, 0, 0]],
                               rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(p.grip, [0.051, 0, 0], rtol=1e-12, atol=1e-15)


# ----------------------------------------------------------------------------- scaling rule
def _reference_lengths_by_hand(p):
    """Muscle lengths at q = 0 from the attachment points: at q = 0 every frame is aligned,
    the humerus/trunk frames at the shoulder, ulna and radius at the elbow (L_h, 0, 0), the hand
    at (L_h + L_f, 0, 0)."""
    origin_x = np.array([0.0, 0.0, p.humerus_length, p.humerus_length,
                         p.humerus_length + p.forearm_length])
    a = p.p1 + np.outer(origin_x[p.muscle_origin], [1, 0, 0])
    b = p.p2 + np.outer(origin_x[p.muscle_insertion], [1, 0, 0])
    return np.linalg.norm(b - a, axis=1)


def test_reference_posture_lengths_by_hand():
    for name in THESIS_SEGMENTS:
        arm = ArmModel.preset(name)
        np.testing.assert_allclose(arm.muscle_lengths(np.zeros(7)),
                                   _reference_lengths_by_hand(arm.params), rtol=1e-13)


def test_length_ratio_at_reference_posture_is_preset_independent():
    ref = ArmModel.preset("thesis_reference")
    x_ref = ref.muscle_lengths(np.zeros(7)) / ref.optimal_lengths
    for name in ("collective_pilot", "ectomorph", "endomorph"):
        for side in ("right", "left"):
            arm = ArmModel.preset(name, side)
            x = arm.muscle_lengths(np.zeros(7)) / arm.optimal_lengths
            np.testing.assert_allclose(x, x_ref, rtol=1e-12)
            # and the lengths themselves did change (the arm is a different size)
            assert np.max(np.abs(arm.optimal_lengths / ref.optimal_lengths - 1.0)) > 0.01


@pytest.mark.parametrize("name, body_mass", [("collective_pilot", 70.0), ("ectomorph", 60.0),
                                             ("endomorph", 90.0), ("thesis_reference", 80.0)])
def test_peak_force_scales_with_body_mass(name, body_mass):
    ref = ArmModel.preset("thesis_reference").peak_forces
    np.testing.assert_allclose(ArmModel.preset(name).peak_forces, ref * body_mass / 80.0,
                               rtol=1e-12)
    assert ArmModel.preset(name).peak_forces[0] == pytest.approx(242.5 * body_mass / 80.0)


def test_attachment_points_scale_with_their_segment():
    # collective_pilot: humerus (and trunk) 297/300, forearm 261/250; hand points (anthropometry
    # docstring) scale along the hand (x) by 68/100 but across it (y, z) with the forearm,
    # 261/250, like the 16 mm axis offset they are measured against.
    ref = ArmModel.preset("thesis_reference").params
    p = ArmModel.preset("collective_pilot").params
    s_h, s_f = np.full(3, 297 / 300), np.full(3, 261 / 250)
    s = {"trunk": s_h, "humerus": s_h, "ulna": s_f, "radius": s_f,
         "hand": np.array([68 / 100, 261 / 250, 261 / 250])}
    for number, (_, _, _, _, origin, insertion) in THESIS_MUSCLES.items():
        i = number - 1
        np.testing.assert_allclose(p.p1[i], ref.p1[i] * s[origin], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(p.p2[i], ref.p2[i] * s[insertion], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(p.com, [[0.150 * 297 / 300, 0, 0], [0.078 * 261 / 250, 0, 0],
                                       [0.159 * 261 / 250, 0, 0], [0.051 * 0.68, 0, 0]],
                               rtol=1e-12, atol=1e-15)
    assert p.axis_offset == pytest.approx(0.016 * 261 / 250, rel=1e-12)
    assert p.grip[0] == pytest.approx(0.051 * 0.68, rel=1e-12)


# ----------------------------------------------------------------------------- SPEC 4 anchors
HANGING = np.array([0.0, np.pi / 2, 0, 0, 0, 0, 0])


@pytest.fixture(scope="module")
def ref_arm():
    return ArmModel.preset("thesis_reference")


def _index(arm, *names):
    return [arm.muscle_names.index(n) for n in names]


@pytest.mark.parametrize("name", list(THESIS_SEGMENTS))
def test_deltoids_near_optimal_length_with_arm_hanging(name):
    arm = ArmModel.preset(name, "left")
    x = arm.muscle_lengths(HANGING) / arm.optimal_lengths
    idx = _index(arm, "deltoid_anterior", "deltoid_middle", "deltoid_posterior")
    assert np.all((x[idx] >= 0.98) & (x[idx] <= 1.02)), x[idx]


def test_forearm_muscles_at_reference_posture_from_the_condyle_reading(ref_arm):
    # SPEC 4's anchor "anconeus and supinator short (l/L0 < 0.4)" holds for Tables 5-6 read in
    # the Table 4 frames (0.336, 0.365); read from the proximal condyles (thesis 2.2,
    # docs/decisions.md) they sit on the ascending limb and the pronator quadratus nearer its
    # plateau. Lengths by hand at q = 0 (humerus to x = 300 mm, ulna/radius frames at the
    # elbow), table points + condyle offsets, / L0 of Tables 5-6 [mm]:
    #   anconeus   (300, -5, -12) -> (300 - 14, 7 + 16, -11):           |(-14, 28, 1)|  / 55
    #   supinator  (300 + 13, 17 + 16, -8) -> (300 + 28, 13 - 16, -24): |(15, -36, -16)| / 61
    #   pron. quad (300 + 200, 7 + 16, 14) -> (300 + 236, 27 - 16, 23): |(36, -12, 9)|  / 33
    x = ref_arm.muscle_lengths(np.zeros(7)) / ref_arm.optimal_lengths
    idx = _index(ref_arm, "anconeus", "supinator", "pronator_quadratus")
    expected = [np.sqrt(14**2 + 28**2 + 1) / 55, np.sqrt(15**2 + 36**2 + 16**2) / 61,
                np.sqrt(36**2 + 12**2 + 9**2) / 33]
    np.testing.assert_allclose(x[idx], expected, rtol=1e-12)
    assert np.all((x > 0.55) & (x < 1.2)), x  # every muscle on its force-length curve


def test_elbow_moment_arm_signs(ref_arm):
    # arm hanging, elbow flexed 90 deg (flexion is negative q4): flexors lengthen with q4
    # (dl/dq4 > 0, so -L^T F on q4 is negative = flexing), extensors shorten.
    for q5 in np.radians([0.0, 45.0, 90.0, 170.0]):
        q = np.array([0.0, np.pi / 2, 0.0, -np.pi / 2, q5, 0.0, 0.0])
        jac = ref_arm.muscle_length_jacobian(q)[:, 3]
        flexors = _index(ref_arm, "biceps_long", "biceps_short", "brachialis", "brachioradialis")
        extensors = _index(ref_arm, "triceps_long", "triceps_lateral_medial", "anconeus")
        assert np.all(jac[flexors] > 0), jac[flexors]
        assert np.all(jac[extensors] < 0), jac[extensors]
        a = np.zeros(25)
        a[flexors] = 1.0
        tau = (ref_arm.muscle_torques(q, np.zeros(7), a)
               - ref_arm.muscle_torques(q, np.zeros(7), np.zeros(25)))
        assert tau[3] < -10.0  # N m, flexing


def test_deltoid_middle_abducts(ref_arm):
    # positive q3 is adduction, so a muscle that lengthens with q3 abducts when it pulls
    for q3 in np.radians([0.0, -30.0, -60.0]):
        q = np.array([0.0, np.pi / 2, q3, 0, 0, 0, 0])
        i = _index(ref_arm, "deltoid_middle")[0]
        assert ref_arm.muscle_length_jacobian(q)[i, 2] > 0


def test_pronation_moment_arm_signs(ref_arm):
    # Positive q5 is pronation, so a pronator must SHORTEN as q5 grows (dl/dq5 < 0, its torque
    # -dl/dq5 F on q5 is then positive = pronating) and the supinator must lengthen. With the
    # straight-line paths of the thesis this holds for the pronator teres from palm up (q5 = 0)
    # to neutral (q5 = 90 deg); further pronated its line passes the axis and the sign flips.
    pt, sup = _index(ref_arm, "pronator_teres", "supinator")
    for q4 in np.radians([0.0, -45.0, -90.0, -135.0]):
        for q5 in np.radians([0.0, 30.0, 60.0, 90.0]):
            q = np.array([0.0, np.pi / 2, 0.0, q4, q5, 0.0, 0.0])
            jac = ref_arm.muscle_length_jacobian(q)[:, 4]
            assert jac[pt] < 0, (q4, q5)
            assert jac[sup] > 0, (q4, q5)
            a = np.zeros(25)
            a[pt] = 1.0
            tau = (ref_arm.muscle_torques(q, np.zeros(7), a)
                   - ref_arm.muscle_torques(q, np.zeros(7), np.zeros(25)))
            assert tau[4] > 0  # pronating


def test_wrist_flexor_moment_arm_signs(ref_arm):
    # flexion is negative q7: flexors lengthen with q7, extensors shorten
    flex = _index(ref_arm, "flexor_carpi_radialis", "flexor_carpi_ulnaris")
    ext = _index(ref_arm, "extensor_carpi_radialis", "extensor_carpi_ulnaris")
    for q in (np.zeros(7), np.array([0.0, np.pi / 2, 0.0, -np.pi / 2, np.pi / 2, 0.0, 0.0]),
              np.array([0.0, np.pi / 2, 0.0, -np.pi / 2, np.pi / 2, 0.0, -0.5])):
        jac = ref_arm.muscle_length_jacobian(q)[:, 6]
        assert np.all(jac[flex] > 0), jac[flex]
        assert np.all(jac[ext] < 0), jac[ext]


def test_peak_elbow_flexion_moment_of_thesis_order(ref_arm):
    # thesis 3.6.1.3: upper arm at 10 deg flexion from hanging (q2 = 80 deg), elbow swept from
    # straight to 140 deg flexion, Table 10 flexors at a = 1: peak 73 N m. "Of the order": the
    # straight-line model is asked to be within a factor 2.
    flexors = _index(ref_arm, "biceps_long", "biceps_short", "brachialis", "brachioradialis",
                     "pronator_teres")
    a = np.zeros(25)
    a[flexors] = 1.0
    peak = 0.0
    for q4 in np.radians(np.arange(0.0, -141.0, -5.0)):
        q = np.array([0.0, np.radians(80.0), 0.0, q4, 0.0, 0.0, 0.0])
        tau = (ref_arm.muscle_torques(q, np.zeros(7), a)
               - ref_arm.muscle_torques(q, np.zeros(7), np.zeros(25)))
        peak = max(peak, -tau[3])
    assert 73.0 / 2 <= peak <= 73.0 * 2, peak
