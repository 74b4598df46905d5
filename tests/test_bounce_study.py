"""``arm study bounce`` (arm_bringup.studies.bounce): the study reads the instants a run recorded,
rebuilds the same impedance, closes the bounce loop; its tables agree with the bag and with the
loop recomputed from them; bad input is one line and exit 2; the run report shows it."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from conftest import png_size, run_study_cli, short_log

from arm_bringup.batch import process
from arm_bringup.studies.bounce import compute as bounce
from arm_bringup.studies.bounce import files as bounce_files
from arm_bringup.studies.bounce.inputs import load_pilot_model
from arm_bringup.studies.errors import BounceStudyError
from arm_bringup.studies.results import bounce_csv
from arm_coupling.loop import analyse
from arm_coupling.pilots import second_order
from arm_coupling.rotorcraft import load_rotorcraft
from arm_pipeline import topics as T
from arm_pipeline.codecs import impedance as impedance_codec
from arm_rostools.bags import BagReader, BagWriter

# every test here runs the pipeline on a log first, or an arm command
pytestmark = pytest.mark.integration

@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A run of the first 8 s of the sample (instants at 2.5 and 7.5 s), arm process."""
    tmp = tmp_path_factory.mktemp("bounce")
    log = short_log(tmp, 800)
    return process(log, tmp / "run").output


@pytest.fixture(scope="module")
def study(run_dir):
    return bounce.run_study([run_dir], load_rotorcraft("bo105"))


def _copy(src, dst, *, drop=(), metadata=None):
    """The bag at src rewritten at dst without the ``drop`` topics, with other metadata."""
    reader = BagReader(src)
    meta = dict(reader.custom_metadata) if metadata is None else metadata
    with BagWriter(dst, custom_metadata=meta) as writer:
        kept = [t for t in reader.topics if t.name not in drop]
        for t in kept:
            writer.add_topic(t.name, t.type, t.offered_qos_profiles)
        for m in reader.messages([t.name for t in kept]):
            writer.write(m.topic, m.data, m.log_time_ns, m.publish_time_ns)
    return dst


def test_the_study_uses_the_recorded_instants_and_the_recorded_lever(study, run_dir):
    """Two instants; k, r, m of each feedthrough are the bag's lever message values exactly
    (the study rebuilt the impedance and found the recorded bytes)."""
    run = study.runs[0]
    assert [round(i.t, 3) for i in run.instants] == [2.5, 7.5]
    recorded = [impedance_codec.decode_lever(m.data)
                for m in BagReader(run_dir).messages([T.IMPEDANCE_LEVER])]
    assert len(recorded) == 2
    for inst, lever in zip(run.instants, recorded):
        f = inst.feedthrough
        assert (f.stiffness, f.damping, f.inertia) == (lever.stiffness, lever.damping,
                                                       lever.inertia)
        assert f.acceleration_gain < 0  # the arm sags: the grip goes down
        assert f.natural_frequency == pytest.approx(lever.natural_frequency, rel=1e-12)


