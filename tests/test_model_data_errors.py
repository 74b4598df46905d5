"""Bad model data and bad arguments raise the model's own errors, naming file and field.

Each case loads a modified copy (in tmp_path) of a shipped YAML file, so the tests follow the
shipped files as they evolve; the unmodified copy must load (control).
"""

import copy

import numpy as np
import pytest
import yaml

from arm_model import ArmModel, ArmModelError, ModelDataError, UnknownPresetError, UnknownSideError
from arm_model import data as model_data

LOADERS = {
    "segments.yaml": model_data.load_presets,
    "muscles.yaml": model_data.load_muscles,
    "geometry.yaml": model_data.load_geometry,
    "joints.yaml": model_data.load_joints,
}


def _shipped(name):
    return yaml.safe_load(model_data.data_path(name).read_text(encoding="utf-8"))


def _write(tmp_path, name, doc):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


def _node(doc, dotted):
    """Parent mapping/list and key of a dotted path like 'muscles[2].L0_mm'."""
    parts = []
    for piece in dotted.split("."):
        if "[" in piece:
            key, idx = piece[:-1].split("[")
            parts += [key, int(idx)]
        else:
            parts.append(piece)
    node = doc
    for p in parts[:-1]:
        node = node[p]
    return node, parts[-1]


# (file, dotted field to break, field named in the error)
MISSING = [
    ("segments.yaml", "presets.ectomorph.segments.hand.mass_kg"),
    ("segments.yaml", "presets.collective_pilot.body_mass_kg"),
    ("muscles.yaml", "muscles[2].L0_mm"),
    ("muscles.yaml", "muscles[24].P2_mm"),
    ("geometry.yaml", "centre_of_mass_mm.radius"),
    ("geometry.yaml", "forearm_axis_offset_mm"),
    ("joints.yaml", "joints[3].range_deg"),
    ("joints.yaml", "joints[0].name"),
]
NON_NUMERIC = [
    ("segments.yaml", "presets.endomorph.segments.humerus.length_mm", "long", None),
    ("segments.yaml", "presets.thesis_reference.stature_cm", "tall", None),
    ("muscles.yaml", "muscles[12].F0_N", "strong", None),
    ("muscles.yaml", "muscles[0].P1_mm", [20, "thirty", 35], "muscles[0].P1_mm[1]"),
    ("geometry.yaml", "forearm_axis_offset_mm", "sixteen", None),
    ("geometry.yaml", "grip_point_mm", [51, 0, True], "grip_point_mm[2]"),
    ("joints.yaml", "joints[3].range_deg", [-150, "zero"], "joints[3].range_deg[1]"),
]


@pytest.mark.parametrize("name", list(LOADERS))
def test_unmodified_copy_loads(tmp_path, name):
    LOADERS[name](_write(tmp_path, name, _shipped(name)))


def _check(excinfo, path, field):
    err = excinfo.value
    assert isinstance(err, ArmModelError)
    text = str(err)
    assert str(path) in text, text
    assert field in text, text
    assert err.field == field
    assert err.path == str(path)
    assert "\n" not in text  # one line, for the CLI


@pytest.mark.parametrize("name, field", MISSING)
def test_missing_field_named(tmp_path, name, field):
    doc = copy.deepcopy(_shipped(name))
    parent, key = _node(doc, field)
    del parent[key]
    path = _write(tmp_path, name, doc)
    with pytest.raises(ModelDataError) as excinfo:
        LOADERS[name](path)
    _check(excinfo, path, field)
    assert "missing" in str(excinfo.value)


@pytest.mark.parametrize("name, field, value, named", NON_NUMERIC)
def test_non_numeric_field_named(tmp_path, name, field, value, named):
    doc = copy.deepcopy(_shipped(name))
    parent, key = _node(doc, field)
    parent[key] = value
    path = _write(tmp_path, name, doc)
    with pytest.raises(ModelDataError) as excinfo:
        LOADERS[name](path)
    _check(excinfo, path, named or field)
    assert "number" in str(excinfo.value)


def test_negative_mass_and_wrong_order_rejected(tmp_path):
    doc = _shipped("segments.yaml")
    doc["presets"]["ectomorph"]["segments"]["ulna"]["mass_kg"] = -0.7
    path = _write(tmp_path, "segments.yaml", doc)
    with pytest.raises(ModelDataError) as excinfo:
        model_data.load_presets(path)
    _check(excinfo, path, "presets.ectomorph.segments.ulna.mass_kg")

    doc = _shipped("muscles.yaml")
    doc["muscles"][3], doc["muscles"][4] = doc["muscles"][4], doc["muscles"][3]
    path = _write(tmp_path, "muscles.yaml", doc)
    with pytest.raises(ModelDataError) as excinfo:
        model_data.load_muscles(path)
    _check(excinfo, path, "muscles[3].number")


def test_malformed_and_missing_files(tmp_path):
    bad = tmp_path / "segments.yaml"
    bad.write_text("presets: [unclosed\n", encoding="utf-8")
    with pytest.raises(ModelDataError) as excinfo:
        model_data.load_presets(bad)
    assert str(bad) in str(excinfo.value)
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ModelDataError) as excinfo:
        model_data.load_joints(missing)
    assert str(missing) in str(excinfo.value)


