"""Validation study "stepper" (thesis 3.6.2, Fig. 35, after Huang et al.).

The thesis' expectations below (drive, phase order, Huang's bundles) are written out again from
the thesis text, independently of the tables in ``arm_dynamics.stepper``, so that a wrong entry
there fails here. The study's numbers are checked against the model (inverse dynamics, hand
pose) and the cockpit (handlebar arc), not against themselves.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import png_size, run_study_cli

from arm_bringup.studies.stepper import files as st_files
from arm_dynamics import stepper as st
from arm_dynamics.optimisation import RESERVES, SOLVED, STATUS_NAMES
from arm_ik.cockpit import load_cockpit
from arm_ik.errors import IKError
from arm_ik.tracker import LeverIK
from arm_model import ArmModel, UnknownPresetError

# thesis 3.6.2: "amplitude of 8 deg in both directions, and frequency of 1.25 Hz", grip 350 mm
# in x, 100 mm in -y, z = 0 from the shoulder; 1200 mm bar hinged 1200 mm below the grip.
AMPLITUDE_DEG, FREQUENCY_HZ = 8.0, 1.25
GRIP_AT_MID = np.array([0.35, -0.10, 0.0])
BAR = 1.2
# thesis 3.6.2: "In the first part of the cycle, i.e. with the hand pulling toward the body,
# the Deltoid Anterior and the Triceps activate [...] while in the second part, as the hand
# pushes the handle forward, the Biceps and the Deltoid Posterior activate".
EXPECTED = {"deltoid_anterior": "pull", "triceps": "pull",
            "biceps": "push", "deltoid_posterior": "push"}
# Huang's EMG bundles and the model's muscles (heads) that make them up.
HEADS = {"deltoid_anterior": ("deltoid_anterior",),
         "deltoid_posterior": ("deltoid_posterior",),
         "biceps": ("biceps_long", "biceps_short"),
         "triceps": ("triceps_long", "triceps_lateral_medial")}


@pytest.fixture(scope="module")
def cockpit():
    return load_cockpit("stepper")


@pytest.fixture(scope="module")
def study(cockpit):
    ik = LeverIK(ArmModel.preset("thesis_reference", cockpit.side), cockpit)
    return ik, st.run_study(ik)


# ----------------------------------------------------------------------------- the thesis' data
def test_expected_phase_order_is_the_thesis_statement():
    assert {b.key: b.expected for b in st.BUNDLES} == EXPECTED
    assert {b.key: b.muscles for b in st.BUNDLES} == HEADS
    assert [b.key for b in st.BUNDLES] == list(HEADS)  # Fig. 35 order
    assert "pulling toward the body" in st.THESIS_STATEMENT


def test_bundles_are_model_muscles():
    names = ArmModel.preset("thesis_reference", "right").muscle_names
    for muscles in HEADS.values():
        assert set(muscles) <= set(names)
    assert st.REPORTED_MUSCLES == tuple(m for ms in HEADS.values() for m in ms)


def test_the_cockpit_is_the_thesis_stepper(cockpit):
    assert cockpit.side == "right"
    p = cockpit.grip_pose(cockpit.reference_angle).position
    np.testing.assert_allclose(p - cockpit.shoulder, GRIP_AT_MID, atol=1e-12)
    np.testing.assert_allclose(cockpit.pivot, p - [0.0, 0.0, BAR], atol=1e-12)
    assert cockpit.radius == pytest.approx(BAR)


# ----------------------------------------------------------------------------- the drive
def test_default_drive_is_the_thesis_sinusoid_at_1khz():
    d = st.StepperDrive()
    assert math.degrees(d.amplitude) == pytest.approx(AMPLITUDE_DEG)
    assert d.frequency == FREQUENCY_HZ
    assert d.samples_per_cycle == 800 and d.dt == pytest.approx(1e-3, rel=1e-12)
    assert d.cycles >= 3 and d.transient_cycles == 1
    t = d.time()
    assert t.size == d.cycles * 800 and t[0] == 0.0
    angle, _, _ = d.motion(t)
    assert np.degrees(angle).min() == pytest.approx(-AMPLITUDE_DEG)
    assert np.degrees(angle).max() == pytest.approx(AMPLITUDE_DEG, abs=1e-9)


@pytest.mark.parametrize("sign", [1, -1])
def test_drive_rate_and_acceleration_are_the_derivatives(sign):
    d = st.StepperDrive()
    t = d.time()
    angle, rate, acc = d.motion(t, centre=0.1, sign=sign)
    h, w = d.dt, 2 * math.pi * FREQUENCY_HZ
    bound = 2 * (h * w) ** 2 / 6  # relative truncation error of a central difference, x2
    np.testing.assert_allclose((angle[2:] - angle[:-2]) / (2 * h), rate[1:-1],
                               atol=bound * np.abs(rate).max())
    np.testing.assert_allclose((rate[2:] - rate[:-2]) / (2 * h), acc[1:-1],
                               atol=bound * np.abs(acc).max())
    assert angle[0] == pytest.approx(0.1 - sign * d.amplitude)
    assert np.abs(acc).max() == pytest.approx(d.amplitude * w * w)


def test_drive_rejects_bad_settings():
    for kwargs in ({"amplitude": 0.0}, {"frequency": -1.0}, {"frequency": math.nan},
                   {"cycles": 1}, {"cycles": 3, "transient_cycles": 3},
                   {"frequency": 200.0}):
        with pytest.raises(ValueError):
            st.StepperDrive(**kwargs)
    assert st.StepperDrive(frequency=3.0).samples_per_cycle % 2 == 0


def test_cycle_starts_at_the_front_turning_point(cockpit):
    assert st.forward_sign(cockpit, 0.0, math.radians(8)) == 1
    flipped = dataclasses.replace(cockpit, direction=-cockpit.direction)
    assert st.forward_sign(flipped, 0.0, math.radians(8)) == -1


def test_pull_is_the_half_where_the_grip_moves_toward_the_body(study, cockpit):
    _, r = study
    vx = np.array([cockpit.grip_twist(a, w)[0] for a, w in zip(r.angle, r.rate)])
    speed = np.abs(vx).max()
    assert np.all(vx[r.pull] <= 1e-12 * speed) and np.all(vx[~r.pull] >= -1e-12 * speed)
    assert r.pull.sum() == (~r.pull).sum()
    # the solved arm's hand too: from the front turning point back, then forward again
    n = r.drive.samples_per_cycle
    x = r.grip[:n, 0]
    assert np.argmax(x) == 0 and np.argmin(x) == n // 2
    assert list(np.unique(r.phase)) == ["pull", "push"]
    # +-8 deg of a 1200 mm bar: about +-167 mm in x (thesis: "approximately +-170 mm")
    travel = 0.5 * (r.grip[:, 0].max() - r.grip[:, 0].min())
    assert travel == pytest.approx(BAR * math.sin(math.radians(AMPLITUDE_DEG)), rel=1e-9)


def test_first_cycle_is_discarded_and_the_rest_is_periodic(study):
    _, r = study
    d = r.drive
    n = d.samples_per_cycle
    assert r.t.size == (d.cycles - d.transient_cycles) * n
    assert r.cycle.min() == d.transient_cycles and r.cycle.max() == d.cycles - 1
    assert r.t[0] == pytest.approx(d.transient_cycles / d.frequency)
    a = r.activation.reshape(-1, n, r.activation.shape[1])
    assert np.abs(a - a[-1]).max() < 1e-3  # the transient is over: the cycles repeat


# ----------------------------------------------------------------------------- the physics
def test_hand_stays_on_the_handlebar_arc(study, cockpit):
    ik, r = study
    points, rotations = ik.model.hand_pose(r.q)
    np.testing.assert_array_equal(points, r.grip)
    for k in range(0, r.t.size, 37):
        target = cockpit.grip_pose(r.angle[k])
        np.testing.assert_allclose(points[k], target.position, atol=1e-9)
        np.testing.assert_allclose(rotations[k], target.rotation, atol=1e-9)
    rho = points - cockpit.pivot
    np.testing.assert_allclose(np.linalg.norm(rho[:, [0, 2]], axis=1), BAR, atol=1e-9)
    np.testing.assert_allclose(points[:, 1], GRIP_AT_MID[1], atol=1e-9)
    assert r.ik_residual.max() < 1e-9


def test_torques_equal_the_models_inverse_dynamics(study):
    ik, r = study
    tau = ik.model.inverse_dynamics(r.q, r.qd, r.qdd)
    np.testing.assert_allclose(r.torque, tau, rtol=1e-9, atol=1e-9)
    # and the motion is not quasi-static: inertia changes the torques by more than 10 %
    still = ik.model.inverse_dynamics(r.q, np.zeros_like(r.q), np.zeros_like(r.q))
    assert np.abs(tau - still).max() > 0.1 * np.abs(still).max()


def test_joints_stay_within_their_ranges(study):
    ik, r = study
    lim = np.asarray(ik.model.joint_limits)
    assert np.all(r.q >= lim[:, 0] - 1e-9) and np.all(r.q <= lim[:, 1] + 1e-9)


@pytest.mark.parametrize("preset", ["collective_pilot", "ectomorph", "endomorph"])
def test_nominal_guess_keeps_every_preset_within_range(cockpit, preset):
    ik = LeverIK(ArmModel.preset(preset, cockpit.side), cockpit)
    r = st.run_study(ik, st.StepperDrive(cycles=2))
    lim = np.asarray(ik.model.joint_limits)
    assert np.all(r.q >= lim[:, 0] - 1e-9) and np.all(r.q <= lim[:, 1] + 1e-9)


def test_reserves_are_zero_or_reported(study):
    _, r = study
    assert set(np.unique(r.status)) <= set(STATUS_NAMES)
    solved = r.status == SOLVED
    assert np.all(r.reserve_max[solved] == 0.0)
    np.testing.assert_array_equal(r.reserve_max, np.abs(r.reserve).max(axis=1))
    health = st_files.describe_health(r)
    assert "reserves max |r|" in health and f"(of {r.t.size})" in health
    assert np.all(r.activation >= -1e-9) and np.all(r.activation <= 1 + 1e-9)


def test_health_line_reports_reserves_when_there_are_some(study):
    _, r = study
    reserve = r.reserve.copy()
    reserve[5, 3] = -2.5
    status = r.status.copy()
    status[5] = RESERVES
    fake = dataclasses.replace(r, reserve=reserve, status=status)
    health = st_files.describe_health(fake)
    assert "2.5 N m" in health and f"1 {STATUS_NAMES[RESERVES]}" in health
    assert st_files.read_csv_text(st_files.csv_text(fake))["reserve_max_Nm"][5] == 2.5


# ----------------------------------------------------------------------------- the check
def _synthetic(values: dict[str, tuple[float, float]], model_names) -> st.StepperResult:
    """A result with each named muscle at a constant activation per phase (pull, push)."""
    drive = st.StepperDrive(cycles=2, sample_rate=100.0)
    n = drive.samples_per_cycle
    fraction = np.arange(n) / n
    activation = np.zeros((n, len(model_names)))
    for name, (pull, push) in values.items():
        activation[:, list(model_names).index(name)] = np.where(fraction < 0.5, pull, push)
    z1, z7 = np.zeros(n), np.zeros((n, 7))
    return st.StepperResult(
        preset="synthetic", side="right", cockpit="stepper", drive=drive, direction=1,
        initial_posture=np.zeros(7), muscle_names=tuple(model_names), t=z1,
        cycle=np.ones(n, dtype=np.int64), fraction=fraction, angle=z1, rate=z1,
        acceleration=z1, grip=np.zeros((n, 3)), q=z7, qd=z7, qdd=z7,
        ik_residual=np.zeros((n, 3)), activation=activation, torque=z7, reserve=z7,
        status=np.zeros(n, dtype=np.int64), residual=z1)


def test_phase_check_follows_the_means():
    names = ArmModel.preset("thesis_reference", "right").muscle_names
    as_thesis = {"deltoid_anterior": (0.3, 0.1), "triceps_long": (0.2, 0.0),
                 "triceps_lateral_medial": (0.4, 0.1), "biceps_long": (0.0, 0.2),
                 "biceps_short": (0.1, 0.3), "deltoid_posterior": (0.05, 0.2)}
    r = _synthetic(as_thesis, names)
    assert r.order_holds
    c = {x.bundle.key: x for x in r.checks}
    assert c["triceps"].means == pytest.approx({"pull": 0.3, "push": 0.05})
    assert c["biceps"].head_means["biceps_short"] == pytest.approx({"pull": 0.1, "push": 0.3})
    # constant per phase: the peak is the first sample of the more active half
    assert c["deltoid_anterior"].peak_fraction == 0.0 and c["biceps"].peak_fraction == 0.5
    assert "holds (4 of 4 bundles)" in st_files.format_table(r)
    reversed_ = _synthetic({k: v[::-1] for k, v in as_thesis.items()}, names)
    assert not reversed_.order_holds
    assert all(x.observed != x.bundle.expected for x in reversed_.checks)
    assert "does not hold (0 of 4 bundles)" in st_files.format_table(reversed_)
    # equal within the tolerance: neither phase, and the order does not hold
    flat = dict(as_thesis, deltoid_posterior=(0.1, 0.1 + 0.5 * st.ORDER_TOLERANCE))
    c = {x.bundle.key: x for x in _synthetic(flat, names).checks}
    assert c["deltoid_posterior"].observed == "neither" and not c["deltoid_posterior"].holds
    assert sum(x.holds for x in c.values()) == 3


@pytest.mark.parametrize("split", ["motion", "position"])
def test_study_check_matches_the_raw_activations(study, cockpit, split):
    """The study's per-phase means and verdicts, recomputed from its activation array; the
    pull half is where the grip moves toward the body (by motion) or lies behind its mid
    position (by position)."""
    ik, r = study
    names = list(ik.model.muscle_names)
    if split == "motion":
        vx = np.array([cockpit.grip_twist(a, w)[0] for a, w in zip(r.angle, r.rate)])
        # a turning point (v = 0) belongs to the half it starts
        pull = (vx < -1e-9 * np.abs(vx).max()) | (r.fraction == 0.0)
    else:
        mid = cockpit.grip_pose(cockpit.reference_angle).position[0]
        x = np.array([cockpit.grip_pose(a).position[0] for a in r.angle])
        pull = (x < mid - 1e-12) | np.isclose(r.fraction % 0.5, 0.25)
        pull &= ~np.isclose(r.fraction, 0.75)
    np.testing.assert_array_equal(pull, r.pull_half(split))
    for c in r.checks_by(split):
        cols = [names.index(m) for m in HEADS[c.bundle.key]]
        v = r.activation[:, cols].mean(axis=1)
        assert c.means["pull"] == pytest.approx(v[pull].mean(), abs=1e-15)
        assert c.means["push"] == pytest.approx(v[~pull].mean(), abs=1e-15)
        diff = v[pull].mean() - v[~pull].mean()
        observed = "neither" if abs(diff) <= st.ORDER_TOLERANCE else \
            ("pull" if diff > 0 else "push")
        assert c.observed == observed
        assert c.holds == (observed == EXPECTED[c.bundle.key])
    assert r.order_holds == all(c.holds for c in r.checks)
    with pytest.raises(ValueError):
        r.pull_half("phase of the moon")


# ----------------------------------------------------------------------------- files
def test_csv_round_trip(study, tmp_path):
    _, r = study
    path = tmp_path / "stepper.csv"
    path.write_text(st_files.csv_text(r))
    cols = st_files.read_csv(path)
    assert list(cols) == st_files.csv_columns()
    assert list(cols)[:6] == ["time_s", "cycle", "cycle_fraction", "handlebar_angle_deg",
                              "grip_x_m", "phase"]
    np.testing.assert_array_equal(cols["time_s"], r.t)
    np.testing.assert_array_equal(cols["cycle"], r.cycle)
    np.testing.assert_array_equal(cols["cycle_fraction"], r.fraction)
    np.testing.assert_array_equal(cols["handlebar_angle_deg"], np.degrees(r.angle))
    np.testing.assert_array_equal(cols["grip_x_m"], r.grip[:, 0])
    np.testing.assert_array_equal(cols["phase"], r.phase)
    for m in st.REPORTED_MUSCLES:
        np.testing.assert_array_equal(cols[f"{m}_activation"], r.muscle(m))
    np.testing.assert_array_equal(cols["reserve_max_Nm"], r.reserve_max)
    # the per-phase means of the file are the table's
    for c in r.checks:
        v = np.mean([cols[f"{m}_activation"] for m in c.bundle.muscles], axis=0)
        assert v[cols["phase"] == "pull"].mean() == pytest.approx(c.means["pull"])


# ----------------------------------------------------------------------------- the CLI


@pytest.mark.integration
def test_cli_prints_the_table_and_writes_csv_and_png(tmp_path, capsys, study):
    _, r = study
    out = tmp_path / "stepper"
    assert run_study_cli(["study", "stepper", "-o", str(out)]) == 0  # 0 whether the order holds
    assert sorted(p.name for p in out.iterdir()) == ["stepper.csv", "stepper.png"]
    w, h = png_size(out / "stepper.png")
    assert w >= 800 and h >= 600
    cols = st_files.read_csv(out / "stepper.csv")
    np.testing.assert_array_equal(cols["deltoid_anterior_activation"],
                                  r.muscle("deltoid_anterior"))
    text = capsys.readouterr().out
    assert "thesis_reference" in text and "3.6.2" in text
    labels = {b.label for b in st.BUNDLES} | set(HEADS["biceps"]) | set(HEADS["triceps"])
    primary, secondary = text.split("expected order (thesis 3.6.2)")
    rows = {line[:26].strip(): line[26:].split() for line in primary.splitlines()
            if line[:26].strip() in labels}
    assert set(rows) == labels
    for m in HEADS["biceps"] + HEADS["triceps"]:
        assert float(rows[m][0]) == pytest.approx(r.muscle(m)[r.pull].mean(), abs=5e-5)
    for c in r.checks:
        cells = rows[c.bundle.label]
        assert float(cells[0]) == pytest.approx(c.means["pull"], abs=5e-5)
        assert float(cells[1]) == pytest.approx(c.means["push"], abs=5e-5)
        assert cells[2] == EXPECTED[c.bundle.key] and cells[3] == c.observed
        assert cells[5] == ("yes" if c.holds else "no")
    verdict = "holds" if r.order_holds else "does not hold"
    assert secondary.splitlines()[0].endswith(f": {verdict} ({sum(c.holds for c in r.checks)} "
                                              "of 4 bundles)")
    by_position = {line[:26].strip(): line[26:].split() for line in secondary.splitlines()
                   if line[:26].strip() in {b.label for b in st.BUNDLES}}
    for c in r.checks_by(st.BY_POSITION):
        cells = by_position[c.bundle.label]
        assert float(cells[0]) == pytest.approx(c.means["pull"], abs=5e-5)
        assert cells[3] == c.observed and cells[4] == ("yes" if c.holds else "no")
    assert "expected order, split by position: " in secondary
    assert "reserves max |r|" in text


def test_cli_max_moments_still_requires_its_preset(tmp_path):
    with pytest.raises(SystemExit):
        run_study_cli(["study", "max-moments", "-o", str(tmp_path)])


def test_cli_failed_ik_is_one_line_and_exit_2(tmp_path, capsys):
    from arm_bringup.cli.main import main

    out = tmp_path / "st"
    # +-60 deg puts the grip 1.5 m from the shoulder: unreachable
    assert main(["study", "stepper", "--amplitude-deg", "60", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("arm: error: ") and err.count("\n") == 1 and "reach" in err
    assert not out.exists()
    with pytest.raises(IKError):
        run_study_cli(["study", "stepper", "--amplitude-deg", "60", "-o", str(out)])


@pytest.mark.parametrize("argv", [["--cycles", "1"], ["--frequency", "0"],
                                  ["--amplitude-deg", "x"], []])
def test_cli_bad_arguments_exit_2(tmp_path, argv, capsys):
    from arm_bringup.cli.main import main

    tail = [] if argv == [] else ["-o", str(tmp_path / "st")]
    with pytest.raises(SystemExit) as exc:
        main(["study", "stepper", *argv, *tail])
    assert exc.value.code == 2
    assert not (tmp_path / "st").exists()


def test_cli_bad_preset_or_drive_raise_input_errors(tmp_path):
    from arm_bringup.cli.main import main

    with pytest.raises(UnknownPresetError):
        run_study_cli(["study", "stepper", "--preset", "nobody", "-o", str(tmp_path / "a")])
    assert main(["study", "stepper", "--frequency", "300", "-o", str(tmp_path / "b")]) == 2
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@pytest.mark.slow
def test_arm_study_stepper_end_to_end_within_20_s(tmp_path):
    arm = Path(sys.executable).with_name("arm")
    start = time.perf_counter()
    done = subprocess.run([str(arm), "study", "stepper", "-o", str(tmp_path / "st")],
                          capture_output=True, text=True, timeout=120)
    wall = time.perf_counter() - start
    assert done.returncode == 0, done.stderr
    assert wall < 20.0
    assert "expected order (thesis 3.6.2)" in done.stdout
    assert (tmp_path / "st" / "stepper.csv").exists()
    assert (tmp_path / "st" / "stepper.png").exists()