def test_the_tables_agree_with_the_loop_recomputed_from_them(study, tmp_path):
    """bounce.csv's critical gearing and bounce mode are what the loop gives for its own
    (k, r, m, b) columns, the loop gain is G_crit |b/k|, and Mayo's
    dynamics were used at the arm's static gain."""
    bounce_files.write_study(study, tmp_path)
    rows = list(csv.DictReader(open(tmp_path / "bounce.csv")))
    assert len(rows) == 2
    craft = load_rotorcraft("bo105")
    for row in rows:
        k, r, m, b = (float(row[c]) for c in ("k_lever_Nm_per_rad", "r_lever_Nms_per_rad",
                                             "m_lever_kgm2", "b_kgm"))
        again = analyse(craft, second_order("x", b, m, r, k), 0.5, 100.0)
        assert float(row["critical_gearing"]) == pytest.approx(again.critical_gearing, rel=1e-4)
        assert float(row["bounce_damping_ratio"]) == pytest.approx(again.bounce_damping_ratio,
                                                                   rel=1e-4)
        gain = float(row["static_gain_rad_per_mps2"])
        assert gain == pytest.approx(b / k, rel=1e-5)
        assert float(row["static_gain_deg_per_g"]) == pytest.approx(
            math.degrees(gain) * 9.80665, rel=1e-5)
        assert float(row["critical_loop_gain_rad_per_mps2"]) == pytest.approx(
            float(row["critical_gearing"]) * abs(gain), rel=1e-5)
        mayo = analyse(craft, bounce.MAYO_MESOMORPH.scaled(gain), 0.5, 100.0)
        assert float(row["mayo_critical_gearing"]) == pytest.approx(mayo.critical_gearing,
                                                                    rel=1e-4)
    for name in ("root_locus.png", "critical_gearing.png", "feedthrough.png"):
        width, height = png_size(tmp_path / name)
        assert width > 500 and height > 300
    locus = list(csv.DictReader(open(tmp_path / "root_locus.csv")))
    assert len(locus) == 240 and float(locus[0]["gearing"]) < float(locus[-1]["gearing"])
    # the open loop's frequency response meets the eigenvalues: where its phase passes 0,
    # G_nom / |G_nom P H| is the reference instant's critical gearing
    run, inst = bounce.reference_instant(study)
    fr = list(csv.DictReader(open(tmp_path / "frequency_response.csv")))
    deg = np.array([float(r["loop_arm_deg"]) for r in fr])
    mag = np.array([float(r["loop_arm_abs"]) for r in fr])
    i = int(np.flatnonzero((np.sign(deg[:-1]) != np.sign(deg[1:])) & (abs(deg[:-1]) < 90))[0])
    w = deg[i] / (deg[i] - deg[i + 1])
    at_zero = mag[i] + w * (mag[i + 1] - mag[i])
    assert 0.5 / at_zero == pytest.approx(inst.arm.critical_gearing, rel=0.01)
    summary = list(csv.DictReader(open(tmp_path / "summary.csv")))
    assert summary[0]["instants"] == "2"
    # the run's own rows, for its report
    assert (bounce_csv(study.runs[0].path)).read_text() == \
        (tmp_path / "bounce.csv").read_text()
    # neither instant's arm is stable with the full stiffness: no nonlinear run, a note says so
    nonlinear = list(csv.DictReader(open(tmp_path / "nonlinear_modes.csv")))
    assert len(nonlinear) == 1 and nonlinear[0]["gearing"] == ""
    assert "falls away from its posture" in nonlinear[0]["note"]
    assert not (tmp_path / "nonlinear.png").exists()


def test_a_run_recomputed_with_other_settings_is_refused(run_dir, tmp_path):
    """The metadata says endomorph: the rebuilt lever differs from the recorded one."""
    meta = dict(BagReader(run_dir).custom_metadata)
    meta["preset"] = "endomorph"
    bag = _copy(run_dir, tmp_path / "lying", metadata=meta)
    with pytest.raises(BounceStudyError, match="differs from the recorded one"):
        bounce.analyse_run(bag, load_rotorcraft("bo105"))


