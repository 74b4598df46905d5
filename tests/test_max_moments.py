"""Validation study "maximum isometric joint moments" (thesis 3.6.1).

The expected postures, agonist groups and signs below are written out again from the thesis
(3.6.1.1-3.6.1.6, Tables 8-13) and the model's joint conventions, independently of the tables
in ``arm_dynamics.max_moments``, so that a wrong entry there fails here.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import png_size, run_study_cli

from arm_bringup.studies.max_moments import files as mm_files
from arm_bringup.studies.max_moments.files import write_results
from arm_dynamics import max_moments as mm
from arm_model import ArmModel, UnknownPresetError, UnknownSideError

OMEGA = 0.12217  # rad/s, 7 deg/s (thesis 3.6.1)
D = np.radians

# key: (joint index, fixed posture [deg], sweep start, stop [deg] (model coordinate),
#       thesis angle at start, at stop [deg])
SWEEPS = {
    "shoulder_abduction": (2, [0, 90, 0, 0, 0, 0, 0], 0, -90, 0, 90),
    "shoulder_flexion": (1, [0, 90, 0, 0, 0, 0, 0], 90, 0, 0, 90),
    "elbow_flexion": (3, [0, 80, 0, 0, 0, 0, 0], 0, -140, 0, 140),
    "forearm_pronation": (4, [0, 0, 0, 0, 0, 0, 0], 0, 110, -90, 20),
    "wrist_flexion": (6, [0, 0, 0, 0, 0, 0, 0], -50, 50, -50, 50),
    "wrist_deviation": (5, [0, 0, 0, 0, 0, 0, 0], -20, 20, -20, 20),
}

# (key, direction): (sign s with moment = s * tau_j, agonist group)
GROUPS = {
    ("shoulder_abduction", "abduction"):
        (-1, ["deltoid_middle", "supraspinatus", "infraspinatus"]),
    ("shoulder_abduction", "adduction"):
        (+1, ["deltoid_anterior", "pectoralis_major", "latissimus_dorsi"]),
    ("shoulder_flexion", "flexion"):
        (-1, ["deltoid_anterior", "deltoid_middle", "pectoralis_major"]),
    ("shoulder_flexion", "extension"): (+1, ["deltoid_posterior", "latissimus_dorsi"]),
    ("elbow_flexion", "flexion"):
        (-1, ["brachialis", "brachioradialis", "biceps_long", "biceps_short",
              "pronator_teres"]),
    ("elbow_flexion", "extension"): (+1, ["triceps_long", "triceps_lateral_medial"]),
    ("forearm_pronation", "pronation"):
        (+1, ["brachioradialis", "pronator_quadratus", "pronator_teres"]),
    ("forearm_pronation", "supination"): (-1, ["supinator", "biceps_long", "biceps_short"]),
    ("wrist_flexion", "flexion"):
        (-1, ["flexor_carpi_radialis", "flexor_carpi_ulnaris",
              "flexor_digitorum_superficialis", "abductor_pollicis_longus"]),
    ("wrist_flexion", "extension"):
        (+1, ["extensor_carpi_radialis", "extensor_carpi_ulnaris", "extensor_digitorum"]),
    ("wrist_deviation", "ulnar_deviation"):
        (+1, ["flexor_carpi_ulnaris", "extensor_carpi_ulnaris", "extensor_digitorum",
              "flexor_digitorum_superficialis"]),
    ("wrist_deviation", "radial_deviation"):
        (-1, ["extensor_carpi_radialis", "flexor_carpi_radialis",
              "abductor_pollicis_longus"]),
}

# Generous bands [N m] for the peaks. Where the thesis states a peak (71 / 82 / 107 / 73 N m)
# the band is roughly 0.6x-1.4x of it; elsewhere (thesis Figs. 31-33 give curves only) it is an
# order-of-magnitude band around the experimental data those figures show (Holzbaur et al. 2005,
# Delp et al. 1996: pronation/supination and wrist moments of about 5-20 N m).
BANDS = {
    ("shoulder_abduction", "abduction"): (45.0, 100.0),   # thesis 71
    ("shoulder_abduction", "adduction"): (50.0, 115.0),   # thesis 82
    ("shoulder_flexion", "flexion"): (65.0, 150.0),       # thesis 107
    ("elbow_flexion", "flexion"): (40.0, 110.0),          # thesis 73
    ("shoulder_flexion", "extension"): (30.0, 130.0),
    ("elbow_flexion", "extension"): (25.0, 110.0),
    ("forearm_pronation", "pronation"): (2.0, 25.0),
    ("forearm_pronation", "supination"): (4.0, 30.0),
    ("wrist_flexion", "flexion"): (4.0, 30.0),
    ("wrist_flexion", "extension"): (3.0, 25.0),
    ("wrist_deviation", "ulnar_deviation"): (4.0, 35.0),
    ("wrist_deviation", "radial_deviation"): (1.0, 25.0),
}

PRESETS = ["thesis_reference", "collective_pilot", "ectomorph", "endomorph"]


@pytest.fixture(scope="module")
def studies():
    cache = {}

    def get(preset):
        if preset not in cache:
            model = ArmModel.preset(preset, "right")
            cache[preset] = (model, mm.run_study(model))
        return cache[preset]

    return get


def _activation(model, group):
    a = np.zeros(25)
    for name in group:
        a[model.muscle_names.index(name)] = 1.0
    return a


# ----------------------------------------------------------------------------- sweeps
def test_study_has_the_six_motions_in_thesis_order():
    assert mm.MOTION_KEYS == tuple(SWEEPS)
    for m in mm.MOTIONS:
        assert {(m.key, d.name) for d in m.directions} <= set(GROUPS)


@pytest.mark.parametrize("key", list(SWEEPS))
def test_sweep_angles_and_coordinates(studies, key):
    model, study = studies("thesis_reference")
    r = study[key]
    j, posture, q_start, q_stop, a_start, a_stop = SWEEPS[key]
    n = abs(q_stop - q_start) + 1  # every 1 deg, both ends included
    assert r.joint_index == j and model.joint_names[j] == r.motion.joint
    np.testing.assert_allclose(r.q, D(np.linspace(q_start, q_stop, n)), atol=1e-12)
    np.testing.assert_allclose(r.angle_deg, np.linspace(a_start, a_stop, n), atol=1e-9)
    expected = np.repeat(D(np.asarray(posture, float))[None], n, axis=0)
    expected[:, j] = D(np.linspace(q_start, q_stop, n))
    np.testing.assert_allclose(r.postures, expected, atol=1e-12)
    qd = np.zeros(7)
    qd[j] = np.sign(q_stop - q_start) * OMEGA
    np.testing.assert_allclose(r.qd, qd, atol=1e-15)
    for d in r.motion.directions:
        assert r.moments[d.name].shape == (n,)
    assert r.passive.shape == (n,)


def test_shoulder_sweeps_start_with_the_palm_facing_forward():
    """Arm hanging with q1 = q5 = 0: humerus down, the palm (hand +z at q = 0, palm up)
    facing anteriorly (+x), as thesis 3.6.1.2 asks."""
    model = ArmModel.preset("thesis_reference", "right")
    for key in ("shoulder_abduction", "shoulder_flexion"):
        q = D(np.asarray(mm.motion(key).posture_deg, float))
        _, rot = model.body_poses(q)
        np.testing.assert_allclose(rot[1][:, 0], [0, 0, -1], atol=1e-12)  # humerus down
        np.testing.assert_allclose(rot[4][:, 2], [1, 0, 0], atol=1e-12)  # palm forward


def test_sweep_step_is_configurable():
    q = mm.sweep_coordinates(mm.motion("elbow_flexion"), step_deg=3.0)
    np.testing.assert_allclose(np.degrees(q)[[0, 1, -2, -1]], [0, -3, -138, -140], atol=1e-9)


# ----------------------------------------------------------------------------- physics
@pytest.mark.parametrize("key", list(SWEEPS))
def test_moment_equals_minus_joint_torque_computed_directly(studies, key):
    model, study = studies("thesis_reference")
    r = study[key]
    j, posture, q_start, q_stop, _, _ = SWEEPS[key]
    qd = np.zeros(7)
    qd[j] = np.sign(q_stop - q_start) * OMEGA
    n = r.q.size
    for k in (0, n // 3, n // 2, n - 1):
        q = D(np.asarray(posture, float))
        q[j] = D(q_start + np.sign(q_stop - q_start) * k)
        for d in r.motion.directions:
            sign, group = GROUPS[(key, d.name)]
            tau = model.muscle_torques(q, qd, _activation(model, group))
            assert r.moments[d.name][k] == pytest.approx(sign * tau[j], rel=1e-12, abs=1e-12)
        first_sign = GROUPS[(key, r.motion.directions[0].name)][0]
        tau0 = model.muscle_torques(q, qd, np.zeros(25))
        assert r.passive[k] == pytest.approx(first_sign * tau0[j], rel=1e-12, abs=1e-12)


def test_abduction_moment_is_minus_tau3():
    """Spelled out for the brief's headline case: abduction positive = -tau3."""
    model = ArmModel.preset("thesis_reference", "right")
    r = mm.run_motion(model, mm.motion("shoulder_abduction"))
    q = D([0, 90, -30, 0, 0, 0, 0])
    qd = np.array([0, 0, -OMEGA, 0, 0, 0, 0])
    tau = model.muscle_torques(q, qd, _activation(
        model, ["deltoid_middle", "supraspinatus", "infraspinatus"]))
    assert r.moments["abduction"][30] == pytest.approx(-tau[2], rel=1e-12)


