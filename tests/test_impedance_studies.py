"""The impedance studies (issue 10 item 4): `arm study tlam` (thesis 4.3.4, Figs. 44-45) and
`arm study body-types` (4.3.5, Fig. 46). The studies' compute parts (arm_bringup.studies.tlam
and .body_types) against direct recomputations with linearise/sweep at the collective frames
of tests/data/ik_reference; the CLI's printed numbers and CSVs against the same recomputation
and against themselves (round trip); the checks the issue asks for (torques unchanged,
activations in [0, 1], every pilot at the grip); bad input as one line and exit 2."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from conftest import SAMPLE, png_size, run_study_cli, short_log

from arm_bringup.studies import results
from arm_bringup.studies import thesis as thesis_figures
from arm_bringup.studies import trace as study_trace
from arm_bringup.studies.body_types import compute as body_types_compute
from arm_bringup.studies.body_types import files as body_types_files
from arm_bringup.studies.tlam import compute as tlam_compute
from arm_bringup.studies.tlam import files as tlam_files
from arm_impedance.errors import ImpedanceInputError
from arm_impedance.linearisation import linearise
from arm_impedance.tlam import sweep
from arm_model import ArmModel


def _row_27_5(frames) -> int:
    return int(np.argmin(np.abs(frames[0] - thesis_figures.THESIS_TLAM_TIME_S)))


@pytest.fixture(scope="module")
def tlam(instants):
    model, frames = instants
    t, q, qd, a, g = frames
    i = _row_27_5(frames)
    return tlam_compute.tlam_study(model, t[i], 0.33, q[i], qd[i], a[i], g[i], levels=11)


# ---------------------------------------------------------------------------- instants
def test_frozen_rows_are_every_5_s_from_2_5_s_on_the_1_khz_grid():
    t = np.arange(60001) / 1000.0
    rows = study_trace.frozen_rows(t)
    np.testing.assert_allclose(t[rows], 2.5 + 5.0 * np.arange(12), atol=1e-12)
    # a log that starts at 3 s: its first instant is 7.5 s
    late = study_trace.frozen_rows(t[3000:])
    assert late[0] == 4500 and len(late) == 11
    with pytest.raises(ImpedanceInputError, match="no frozen instant"):
        study_trace.frozen_rows(t[:2000])
    with pytest.raises(ImpedanceInputError, match="increasing"):
        study_trace.frozen_rows(t[::-1])


def test_row_at_refuses_times_outside_the_log_and_in_gaps():
    t = np.r_[np.arange(0, 1.0, 0.001), np.arange(2.0, 3.0, 0.001)]
    assert study_trace.row_at(t, 0.5) == 500
    for bad in (-0.1, 3.5, math.nan, math.inf):
        with pytest.raises(ImpedanceInputError, match="outside the log"):
            study_trace.row_at(t, bad)
    with pytest.raises(ImpedanceInputError, match="gap"):
        study_trace.row_at(t, 1.5)


def test_crossing_interpolates_the_first_level_that_reaches_a_target():
    k = np.array([0.0, 1.0, 2.0, 3.0])
    gain = np.array([1.0, 1.2, 1.6, 1.1])
    assert tlam_compute.crossing(k, gain, 1.4) == pytest.approx(1.5)
    assert tlam_compute.crossing(k, gain, 1.0) == 0.0
    assert math.isnan(tlam_compute.crossing(k, gain, 2.0))
    assert tlam_compute.interpolate(k, gain, 1.5) == pytest.approx(1.4)
    assert math.isnan(tlam_compute.interpolate(k, gain, math.nan))


# ---------------------------------------------------------------------------- TLAM core
def test_tlam_study_is_the_sweep_and_keeps_the_torques(instants, tlam):
    model, frames = instants
    t, q, qd, a, g = frames
    i = _row_27_5(frames)
    direct = sweep(model, q[i], qd[i], a[i], g[i], levels=11)
    s = tlam.sweep
    np.testing.assert_array_equal(s.k, direct.k)
    np.testing.assert_array_equal(s.impedance.hand.stiffness, direct.impedance.hand.stiffness)
    np.testing.assert_array_equal(s.impedance.lever.damping, direct.impedance.lever.damping)
    # the checks: torques unchanged (recomputed from the model, not the sweep's own),
    # activations in [0, 1] with one muscle at 1
    tau = np.array([model.muscle_torques(q[i], qd[i], ak) for ak in s.activations])
    assert np.abs(tau - tau[0]).max() < 1e-9
    assert s.activations.min() >= 0.0 and s.activations.max() <= 1.0 + 1e-12
    assert s.activations[-1].max() == pytest.approx(1.0, abs=1e-12)


def test_shown_modes_are_torque_less_and_scaled_to_max_one(instants, tlam):
    modes = tlam.shown_modes()
    assert modes.shape == (25, tlam_compute.SHOWN_MODES)
    np.testing.assert_allclose(modes.max(axis=0), 1.0, rtol=0, atol=1e-15)
    assert np.all(np.abs(modes) <= 1.0 + 1e-15)
    a = tlam.sweep.modes.matrix
    assert np.abs(a @ modes).max() < 1e-9 * np.abs(a).max()
    assert np.abs(a @ tlam.direction).max() < 1e-9 * np.abs(a).max()


def test_tlam_csvs_round_trip(tlam):
    s = tlam.sweep
    cols = results.read_columns_text(tlam_files.tlam_sweep_csv_text(tlam))
    assert list(cols) == tlam_files.tlam_sweep_columns()
    np.testing.assert_array_equal(cols["k"], s.k)
    np.testing.assert_array_equal(cols["mean_stiffness_gain"], s.mean_stiffness_gain)
    np.testing.assert_array_equal(cols["lever_k_Nm_per_rad"], s.impedance.lever.stiffness)
    np.testing.assert_array_equal(cols["torque_change_Nm"], s.torque_change)
    for r, a in enumerate(tlam_files.HAND_AXES):
        for c, b in enumerate(tlam_files.HAND_AXES):
            np.testing.assert_array_equal(cols[f"K_{a}{b}"], s.impedance.hand.stiffness[:, r, c])
            np.testing.assert_array_equal(cols[f"R_{a}{b}"], s.impedance.hand.damping[:, r, c])
    modes = results.read_columns_text(tlam_files.tlam_modes_csv_text(tlam))
    assert tuple(modes["muscle"]) == tlam.muscle_names
    np.testing.assert_array_equal(modes["direction"], tlam.direction)
    np.testing.assert_array_equal(modes["activation_at_kmax"], s.activations[-1])
    np.testing.assert_array_equal(modes["mode_2"], tlam.shown_modes()[:, 1])


def test_tlam_table_states_the_crossings_it_computes(tlam):
    text = tlam_files.format_tlam_table(tlam)
    s = tlam.sweep
    ks = tlam_compute.crossing(s.k, s.mean_stiffness_gain, 1.30)
    assert f"+30 % at k = {ks:.4f}" in text
    assert f"tr K x{s.mean_stiffness_gain[-1]:.2f}" in text
    assert f"k_max = {s.k_max:.4f}" in text


# ---------------------------------------------------------------------------- body types core
def test_reading_b_leaves_the_table_14_pilot_unscaled_and_is_8_7_of_reading_a():
    meso = ArmModel.preset(thesis_figures.MESOMORPH, "left")
    mass = meso.params.preset.body_mass
    assert mass == 70.0
    b = body_types_compute.reading_b_model(meso, mass)
    np.testing.assert_array_equal(b.peak_forces, meso.params.muscles.peak_force)
    for name in thesis_figures.BODY_TYPES:
        a = ArmModel.preset(name, "left")
        rb = body_types_compute.reading_b_model(a, mass)
        assert rb.side == "left" and rb.name == name
        np.testing.assert_allclose(rb.peak_forces / a.peak_forces, 80.0 / 70.0, rtol=1e-14)
        np.testing.assert_allclose(rb.optimal_lengths, a.optimal_lengths, rtol=0, atol=0)
    with pytest.raises(ImpedanceInputError):
        body_types_compute.reading_b_model(meso, 0.0)


def _pilot(model, frames, preset=None, **kw):
    t, q, qd, a, g = frames
    fields = dict(preset=preset or model.name, model=model, t=t, lever_angle=np.zeros(len(t)),
                  q=q, qd=qd, activation=a, lever_twist=g, reserve=0.0, grip_error=0.0,
                  posture_50=q[0], posture_50_unseated=q[0], seat_scale=1.0,
                  seat_shift=np.zeros(3), peak_force_scale=0.875)
    fields.update(kw)
    return body_types_compute.PilotTrace(**fields)


def test_body_type_study_is_linearise_and_its_differences_are_ratios_of_time_means(instants):
    model, frames = instants
    t, q, qd, a, g = frames
    ref = _pilot(model, frames)
    # a second "pilot": the same arm with 10 % more activation everywhere (stiffer)
    other = _pilot(model, frames, preset="endomorph", activation=np.minimum(1.1 * a, 1.0))
    study = body_types_compute.body_type_study([ref, other])
    direct = linearise(model, q, qd, np.minimum(1.1 * a, 1.0), g)
    np.testing.assert_array_equal(study.pilot("endomorph").lever_stiffness,
                                  direct.lever.stiffness)
    base = linearise(model, q, qd, a, g)
    assert study.difference("endomorph", "lever_k") == pytest.approx(
        direct.lever.stiffness.mean() / base.lever.stiffness.mean() - 1.0, rel=1e-12)
    assert study.difference("endomorph", "trace_R") == pytest.approx(
        np.trace(direct.hand.damping, axis1=1, axis2=2).mean()
        / np.trace(base.hand.damping, axis1=1, axis2=2).mean() - 1.0, rel=1e-12)
    assert study.difference(thesis_figures.MESOMORPH, "lever_r") == 0.0
    assert study.difference("endomorph", "lever_k") > 0.0
    cols = results.read_columns_text(body_types_files.body_types_csv_text([study]))
    endo = cols["preset"] == "endomorph"
    np.testing.assert_array_equal(cols["lever_k_Nm_per_rad"][endo], direct.lever.stiffness)
    np.testing.assert_array_equal(cols["K_ryry"][endo], direct.hand.stiffness[:, 4, 4])
    np.testing.assert_array_equal(cols["t"][endo], t)


def test_body_type_study_refuses_mismatched_instants_and_a_missing_reference(instants):
    model, frames = instants
    ref = _pilot(model, frames)
    shifted = _pilot(model, frames, preset="endomorph", t=frames[0] + 1.0)
    with pytest.raises(ImpedanceInputError, match="same instants"):
        body_types_compute.body_type_study([ref, shifted])
    with pytest.raises(ImpedanceInputError, match="reference"):
        body_types_compute.body_type_study([_pilot(model, frames, preset="endomorph")])
    with pytest.raises(ImpedanceInputError, match="reading"):
        body_types_compute.body_type_study([ref], reading="C")


# ---------------------------------------------------------------------------- the CLI
def _number_after(text: str, pattern: str) -> float:
    return float(re.search(pattern + r"\s*([-+]?\d+\.?\d*)", text).group(1))


@pytest.mark.slow
def test_cli_tlam_prints_and_writes_what_a_direct_recomputation_gives(tmp_path, capsys,
                                                                    instants):
    out = tmp_path / "tlam"
    assert run_study_cli(["study", "tlam", str(SAMPLE), "-o", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["tlam.png", "tlam_modes.csv",
                                                     "tlam_sweep.csv"]
    w, h = png_size(out / "tlam.png")
    assert w >= 800 and h >= 800
    text = capsys.readouterr().out
    # the study tracks the log itself; the stored IK reference is the same compiled tracker
    # on the same import, so the recomputation from it agrees to rounding
    model, frames = instants
    t, q, qd, a, g = frames
    i = _row_27_5(frames)
    direct = sweep(model, q[i], qd[i], a[i], g[i], levels=11)
    cols = results.read_columns(out / "tlam_sweep.csv")
    np.testing.assert_allclose(cols["k"], direct.k, rtol=1e-6)
    np.testing.assert_allclose(cols["trace_K"], np.trace(direct.impedance.hand.stiffness,
                                                         axis1=1, axis2=2), rtol=1e-6)
    np.testing.assert_allclose(cols["lever_r_Nms_per_rad"], direct.impedance.lever.damping,
                               rtol=1e-6)
    assert cols["torque_change_Nm"].max() < 1e-9
    assert cols["activation_min"].min() >= 0.0 and cols["activation_max"].max() <= 1.0 + 1e-12
    assert _number_after(text, r"k_max =") == pytest.approx(direct.k_max, abs=5e-5)
    assert _number_after(text, r"ours tr K x") == pytest.approx(
        direct.mean_stiffness_gain[-1], abs=5e-3)
    assert _number_after(text, r"ours tr R x") == pytest.approx(
        direct.mean_damping_gain[-1], abs=5e-3)
    assert "t = 27.5 s" in text and "thesis up to +30 %" in text and "thesis up to x4" in text
    # the table's rows are the CSV's (k and tr K columns)
    rows = [line.split() for line in text.splitlines()
            if re.match(r"^\s+\d\.\d{4}\s+\d\.\d{2}\s", line)]
    assert len(rows) == 11
    np.testing.assert_allclose([float(r[0]) for r in rows], cols["k"], atol=5e-5)
    np.testing.assert_allclose([float(r[2]) for r in rows], cols["trace_K"], atol=5e-3)


@pytest.fixture(scope="module")
def body_types_run(tmp_path_factory):
    """`arm study body-types` on the shipped sample once: (output dir, printed text)."""
    import contextlib
    import io

    out = tmp_path_factory.mktemp("bt") / "out"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert run_study_cli(["study", "body-types", str(SAMPLE), "-o", str(out)]) == 0
    return out, buf.getvalue()


@pytest.mark.slow
def test_cli_body_types_every_pilot_holds_the_grip_at_every_instant(body_types_run):
    out, _ = body_types_run
    assert sorted(p.name for p in out.iterdir()) == ["body_types.csv", "body_types.png",
                                                     "postures.csv"]
    w, h = png_size(out / "body_types.png")
    assert w >= 800 and h >= 800
    cols = results.read_columns(out / "body_types.csv")
    assert set(cols["reading"]) == {"A", "B"}
    for reading in ("A", "B"):
        for preset in thesis_figures.BODY_TYPES:
            rows = (cols["reading"] == reading) & (cols["preset"] == preset)
            np.testing.assert_allclose(cols["t"][rows], 2.5 + 5.0 * np.arange(12), atol=1e-9)
            assert cols["grip_error_m"][rows].max() < 1e-9
            assert cols["reserve_max_Nm"][rows].max() == 0.0
            assert cols["activation_max"][rows].max() <= 1.0
    # peak-force readings: A = m/80 for all, B = m/70 (the mesomorph unscaled)
    for preset, mass in (("ectomorph", 60.0), (thesis_figures.MESOMORPH, 70.0),
                         ("endomorph", 90.0)):
        for reading, base in (("A", 80.0), ("B", 70.0)):
            rows = (cols["reading"] == reading) & (cols["preset"] == preset)
            np.testing.assert_allclose(cols["peak_force_scale"][rows], mass / base, rtol=1e-12)


@pytest.mark.slow
def test_cli_body_types_mesomorph_a_equals_the_direct_linearisation(body_types_run, instants):
    out, _ = body_types_run
    model, frames = instants
    t, q, qd, a, g = frames
    direct = linearise(model, q, qd, a, g)
    cols = results.read_columns(out / "body_types.csv")
    rows = (cols["reading"] == "A") & (cols["preset"] == thesis_figures.MESOMORPH)
    np.testing.assert_allclose(cols["lever_k_Nm_per_rad"][rows], direct.lever.stiffness,
                               rtol=1e-6)
    np.testing.assert_allclose(cols["lever_r_Nms_per_rad"][rows], direct.lever.damping,
                               rtol=1e-6)
    np.testing.assert_allclose(cols["trace_K"][rows],
                               np.trace(direct.hand.stiffness, axis1=1, axis2=2), rtol=1e-6)


@pytest.mark.slow
def test_cli_body_types_prints_the_differences_of_its_csv(body_types_run):
    out, text = body_types_run
    cols = results.read_columns(out / "body_types.csv")

    def mean(reading, preset, column):
        rows = (cols["reading"] == reading) & (cols["preset"] == preset)
        return cols[column][rows].mean()

    for reading in ("A", "B"):
        block = text.split(f"reading {reading}:")[1].split("checks:")[0]
        for preset in ("ectomorph", "endomorph"):
            line = next(ln for ln in block.splitlines() if ln.strip().startswith(preset))
            printed = [float(x) for x in re.findall(r"([-+]\d+\.\d) %", line)]
            expected = [100 * (mean(reading, preset, c)
                               / mean(reading, thesis_figures.MESOMORPH, c) - 1)
                        for c in ("lever_k_Nm_per_rad", "lever_r_Nms_per_rad", "trace_K",
                                  "trace_R")]
            np.testing.assert_allclose(printed[:4], expected, atol=0.051)
            thesis = thesis_figures.THESIS_BODY_TYPE_DIFFERENCES[preset]
            beside = re.search(r"([-+]\d+) % / ([-+]\d+) %\s*$", line)
            assert [float(beside.group(1)), float(beside.group(2))] == [100 * thesis[0],
                                                                        100 * thesis[1]]


@pytest.mark.slow
def test_cli_body_types_postures_seated_stay_near_the_mesomorph(body_types_run):
    out, text = body_types_run
    cols = results.read_columns(out / "postures.csv")
    joints = [k for k in cols if k.endswith("_deg")]
    assert len(joints) == 7
    q = {(p, s): np.array([cols[j][(cols["preset"] == p) & (cols["seat"] == s)][0]
                           for j in joints])
         for p in thesis_figures.BODY_TYPES for s in ("seated", "unseated")}
    ref = q[(thesis_figures.MESOMORPH, "seated")]
    for preset in thesis_figures.BODY_TYPES:
        assert np.abs(q[(preset, "seated")] - ref).max() < 4.0
    # as built: the ectomorph cannot reach the grip, the endomorph bends its elbow far more
    assert np.all(np.isnan(q[("ectomorph", "unseated")]))
    elbow = joints.index("elbow_extension_deg")
    assert q[("endomorph", "unseated")][elbow] < -50.0
    assert "out of reach" in text


# ---------------------------------------------------------------------------- bad input
def _main_exit(argv, capsys):
    from arm_bringup.cli.main import main

    code = main(argv)
    err = capsys.readouterr().err
    return code, err


@pytest.mark.parametrize("argv, message", [
    (["study", "tlam", str(SAMPLE), "--preset", "nobody"], "unknown preset 'nobody'"),
    (["study", "tlam", str(SAMPLE), "--time", "75"], "outside the log"),
    (["study", "tlam", "no_such_log.csv"], "no such file"),
    (["study", "body-types", "no_such_log.csv"], "no such file"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    code, err = _main_exit([*argv, "-o", str(out)], capsys)
    assert code == 2
    assert err.startswith("arm: error: ") and err.count("\n") == 1 and message in err
    assert "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("study", ["tlam", "body-types"])
def test_a_corrupt_log_is_one_line_naming_the_file_and_exit_2(tmp_path, capsys, study):
    log = short_log(tmp_path, 300)
    lines = log.read_text().splitlines()
    lines[-5] = lines[-5].split(",")[0] + ",abc" + "".join(
        "," + c for c in lines[-5].split(",")[2:])
    log.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out"
    code, err = _main_exit(["study", study, str(log), "-o", str(out)], capsys)
    assert code == 2 and err.count("\n") == 1
    assert "short.csv" in err and "non-numeric" in err
    assert not out.exists()


def test_a_log_without_a_frozen_instant_is_one_line_and_exit_2(tmp_path, capsys):
    log = short_log(tmp_path, 200)  # 2 s: the first frozen instant is 2.5 s
    out = tmp_path / "out"
    code, err = _main_exit(["study", "body-types", str(log), "-o", str(out)], capsys)
    assert code == 2 and err.count("\n") == 1 and "no frozen instant" in err
    assert not out.exists()


@pytest.mark.parametrize("argv", [["--levels", "1"], ["--levels", "x"], ["--time", "nan"]])
def test_bad_arguments_exit_2(tmp_path, argv):
    from arm_bringup.cli.main import main

    with pytest.raises(SystemExit) as exc:
        main(["study", "tlam", *argv, "-o", str(tmp_path / "out")])
    assert exc.value.code == 2
    assert not (tmp_path / "out").exists()