@pytest.mark.parametrize("case, message", [
    ("no impedance", "no /arm/impedance/lever messages"),
    ("no metadata", "records no preset and cockpit"),
    ("no activations", "no /arm/muscle_activations messages"),
])
def test_runs_the_study_cannot_use_give_one_line_and_exit_2(run_dir, tmp_path, capsys, case,
                                                            message):
    if case == "no impedance":
        bag = _copy(run_dir, tmp_path / "bag", drop=(T.IMPEDANCE_LEVER,))
    elif case == "no metadata":
        bag = _copy(run_dir, tmp_path / "bag", metadata={})
    else:
        bag = _copy(run_dir, tmp_path / "bag", drop=(T.MUSCLE_ACTIVATIONS,))
    from arm_bringup.cli.main import main

    code = main(["study", "bounce", str(bag), "-o", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0] and str(bag) in err[0]
    assert not (tmp_path / "out" / "bounce.csv").exists()


@pytest.mark.parametrize("content, message", [
    ("name: heli\nmass: -2000\n", "missing keys"),
    ("name: heli\nmass: -2000.0\nrotor_radius: 4.9\nrotor_speed: 44\nblades: 4\nchord: 0.27\n"
     "lift_slope: 6\nflap_inertia: 230\nflap_frequency_ratio: 1.1\n", "mass must be a positive"),
    # blades this light could not carry this first moment: the heave-flap mass matrix would be
    # indefinite, and the vehicle alone unstable
    ("name: heli\nmass: 100.0\nrotor_radius: 4.9\nrotor_speed: 44\nblades: 4\nchord: 0.27\n"
     "lift_slope: 6\nflap_inertia: 230\nflap_frequency_ratio: 1.1\nblade_first_moment: 100\n",
     "must be below M I_beta"),
])
def test_a_non_physical_rotorcraft_is_one_line_and_exit_2(run_dir, tmp_path, capsys, content,
                                                          message):
    heli = tmp_path / "heli.yaml"
    heli.write_text(content)
    from arm_bringup.cli.main import main

    code = main(["study", "bounce", str(run_dir), "-o", str(tmp_path / "out"), "--rotorcraft",
                 str(heli)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0] and "heli.yaml" in err[0]


def test_a_pilot_model_file_is_checked_and_analysed(run_dir, tmp_path, capsys):
    bad = tmp_path / "unstable.yaml"
    bad.write_text("name: u\nnumerator: [0.01]\ndenominator: [1, -1, 100]\nsource: test\n")
    from arm_bringup.cli.main import main

    assert main(["study", "bounce", str(run_dir), "-o", str(tmp_path / "o1"), "--pilot-model",
                 str(bad)]) == 2
    assert "must be stable" in capsys.readouterr().err
    good = tmp_path / "pilot.yaml"
    good.write_text("name: published\nnumerator: [-0.02]\ndenominator: [0.01, 0.3, 1]\n"
                    "source: a test model\n")
    assert run_study_cli(["study", "bounce", str(run_dir), "-o", str(tmp_path / "o2"),
                          "--pilot-model", str(good)]) == 0
    rows = {r["pilot"]: r for r in csv.DictReader(open(tmp_path / "o2" / "pilots.csv"))}
    direct = analyse(load_rotorcraft("bo105"),
                     load_pilot_model(good), 0.5, 100.0)
    assert float(rows["published"]["critical_gearing"]) == pytest.approx(
        direct.critical_gearing, rel=1e-5)
    assert "published" in capsys.readouterr().out


def test_a_log_is_processed_for_each_tlam_level_and_co_contraction_stiffens(tmp_path, capsys):
    log = short_log(tmp_path, 300)  # one instant, 2.5 s
    out = tmp_path / "study"
    assert run_study_cli(["study", "bounce", str(log), "-o", str(out), "--tlam", "0,1"]) == 0
    rows = list(csv.DictReader(open(out / "bounce.csv")))
    assert [float(r["tlam_level"]) for r in rows] == [0.0, 1.0]
    k0, k1 = (float(r["k_lever_Nm_per_rad"]) for r in rows)
    assert k1 > 2 * k0
    assert len(list((out / "runs").iterdir())) == 3  # two runs and results.csv
    printed = capsys.readouterr().out
    assert "collective_pilot, relaxed" in printed and "TLAM 1" in printed
    # the co-contracted lever is overdamped, and the table says its f_n is the undamped one
    zeta = [float(r["damping_ratio"]) for r in rows]
    assert zeta[0] < 1 < zeta[1]
    assert printed.count("overdamped") == 1 and "TLAM 1" in [
        line for line in printed.splitlines() if "overdamped" in line][0]
    # DIR/runs is a sweep folder: its comparison page shows the study, medians as in the CSV
    from arm_bringup.studies.report.sweep_report import write_sweep_report

    text = write_sweep_report(out / "runs").read_text()
    assert "id=\"bounce_runs\"" in text
    assert text.count("(undamped: zeta &gt; 1, overdamped)") == 1  # the TLAM 1 row only
    table = list(csv.DictReader(open(out / "runs" / "report" / "bounce_runs.csv")))
    assert [float(r["critical gearing median"]) for r in table] == pytest.approx(
        [float(r["critical_gearing"]) for r in rows], rel=1e-9)


def test_the_run_report_shows_the_bounce_study(study, run_dir, tmp_path):
    from arm_bringup.studies.report.page import write_report

    bounce_files.write_study(study, tmp_path / "study")
    index = write_report(run_dir, tmp_path / "report")
    text = index.read_text()
    assert "id=\"bounce\"" in text and "bounce.png" in text
    assert png_size(tmp_path / "report" / "bounce.png")[0] > 500
    rows = list(csv.DictReader(open(tmp_path / "report" / "bounce.csv")))
    np.testing.assert_allclose([float(r["critical gearing [rad/rad]"]) for r in rows],
                               [i.arm.critical_gearing for i in study.runs[0].instants],
                               rtol=1e-4)
    bounce_csv(run_dir).unlink()
    text = write_report(run_dir, tmp_path / "report2").read_text()
    assert "id=\"bounce\"" not in text and "no &lt;bag&gt;/bounce/bounce.csv" in text


def test_every_recorded_instant_is_rebuilt_whatever_the_schedule(tmp_path):
    """A run that also computed every 1000th sample: the study rebuilds all its lever
    instants (each one's bytes checked), not only the frozen ones."""
    log = short_log(tmp_path, 300)
    bag = process(log, tmp_path / "run", parameters={"every_samples": 1000}).output
    stamps = [m.log_time_ns for m in BagReader(bag).messages([T.IMPEDANCE_LEVER])]
    assert len(stamps) == 4  # 0, 1, 2 s and the frozen 2.5 s
    run = bounce.analyse_run(bag, load_rotorcraft("bo105"))
    assert [round(i.t, 3) for i in run.instants] == [0.0, 1.0, 2.0, 2.5]


def test_the_loop_elements_enter_every_table(run_dir, tmp_path, capsys):
    """``--inflow dynamic --actuator 10,0.7 --delay 0.01``: each instant's G_crit and margins are
    what arm_coupling gives for its own (k, r, m, b) with the same elements, the gain margin is
    20 log10(G_crit/G_nom), every row names the elements, and the lags lower G_crit."""
    from arm_coupling.elements import Actuator, ForwardPath
    from arm_coupling.loop import BounceLoop, margins

    out = tmp_path / "out"
    assert run_study_cli(["study", "bounce", str(run_dir), "-o", str(out), "--inflow", "dynamic",
                          "--actuator", "10,0.7", "--delay", "0.01"]) == 0
    printed = capsys.readouterr().out
    assert "loop elements: dynamic inflow; delay 10 ms (Padé 6), actuator 10 Hz ζ 0.7" in printed
    # the gearing in the units analysts read: 1/G = 2 deg of lever per deg of pitch, over 35 deg
    assert "0.5 deg of blade pitch per deg of lever; 5.71 % of the collective lever's 35 deg " \
        "travel per deg of collective pitch" in printed
    rows = list(csv.DictReader(open(out / "bounce.csv")))
    craft, path = load_rotorcraft("bo105"), ForwardPath(0.01, Actuator(10.0, 0.7))
    for row in rows:
        k, r, m, b = (float(row[c]) for c in ("k_lever_Nm_per_rad", "r_lever_Nms_per_rad",
                                             "m_lever_kgm2", "b_kgm"))
        pilot = second_order("x", b, m, r, k)
        again = analyse(craft, pilot, 0.5, 100.0, "dynamic", path)
        assert float(row["critical_gearing"]) == pytest.approx(again.critical_gearing, rel=1e-4)
        assert float(row["gain_margin_db"]) == pytest.approx(
            20 * math.log10(float(row["critical_gearing"]) / 0.5), rel=1e-9)
        m_again = margins(BounceLoop(craft, pilot, "dynamic", path), 0.5, again.critical_gearing)
        assert float(row["heave_damping_change"]) == pytest.approx(m_again.heave_damping_change,
                                                                   rel=1e-6)
        assert row["loop_elements"] == "dynamic inflow; delay 10 ms (Padé 6), actuator 10 Hz ζ 0.7"
        without = analyse(craft, pilot, 0.5, 100.0)
        assert float(row["critical_gearing"]) < 0.5 * without.critical_gearing


@pytest.mark.parametrize("argv", [["--actuator", "0,0.7"], ["--actuator", "10"],
                                  ["--actuator", "10,-0.7"], ["--delay", "-0.01"],
                                  ["--delay", "inf"], ["--inflow", "vortex"]])
def test_non_physical_loop_elements_are_one_line_and_exit_2(run_dir, tmp_path, capsys, argv):
    from arm_bringup.cli.main import main

    with pytest.raises(SystemExit) as exc:
        main(["study", "bounce", str(run_dir), "-o", str(tmp_path / "out"), *argv])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and "error:" in err
    assert not (tmp_path / "out").exists()


def test_the_sensitivity_table_spans_the_elements_and_the_pilots(study, run_dir, tmp_path):
    """Without elements given, two combinations (the inflow on and off) per pilot. The thesis'
    pilot with the quasi-steady inflow is the study's arm; Mayo's critical static feedthrough
    is its critical loop gain over G_nom, in deg/g, and does not depend on the gain it was
    closed at; a variant that is not stable on its own counts no stable instant."""
    from arm_bringup.studies.bounce import sensitivity

    rows = sensitivity.sensitivity(study)
    pilots = {r.pilot for r in rows}
    assert pilots == {*bounce.VARIANT_PILOTS} - {"intrinsic+reflex"} | {"Mayo mesomorph"}
    assert len(rows) == 2 * len(pilots)
    by = {(r.pilot, r.combination.inflow): r for r in rows}
    s = bounce.summary(study.runs[0])
    thesis = by[("intrinsic", "quasi-steady")]
    assert thesis.critical_gearing_median == pytest.approx(s["critical_gearing_median"],
                                                           rel=1e-6)
    assert thesis.stable_instants == 2
    assert thesis.static_gain_median_deg_per_g == pytest.approx(s["static_gain_deg_per_g"],
                                                                rel=1e-6)
    assert thesis.gain_margin_db_median == pytest.approx(
        np.median([20 * math.log10(i.arm.critical_gearing / 0.5)
                   for i in study.runs[0].instants]), rel=1e-6)
    mayo = by[("Mayo mesomorph", "quasi-steady")]
    loop_gains = [bounce.loop_gain(i.mayo, i.feedthrough.static_gain)
                  for i in study.runs[0].instants]
    assert mayo.critical_loop_gain_median == pytest.approx(np.median(loop_gains), rel=1e-6)
    assert mayo.critical_static_feedthrough_median_deg_per_g == pytest.approx(
        math.degrees(np.median(loop_gains) / 0.5) * 9.80665, rel=1e-6)
    assert mayo.critical_gearing_median is None  # gain-dependent: never reported for Mayo
    # at another gain, Mayo's shape goes critical at the same static feedthrough
    other = analyse(load_rotorcraft("bo105"), bounce.MAYO_MESOMORPH.scaled(-0.01), 0.5)
    assert other.critical_gearing * 0.01 == pytest.approx(np.median(loop_gains), rel=1e-6)
    # dynamic inflow lowers every stable pilot's critical feedthrough
    for name in pilots:
        q, d = by[(name, "quasi-steady")], by[(name, "dynamic")]
        if q.critical_loop_gain_median is not None and q.stable_instants:
            assert d.critical_loop_gain_median < q.critical_loop_gain_median
    assert by[("full", "quasi-steady")].stable_instants == 0  # negative k at both instants
    bounce_files.write_study(study, tmp_path, rows)
    table = list(csv.DictReader(open(tmp_path / "sensitivity.csv")))
    assert len(table) == len(rows) and table[0]["pilot"] == "intrinsic"


def test_the_coupled_simulation_grows_and_decays_at_the_eigenvalues(run_dir, tmp_path):
    """With every lag on, the reference instant's arm and the vehicle integrated in time at
    0.9 and 1.1 G_crit: the bounce mode's rates and frequencies measured from the time
    histories are within 1 % of the eigenvalues; the gust response decays below G_crit and
    grows past it; the files hold the same numbers."""
    from arm_coupling.elements import Actuator, ForwardPath

    study = bounce.run_study([run_dir], load_rotorcraft("bo105"), inflow="dynamic",
                             loop_path=ForwardPath(0.01, Actuator(10.0, 0.7)))
    runs = bounce.coupled(study)
    assert [c.factor for c in runs] == [0.9, 1.1]
    below, past = runs
    assert below.root.real < 0 < past.root.real
    for c in runs:
        assert c.measured[0] == pytest.approx(c.root.real, rel=0.01)
        assert c.measured[1] == pytest.approx(c.root.imag, rel=0.01)
    late = past.t > 0.75 * past.t[-1]
    early = past.t < 0.25 * past.t[-1]
    assert np.abs(past.lever_angle[late]).max() > 10 * np.abs(past.lever_angle[early]).max()
    assert np.abs(below.lever_angle[late]).max() < np.abs(below.lever_angle[early]).max()
    bounce_files.write_study(study, tmp_path, [])
    modes = list(csv.DictReader(open(tmp_path / "coupled_modes.csv")))
    assert [float(m["gearing"]) for m in modes] == pytest.approx([c.gearing for c in runs])
    assert all(abs(float(m["real_relative_error"])) < 0.01 for m in modes)
    history = list(csv.DictReader(open(tmp_path / "coupled.csv")))
    assert len(history) == len(past.t)
    assert png_size(tmp_path / "coupled.png")[0] > 800
