"""The short-range stiffness as a pipeline option (``srs_gamma``, ``--srs-gamma``): the stage's
published lever model and hand K are the thesis' with K_SRS added (against hand_matrix and the
SRS variants computed here), γ = 0 is the thesis' exactly, a run records γ in its metadata and
the studies rebuild it, and a bad γ is refused."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import run_study_cli, short_log

from arm_bringup.batch import process
from arm_bringup.studies.instants import recorded_instants
from arm_bringup.studies.results import read_rows
from arm_impedance.errors import ImpedanceConfigError, ImpedanceInputError
from arm_impedance.linearisation import hand_matrix, linearise
from arm_impedance.short_range import GAMMA, short_range_stiffness, with_short_range
from arm_impedance.stage import ImpedanceConfig, ImpedanceStage
from arm_impedance.variants import variants
from arm_pipeline.codecs import impedance as codec


def test_with_short_range_adds_k_srs_at_the_joints_hand_and_lever(instants):
    model, (_, q, qd, a, g) = instants
    for k in (0, 5, 9):
        imp = linearise(model, q[k], qd[k], a[k], g[k])
        k_srs = short_range_stiffness(model, imp.joint)
        srs = with_short_range(model, imp)
        assert np.array_equal(srs.joint.stiffness, imp.joint.stiffness + k_srs)
        expected = hand_matrix(imp.joint.stiffness + k_srs, imp.hand.jacobian)
        assert np.array_equal(srs.hand.stiffness, expected)
        # numpy's condensation, and the SRS variants' lever k, f_n, ζ
        numpy_hand = np.linalg.inv(imp.hand.jacobian @ np.linalg.solve(
            imp.joint.stiffness + k_srs, imp.hand.jacobian.T))
        assert np.abs(srs.hand.stiffness - numpy_hand).max() < 1e-8 * np.abs(numpy_hand).max()
        v = variants(imp, extra=k_srs)
        assert srs.lever.stiffness == pytest.approx(v.lever_stiffness[0], rel=1e-12)
        assert srs.lever.natural_frequency == pytest.approx(v.natural_frequency[0], rel=1e-12)
        assert srs.lever.damping_ratio == pytest.approx(v.damping_ratio[0], rel=1e-12)
        assert srs.lever.stiffness > 5 * imp.lever.stiffness  # 9.2 -> 66 N m/rad
        # unchanged: R, Λ, the lever's r and m, G and K_g
        assert srs.hand.damping is imp.hand.damping and srs.hand.inertia is imp.hand.inertia
        assert (srs.lever.damping, srs.lever.inertia) == (imp.lever.damping, imp.lever.inertia)
        assert with_short_range(model, imp, 0.0) is imp


def test_the_stage_publishes_the_srs_lever_model(instants):
    """The stage with srs_gamma publishes with_short_range's lever model, and its variants
    are the SRS ones; with srs_gamma 0 it is the thesis' stage byte for byte."""
    model, (_, q, qd, a, g) = instants
    plain = ImpedanceStage(ImpedanceConfig(every_samples=1))
    srs = ImpedanceStage(ImpedanceConfig(every_samples=1, srs_gamma=GAMMA))
    with pytest.raises(ImpedanceConfigError, match="srs_gamma"):
        ImpedanceStage(ImpedanceConfig(srs_gamma=-1.0))
    with pytest.raises(ImpedanceInputError, match="gamma"):
        short_range_stiffness(model, linearise(model, q[0], qd[0], a[0], g[0]).joint, -1.0)
    k = 5
    result = srs._impedance(q[k], qd[k], a[k])
    direct = with_short_range(srs.model, linearise(srs.model, q[k], qd[k], a[k],
                                                   srs.lever_twist(q[k])))
    assert result.impedance.lever.stiffness == direct.lever.stiffness
    assert np.array_equal(result.impedance.hand.stiffness, direct.hand.stiffness)
    assert result.variants.lever_stiffness[0] == pytest.approx(direct.lever.stiffness,
                                                               rel=1e-12)
    assert srs.values()["srs_gamma"] == GAMMA and plain.values()["srs_gamma"] == 0.0
    assert plain._impedance(q[k], qd[k], a[k]).impedance.lever.stiffness == linearise(
        plain.model, q[k], qd[k], a[k], plain.lever_twist(q[k])).lever.stiffness


@pytest.mark.integration
def test_a_run_with_srs_records_it_and_the_studies_rebuild_it(tmp_path, capsys):
    """``arm process --srs-gamma``: the metadata records γ, the recorded lever k is the SRS
    one, and ``arm study stability`` rebuilds the instants byte for byte from the metadata
    (its intrinsic rows stay the thesis' K_θ)."""
    from arm_bringup.cli.main import main

    log = short_log(tmp_path, 800)
    run = tmp_path / "srs"
    assert main(["process", str(log), "-o", str(run), "--srs-gamma", "23.4",
                 "--no-report"]) == 0
    meta, instants = recorded_instants(run)
    assert meta["srs_gamma"] == "23.4"
    plain_run = process(log, tmp_path / "plain").output
    plain_meta, plain_instants = recorded_instants(plain_run)
    assert "srs_gamma" not in plain_meta
    for srs_instant, plain_instant in zip(instants, plain_instants, strict=True):
        lever, plain_lever = srs_instant[3], plain_instant[3]
        k_srs = codec.decode_lever(lever).stiffness
        k_plain = codec.decode_lever(plain_lever).stiffness
        assert k_srs > 5 * k_plain
    capsys.readouterr()
    assert run_study_cli(["study", "stability", str(run), "-o", str(tmp_path / "out"),
                          "--grid", "3"]) == 0
    assert run_study_cli(["study", "stability", str(plain_run), "-o", str(tmp_path / "o2"),
                          "--grid", "3"]) == 0
    side = {r["stiffness"]: r for r in read_rows(tmp_path / "out" / "side_by_side.csv")}
    plain_side = {r["stiffness"]: r for r in read_rows(tmp_path / "o2" / "side_by_side.csv")}
    for name in ("intrinsic", "full+srs"):
        assert side[name]["k_lever_mean [N m/rad]"] == plain_side[name]["k_lever_mean [N m/rad]"]


@pytest.mark.parametrize("argv", [["process", "LOG", "-o", "OUT", "--srs-gamma", "-1"],
                                  ["process", "LOG", "-o", "OUT", "--srs-gamma", "nan"],
                                  ["run", "LOG", "-o", "OUT", "--srs-gamma", "-0.5"]])
def test_a_bad_gamma_is_one_line_and_exit_2(tmp_path, capsys, argv):
    from arm_bringup.cli.main import main

    argv = [str(tmp_path / "x.csv") if a == "LOG" else str(tmp_path / "out") if a == "OUT"
            else a for a in argv]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and "--srs-gamma" in err
    assert not (tmp_path / "out").exists()
