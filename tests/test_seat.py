"""The cockpit's seat-adjustment rule (arm_ik.cockpit.LeverCockpit.seated): every preset holds
the collective grip in the posture the reference pilot does."""

import numpy as np
import pytest

from arm_ik.cockpit import cockpit_path, load_cockpit
from arm_ik.stage import NOMINAL_GUESS
from arm_ik.tracker import LeverIK
from arm_model import ArmModel
from arm_model.errors import ModelDataError

PRESETS = ("thesis_reference", "collective_pilot", "ectomorph", "endomorph")


def _grip(cockpit):
    return cockpit.grip_pose(cockpit.reference_angle).position - cockpit.shoulder


def test_the_reference_pilot_and_a_fixed_seat_get_the_cockpit_unchanged():
    collective = load_cockpit("collective")
    assert collective.seat_reference == "collective_pilot"
    assert collective.seated(ArmModel.preset("collective_pilot", "left")) is collective
    stepper = load_cockpit("stepper")
    assert stepper.seat_reference == ""
    assert stepper.seated(ArmModel.preset("endomorph", "right")) is stepper


@pytest.mark.parametrize("preset", ("ectomorph", "endomorph", "thesis_reference"))
def test_the_reference_grip_scales_with_the_reach_and_the_lever_keeps_its_shape(preset):
    base = load_cockpit("collective")
    model = ArmModel.preset(preset, "left")
    seated = base.seated(model)
    scale = model.reach / ArmModel.preset("collective_pilot", "left").reach
    assert seated.seat_scale == pytest.approx(scale, rel=1e-15)
    np.testing.assert_allclose(_grip(seated), scale * _grip(base), rtol=0, atol=1e-15)
    # only the pivot moves: radius, direction, hand orientation, travel and trunk stay
    assert seated.radius == base.radius and seated.travel == base.travel
    np.testing.assert_array_equal(seated.direction, base.direction)
    np.testing.assert_array_equal(seated.hand_rotation, base.hand_rotation)
    np.testing.assert_array_equal(seated.trunk_rotation, base.trunk_rotation)
    for percent in (-50.0, 0.0, 50.0):  # the whole arc translated by the same vector
        a = base.angle_from_percent(percent)
        np.testing.assert_allclose(seated.grip_pose(a).position - base.grip_pose(a).position,
                                   seated.pivot - base.pivot, atol=1e-15)


def test_every_preset_reaches_the_grip_in_nearly_the_reference_posture():
    base = load_cockpit("collective")
    postures = {}
    for preset in PRESETS:
        model = ArmModel.preset(preset, "left")
        ik = LeverIK(model, base.seated(model))
        postures[preset] = ik.initial_posture(base.reference_angle, NOMINAL_GUESS)
        grip = ik.model.hand_pose(postures[preset])[0]
        np.testing.assert_allclose(grip, base.seated(model).grip_pose(base.reference_angle)
                                   .position, atol=1e-9)
    ref = postures["collective_pilot"]
    for preset in PRESETS:
        # segment proportions differ a little between presets: within 4 deg, not 30
        assert np.degrees(np.abs(postures[preset] - ref)).max() < 4.0, preset


def test_without_the_adjustment_the_ectomorph_needs_a_straight_arm_and_the_endomorph_bends():
    base = load_cockpit("collective")
    ecto = ArmModel.preset("ectomorph", "left")
    # what the rule exists for: the grip at 99.95 % of the ectomorph's reach
    assert np.linalg.norm(_grip(base)) / ecto.reach > 0.999
    endo = ArmModel.preset("endomorph", "left")
    q = LeverIK(endo, base).initial_posture(base.reference_angle, NOMINAL_GUESS)
    assert np.degrees(q[3]) < -50.0  # elbow flexed far more than the reference's -30 deg


def test_an_unknown_seat_reference_preset_is_refused(tmp_path):
    text = (cockpit_path("collective").read_text()
            .replace("seat_reference_preset: collective_pilot", "seat_reference_preset: nobody"))
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ModelDataError, match="seat_reference_preset"):
        load_cockpit(path)


# -- the stages after the IK: arm_model.seat.seated_arm ---------------------------------------
def _arrays(model, q):
    """What a placement decides: the frame, gravity in it, and the hand relative to the shoulder."""
    position, rotation = model.hand_pose(q)
    return {"trunk_rotation": model.trunk_rotation, "gravity_torque": model.gravity_torque(q),
            "inertial_field": model.inertial_field(), "hand": position - model.shoulder,
            "hand_rotation": rotation}


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("cockpit", ("collective", "stepper"))
def test_the_seat_helper_places_the_arm_as_the_two_old_code_paths_did(preset, cockpit):
    from arm_bringup.stages import settings
    from arm_model.rotations import trunk_recline
    from arm_model.seat import seated_arm

    run = settings(preset, cockpit)
    side, pitch = run["side"], run["trunk_pitch_deg"]
    got = seated_arm(preset, side, pitch)
    # the dynamics and impedance stages' own code before the helper
    old = ArmModel.preset(preset, side)
    old = old.placed(old.shoulder, trunk_recline(pitch))
    # the IK's: the subject placed in its cockpit (from the YAML, not from the run settings)
    ik = load_cockpit(cockpit).place(ArmModel.preset(preset, side))
    assert got.side == old.side == ik.side and got.name == preset
    np.testing.assert_array_equal(got.shoulder, np.zeros(3))
    q = NOMINAL_GUESS
    for reference in (old, ik):
        expected = _arrays(reference, q)
        for key, value in _arrays(got, q).items():
            np.testing.assert_array_equal(value, expected[key], err_msg=key)