def _sign_cases():
    # Every preset, every group: this caught isotropic hand scaling, which put the radial
    # deviators of the 68 mm Table 14 hand on the ulnar side of the wrist centre.
    for preset in PRESETS:
        for key, direction in GROUPS:
            yield pytest.param(preset, key, direction, id=f"{preset}-{key}-{direction}")


@pytest.mark.parametrize("preset,key,direction", list(_sign_cases()))
def test_groups_act_in_their_anatomical_direction(studies, preset, key, direction):
    """Each group's moment, and its active part, is positive in its own direction over at
    least 90 % of the sweep and at its middle."""
    _, study = studies(preset)
    r = study[key]
    for curve in (r.moments[direction], r.active(direction)):
        assert np.mean(curve > 0) >= 0.9, curve
        assert curve[curve.size // 2] > 0


def test_table8_headings_are_swapped_in_the_thesis(studies):
    """Thesis Table 8 lists deltoid middle / infraspinatus / supraspinatus under 'adduce' and
    deltoid anterior / pectoralis major / latissimus dorsi under 'abduce'. In the model the
    first group abducts (-tau3 > 0) and the second adducts over the whole 0-90 deg sweep."""
    model, _ = studies("thesis_reference")
    listed_as_adductors = ["deltoid_middle", "infraspinatus", "supraspinatus"]
    listed_as_abductors = ["deltoid_anterior", "pectoralis_major", "latissimus_dorsi"]
    for abd in range(0, 91, 5):
        q = D([0, 90, -abd, 0, 0, 0, 0])
        tau_a = model.muscle_torques(q, np.zeros(7), _activation(model, listed_as_adductors))
        tau_b = model.muscle_torques(q, np.zeros(7), _activation(model, listed_as_abductors))
        assert -tau_a[2] > 0, abd   # abduction moment
        assert tau_b[2] > 0, abd    # adduction moment


@pytest.mark.parametrize("preset", ["thesis_reference", "collective_pilot"])
@pytest.mark.parametrize("key,direction", list(BANDS))
def test_peaks_within_generous_bands(studies, preset, key, direction):
    _, study = studies(preset)
    peak, _ = study[key].peak(direction)
    lo, hi = BANDS[(key, direction)]
    assert lo <= peak <= hi, f"{preset} {key} {direction}: peak {peak:.1f} N m"


def test_thesis_reference_reproduces_the_thesis_shoulder_peaks(studies):
    """The reference model lands within 5 % of the thesis' 71 / 82 / 107 N m (the elbow, 58 vs
    73 N m, is checked only by its band: see the report in the summary)."""
    _, study = studies("thesis_reference")
    assert study["shoulder_abduction"].peak("abduction")[0] == pytest.approx(71, rel=0.05)
    assert study["shoulder_abduction"].peak("adduction")[0] == pytest.approx(82, rel=0.05)
    assert study["shoulder_flexion"].peak("flexion")[0] == pytest.approx(107, rel=0.05)
    peak, at = study["elbow_flexion"].peak("flexion")
    assert 60 <= at <= 110  # elbow flexors peak at mid-range flexion


def test_summary_rows_carry_the_thesis_peaks(studies):
    _, study = studies("thesis_reference")
    rows = mm.summary_rows(study)
    assert [(r.motion, r.direction) for r in rows] == list(GROUPS)
    thesis = {(r.motion, r.direction): r.thesis_peak_Nm for r in rows}
    assert thesis.pop(("shoulder_abduction", "abduction")) == 71
    assert thesis.pop(("shoulder_abduction", "adduction")) == 82
    assert thesis.pop(("shoulder_flexion", "flexion")) == 107
    assert thesis.pop(("elbow_flexion", "flexion")) == 73
    assert all(v is None for v in thesis.values())
    for r in rows:
        peak, at = study[r.motion].peak(r.direction)
        assert (r.peak_Nm, r.angle_at_peak_deg) == (peak, at)
        assert peak == study[r.motion].moments[r.direction].max()


# ----------------------------------------------------------------------------- files
def test_csv_round_trip(studies, tmp_path):
    _, study = studies("thesis_reference")
    paths, rows = write_results(study, tmp_path / "out")
    assert sorted(p.name for p in paths) == sorted([f"{k}.csv" for k in SWEEPS] + ["summary.csv"])
    for r in study.motions:
        cols = mm_files.read_motion_csv(tmp_path / "out" / f"{r.motion.key}.csv")
        names = mm_files.csv_columns(r.motion)
        assert list(cols) == names
        assert names[0].endswith("_deg") and names[1] == f"{r.motion.joint}_rad"
        expected = [r.angle_deg, r.q] + [r.moments[d.name] for d in r.motion.directions] \
            + [r.passive]
        for name, arr in zip(names, expected):
            np.testing.assert_array_equal(cols[name], arr, err_msg=name)
    text = (tmp_path / "out" / "summary.csv").read_text().splitlines()
    assert text[0].startswith("motion,direction,peak_Nm,angle_at_peak_deg,thesis_peak_Nm")
    assert len(text) == 1 + len(rows)
    assert not list((tmp_path / "out").glob(".*.tmp"))  # no temporary files left behind


@pytest.mark.integration
def test_cli_writes_csvs_pngs_and_prints_the_table(tmp_path, capsys):
    out = tmp_path / "mm"
    assert run_study_cli(["study", "max-moments", "--preset", "thesis_reference",
                          "-o", str(out)]) == 0
    pngs = sorted(out.glob("*.png"))
    assert [p.stem for p in pngs] == sorted(SWEEPS)
    for p in pngs:
        w, h = png_size(p)
        assert w >= 400 and h >= 300
    assert len(list(out.glob("*.csv"))) == 7
    text = capsys.readouterr().out
    assert "thesis_reference" in text and "[N m]" in text
    lines = {tuple(line.split()[:2]): line.split() for line in text.splitlines()
             if len(line.split()) >= 5}
    for (key, direction), thesis in {("shoulder_abduction", "abduction"): "71",
                                     ("shoulder_abduction", "adduction"): "82",
                                     ("shoulder_flexion", "flexion"): "107",
                                     ("elbow_flexion", "flexion"): "73"}.items():
        cells = lines[(key, direction)]
        assert cells[4] == thesis
        assert float(cells[2]) > 0
    # aligned columns: header and the 12 rows have the same width
    table = [line for line in text.splitlines()
             if line.startswith(("motion ", "shoulder_", "elbow_", "forearm_", "wrist_"))]
    assert len(table) == 13 and len({len(line) for line in table}) == 1


@pytest.mark.parametrize("argv,error", [
    (["--preset", "no_such_pilot"], UnknownPresetError),
    (["--preset", "thesis_reference", "--side", "middle"], UnknownSideError),
])
def test_cli_bad_input_raises_model_errors_and_writes_nothing(tmp_path, argv, error):
    out = tmp_path / "mm"
    with pytest.raises(error):
        run_study_cli(["study", "max-moments", *argv, "-o", str(out)])
    assert not out.exists()


def test_cli_requires_preset_and_output(tmp_path):
    with pytest.raises(SystemExit):
        run_study_cli(["study", "max-moments", "-o", str(tmp_path)])
    with pytest.raises(SystemExit):
        run_study_cli(["study", "max-moments", "--preset", "thesis_reference"])
