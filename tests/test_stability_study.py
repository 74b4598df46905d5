"""The co-contraction that makes the arm stable (arm_impedance.stabilise) and ``arm study
stability``: the bisection finds a known crossing, the real model's levels follow from
independent recomputations at a_min and at k_max, and the study's files hold what the run's
instants give."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import png_size, run_study_cli, short_log

from arm_bringup.batch import process
from arm_bringup.studies.errors import RunInputError
from arm_bringup.studies.report.page import write_report
from arm_bringup.studies.results import read_rows, stability_csv
from arm_bringup.studies.stability.compute import PEAK_GRID_HZ
from arm_impedance import stabilise
from arm_impedance.constrained import constrained_lever
from arm_impedance.errors import ImpedanceInputError
from arm_impedance.feedthrough import feedthrough
from arm_impedance.linearisation import linearise
from arm_impedance.reflex import ReflexGains
from arm_impedance.seat import SeatBody
from arm_impedance.short_range import short_range_stiffness
from arm_impedance.tlam import sweep
from arm_impedance.variants import variants


def test_the_bisection_finds_a_known_crossing(instants, monkeypatch):
    """A stand-in whose lowest eigenvalue is the mean activation minus a threshold: the level
    is where a_min + f k_max d reaches it, to the tolerance, and so is the activation cost."""
    model, (_, q, qd, a, g) = instants
    real = stabilise.variants
    s = sweep(model, q[4], qd[4], a[4], g[4], levels=2)
    d, k_max = s.combination.direction, s.k_max
    threshold = a[4].mean() + 0.37 * k_max * d.mean()

    def affine(imp, extra=None):
        v = real(imp, extra=extra)
        return dataclasses.replace(v, lowest_stiffness=np.full(4, imp.joint.activation.mean()
                                                               - threshold))

    monkeypatch.setattr(stabilise, "variants", affine)
    r = stabilise.stabilising_level(model, q[4], qd[4], a[4], g[4], tolerance=1e-7)
    assert r.level == pytest.approx(0.37, abs=2e-7) and r.level >= 0.37 - 1e-12
    assert r.mean_activation_increase == pytest.approx(0.37 * k_max * d.mean(), rel=1e-5)
    assert r.k_max == pytest.approx(k_max, rel=1e-12)
    assert not r.stable_at_minimum


def test_the_real_levels_follow_from_a_min_and_k_max(instants):
    """At every instant: λ(0) is the variants' at the static optimisation's a, λ(1) theirs at
    a_min + k_max d, recomputed here; with straight-line paths the co-contraction raises G
    faster than K_θ, so the full stiffness only loses stability along it: no instant is
    stabilised, and the stable ones are so at a_min already."""
    model, (t, q, qd, a, g) = instants
    for k in range(len(t)):
        r = stabilise.stabilising_level(model, q[k], qd[k], a[k], g[k], grid=5)
        at_min = variants(linearise(model, q[k], qd[k], a[k], g[k]))
        assert r.lowest[0] == pytest.approx(at_min.lowest_stiffness[3], rel=1e-10)
        s = sweep(model, q[k], qd[k], a[k], g[k], levels=2)
        at_max = variants(linearise(model, q[k], qd[k], s.activations[1], g[k]))
        assert r.lowest[-1] == pytest.approx(at_max.lowest_stiffness[3], rel=1e-10)
        assert r.lowest[-1] < r.lowest[0] and np.all(np.diff(r.lowest) < 0)
        assert r.level == (0.0 if r.lowest[0] > 0 else None)
        # the thesis' own stiffness is stable all along the co-contraction
        intrinsic = stabilise.stabilising_level(model, q[k], qd[k], a[k], g[k], "intrinsic", 5)
        assert intrinsic.level == 0.0 and np.all(intrinsic.lowest > 0)


def test_bad_arguments_are_refused(instants):
    model, (_, q, qd, a, g) = instants
    with pytest.raises(ImpedanceInputError, match="unknown variant"):
        stabilise.stabilising_level(model, q[0], qd[0], a[0], g[0], "other")
    with pytest.raises(ImpedanceInputError, match="grid"):
        stabilise.stabilising_level(model, q[0], qd[0], a[0], g[0], grid=1)


@pytest.mark.integration
def test_the_study_writes_what_the_run_s_instants_give(tmp_path, instants, capsys):
    """``arm study stability`` on an 8 s run: two instants, rebuilt from the bag, equal to the
    direct computation at the same (q, q̇, a) decoded from the bag; each run's rows beside it."""
    # the cockpit standing still, as the fixture's instants (static optimisation in g alone)
    run = process(short_log(tmp_path, 800), tmp_path / "run",
                  parameters={"airframe_acceleration": False}).output
    index = write_report(run)
    assert 'id="stability"' not in index.read_text()
    assert run_study_cli(["study", "stability", str(run), "-o", str(tmp_path / "out"), "--grid",
                          "5", "--reflex", "1,0.05,0.025"]) == 0
    printed = capsys.readouterr().out
    assert "full stiffness stable at a_min at 0 of 2 instants" in printed
    assert "stabilises 0 of the other 2" in printed and "none up to k_max" in printed
    assert "full stiffness stable at a_min at 2 of 2 instants" in printed  # with the SRS
    # the run's report shows the study from now on
    assert f"updated the report {index}" in printed
    page = index.read_text()
    assert 'id="stability"' in page and "positive on the lever&#x27;s free motions at 0 of 2" \
        in page and page.count("none up to k_max") == 2
    rows = read_rows(tmp_path / "out" / "stability.csv")
    assert [float(r["t [s]"]) for r in rows] == [2.5, 7.5]
    assert read_rows(stability_csv(run)) == rows
    model, (t, q, qd, a, g) = instants
    # the shipped sample's first two frozen instants are the fixture's first two
    for row, k in zip(rows, (0, 1), strict=True):
        v = variants(linearise(model, q[k], qd[k], a[k], g[k]))
        assert float(row["k_lever_full [N m/rad]"]) == pytest.approx(v.lever_stiffness[3],
                                                                     rel=1e-6)
        assert float(row["lowest_stiffness_full [N m/rad]"]) == pytest.approx(
            v.lowest_stiffness[3], rel=1e-6)
        assert row["stabilising_level_full [-]"] == ""  # none up to k_max
        assert float(row["stabilising_level_intrinsic [-]"]) == 0.0
        # with the short-range stiffness: the thesis' lever, and the full stiffness stable
        srs = variants(linearise(model, q[k], qd[k], a[k], g[k]),
                       extra=short_range_stiffness(model, linearise(
                           model, q[k], qd[k], a[k], g[k]).joint))
        assert float(row["srs_k_lever_intrinsic [N m/rad]"]) == pytest.approx(
            srs.lever_stiffness[0], rel=1e-6)
        assert float(row["srs_lowest_stiffness_full [N m/rad]"]) == pytest.approx(
            srs.lowest_stiffness[3], rel=1e-6)
        assert float(row["srs_stabilising_level_full [-]"]) == 0.0
    assert (tmp_path / "out" / "stability.png").stat().st_size > 10_000
    # side by side: the thesis' static gain is the condensed feedthrough's, recomputed here
    side = {r["stiffness"]: r for r in read_rows(tmp_path / "out" / "side_by_side.csv")}
    gains = [feedthrough(model, linearise(model, q[k], qd[k], a[k], g[k])).static_gain
             for k in (0, 1)]
    assert float(side["intrinsic"]["static_gain_median [deg/g]"]) == pytest.approx(
        np.median(gains) * np.degrees(1.0) * 9.80665, rel=1e-9)
    assert float(side["intrinsic"]["k_lever_mean [N m/rad]"]) == pytest.approx(
        np.mean([float(r["k_lever_intrinsic [N m/rad]"]) for r in rows]), rel=1e-12)
    assert side["full"]["stable_instants"] == "0" and side["full+srs"]["stable_instants"] == "2"
    assert float(side["Mayo mesomorph"]["natural_frequency_mean [Hz]"]) == pytest.approx(
        3.7508, abs=1e-4)
    # every term at once (full + SRS, the reflex, the seat), recomputed here
    reflex = ReflexGains(1.0, 0.05, 0.025)
    every = side["full+srs+reflex+seat"]
    assert (every["reflex_length_gain [-]"], every["reflex_delay [s]"], every["seat"]) == \
        ("1.0", "0.025", "on")
    fts, lins = [], []
    for k in (0, 1):
        imp = linearise(model, q[k], qd[k], a[k], g[k])
        a_joint = variants(imp, extra=short_range_stiffness(model, imp.joint)).joint_stiffness[3]
        fts.append(feedthrough(model, imp, joint_stiffness=a_joint, reflex=reflex,
                               seat=SeatBody()))
        lins.append(constrained_lever(model, imp, a_joint, reflex=reflex, seat=SeatBody()))
    assert float(every["static_gain_median [deg/g]"]) == pytest.approx(
        np.median([f.static_gain for f in fts]) * np.degrees(1.0) * 9.80665, rel=1e-6)
    assert float(every["natural_frequency_mean [Hz]"]) == pytest.approx(
        np.mean([f.natural_frequency for f in fts]) / (2 * np.pi), rel=1e-6)
    peaks = [PEAK_GRID_HZ[np.argmax(np.abs(f.response(PEAK_GRID_HZ)))] for f in fts]
    assert float(every["peak_frequency_median [Hz]"]) == pytest.approx(np.median(peaks))
    assert every["damped_instants"] == "2" and side["full"]["damped_instants"] == "0"
    # the model with both free motions: the condensed one's static gain without a reflex
    # (exact at s = 0), the recomputed one with every term
    for name in ("intrinsic", "intrinsic+seat", "gravity"):
        assert float(side[name]["constrained_static_gain_median [deg/g]"]) == pytest.approx(
            float(side[name]["static_gain_median [deg/g]"]), rel=1e-9)
    assert float(every["constrained_static_gain_median [deg/g]"]) == pytest.approx(
        np.median([lin.static_gain for lin in lins]) * np.degrees(1.0) * 9.80665, rel=1e-6)
    # the median |H| of the pilot models on 0.1-20 Hz, both forms
    curves = [r for r in read_rows(tmp_path / "out" / "side_by_side_responses.csv")
              if r["stiffness"] == "full+srs+reflex+seat"]
    assert len(curves) == 200 and curves[9]["f [Hz]"] == "1.0"
    assert float(curves[9]["gain_median [deg/g]"]) == pytest.approx(
        np.median([abs(f.response(1.0)) for f in fts]) * np.degrees(1.0) * 9.80665, rel=1e-6)
    assert float(curves[9]["constrained_gain_median [deg/g]"]) == pytest.approx(
        np.median([abs(lin.response(1.0)[0]) for lin in lins]) * np.degrees(1.0) * 9.80665,
        rel=1e-6)
    assert png_size(tmp_path / "out" / "side_by_side.png")[0] > 800
    curves = read_rows(tmp_path / "out" / "stability_curves.csv")
    assert len(curves) == 2 * 5
    # not a run: one line
    with pytest.raises(RunInputError, match="not a run"):
        run_study_cli(["study", "stability", str(tmp_path / "out"), "-o", str(tmp_path / "o2")])