def test_loaded_units_are_si(tmp_path):
    # a modified value comes through converted: mm -> m, kg mm^2 -> kg m^2, deg -> rad
    doc = _shipped("segments.yaml")
    doc["presets"]["endomorph"]["segments"]["hand"]["length_mm"] = 81
    doc["presets"]["endomorph"]["segments"]["hand"]["inertia_kgmm2"] = [100, 200, 300]
    presets = model_data.load_presets(_write(tmp_path, "segments.yaml", doc))
    hand = presets["endomorph"].segments["hand"]
    assert hand.length == pytest.approx(0.081, rel=1e-15)
    np.testing.assert_allclose(hand.inertia, [1e-4, 2e-4, 3e-4], rtol=1e-15)
    doc = _shipped("joints.yaml")
    doc["joints"][6]["range_deg"] = [-45, 30]
    joints = model_data.load_joints(_write(tmp_path, "joints.yaml", doc))
    np.testing.assert_allclose(joints.ranges[6], [-np.pi / 4, np.pi / 6], rtol=1e-15)


def test_unknown_preset():
    with pytest.raises(UnknownPresetError) as excinfo:
        ArmModel.preset("giant")
    assert isinstance(excinfo.value, ArmModelError)
    assert "giant" in str(excinfo.value)
    assert "thesis_reference" in str(excinfo.value)  # lists the known ones


@pytest.mark.parametrize("side", ["middle", "Left", ""])
def test_unknown_side(side):
    with pytest.raises(UnknownSideError) as excinfo:
        ArmModel.preset("thesis_reference", side)
    assert isinstance(excinfo.value, ArmModelError)
    assert repr(side) in str(excinfo.value)
    arm = ArmModel.preset("thesis_reference")
    with pytest.raises(UnknownSideError):
        ArmModel(arm.params, side)


@pytest.fixture(scope="module")
def arm():
    return ArmModel.preset("collective_pilot", "left")


@pytest.mark.parametrize("q", [np.zeros(6), np.zeros(8), np.zeros((7, 1)), np.zeros((2, 6)),
                               0.0, [0.0] * 25])
def test_wrong_q_shape(arm, q):
    for call in (arm.hand_pose, arm.hand_jacobian, arm.muscle_lengths,
                 arm.muscle_length_jacobian, arm.mass_matrix, arm.gravity_torque,
                 arm.potential_energy, arm.body_poses):
        with pytest.raises(ArmModelError, match=r"q must have shape \(7,\)"):
            call(q)
    with pytest.raises(ArmModelError):
        arm.inverse_dynamics(q, np.zeros(7), np.zeros(7))


def test_a_stack_of_postures_is_only_for_the_batch_entry_points(arm):
    stack = np.zeros((1, 7))
    assert arm.hand_pose(stack)[0].shape == (1, 3)
    assert arm.mass_matrix(stack).shape == (1, 7, 7)
    for call in (arm.hand_jacobian, arm.potential_energy, arm.body_poses):
        with pytest.raises(ArmModelError, match=r"q must have shape \(7,\)"):
            call(stack)
    with pytest.raises(ArmModelError, match=r"qd must have shape \(1, 7\)"):
        arm.inverse_dynamics(stack, np.zeros(7), stack)


def test_wrong_velocity_and_acceleration_shapes(arm):
    q = np.zeros(7)
    with pytest.raises(ArmModelError, match="qd"):
        arm.inverse_dynamics(q, np.zeros(6), np.zeros(7))
    with pytest.raises(ArmModelError, match="qdd"):
        arm.inverse_dynamics(q, np.zeros(7), np.zeros(3))
    with pytest.raises(ArmModelError, match="qd"):
        arm.hand_bias(q, np.zeros(8))
    with pytest.raises(ArmModelError, match="qd"):
        arm.kinetic_energy(q, np.zeros((7, 7)))
    with pytest.raises(ArmModelError, match="base_acceleration"):
        arm.inverse_dynamics(q, q, q, base_acceleration=[0.0, 9.8])


def test_bad_placement(arm):
    with pytest.raises(ArmModelError, match="shoulder"):
        ArmModel.preset("thesis_reference", shoulder=[0.0, 0.0])
    with pytest.raises(ArmModelError, match="rotation"):
        ArmModel.preset("thesis_reference", trunk_rotation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ArmModelError, match="rotation"):
        ArmModel.preset("thesis_reference", trunk_rotation=2 * np.eye(3))


# ------------------------------------------------------------------ through the arm CLI
def _arm_cli(*args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "arm_bringup.cli", *args],
                          capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("edit,needle", [
    (("L0_mm: 159, F0_N: 1142.6", "L0_mm: abc, F0_N: 1142.6"),
     "'muscles[2].L0_mm': expected a number"),
    (("L0_mm: 159, F0_N: 1142.6", "F0_N: 1142.6"), "'muscles[2].L0_mm': missing"),
])
@pytest.mark.integration
def test_cli_bad_model_yaml_is_one_line_exit_2(tmp_path, edit, needle):
    from arm_model.data import data_path

    text = data_path("muscles.yaml").read_text()
    assert edit[0] in text
    (tmp_path / "muscles.yaml").write_text(text.replace(edit[0], edit[1]))
    for command in (["model", "info"], ["urdf"], ["model", "posture"]):
        r = _arm_cli(*command, "--model-data", str(tmp_path))
        assert r.returncode == 2, (command, r.stderr)
        assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
        assert str(tmp_path / "muscles.yaml") in r.stderr and needle in r.stderr
        assert r.stdout == ""


@pytest.mark.parametrize("args,needle", [
    (["model", "info", "--preset", "giant"], "unknown preset 'giant'"),
    (["model", "info", "--side", "middle"], "unknown side 'middle'"),
    (["urdf", "--preset", "giant"], "unknown preset 'giant'"),
])
@pytest.mark.integration
def test_cli_unknown_preset_or_side_is_one_line_exit_2(args, needle):
    r = _arm_cli(*args)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and needle in r.stderr
    assert "Traceback" not in r.stderr
