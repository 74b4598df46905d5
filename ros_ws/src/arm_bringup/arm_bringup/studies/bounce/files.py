"""The bounce study's files and printed table: ``bounce.csv`` (one row per run and instant),
``summary.csv`` (per run), ``pilots.csv``, ``root_locus.csv``, ``frequency_response.csv``,
``sensitivity.csv`` (:mod:`.sensitivity`), the three PNGs (:mod:`.figures`) and each run's
own rows (``<bag>/bounce/bounce.csv``, for its report)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from arm_rostools.atomic import write_bytes_atomic, write_text_atomic

from ...run_stats import overdamped_note
from ..results import BOUNCE_CSV, bounce_csv, number, png, rows_text
from .compute import (
    FREQUENCIES,
    G0,
    MAYO_MESOMORPH,
    RunBounce,
    Study,
    _median,
    coupled,
    frequency_responses,
    loop_gain,
    root_locus,
    summary,
)
from .figures import (
    coupled_figure,
    critical_gearing_figure,
    feedthrough_figure,
    nonlinear_figure,
    root_locus_figure,
)
from .nonlinear import NonlinearStudy, nonlinear_coupled
from .sensitivity import Row, spread
from .sensitivity import sensitivity as study_sensitivity


def _num(x: float | None) -> str:
    """A number of the tables (:func:`~arm_bringup.studies.results.number`), None empty (no
    crossing found: stable)."""
    return "" if x is None else number(x)


INSTANT_COLUMNS = (
    "run", "preset", "tlam_level", "t_s", "k_lever_Nm_per_rad", "r_lever_Nms_per_rad",
    "m_lever_kgm2", "b_kgm", "static_gain_rad_per_mps2", "static_gain_deg_per_g",
    "natural_frequency_hz", "damping_ratio", "critical_gearing", "crossing_frequency_hz",
    "critical_loop_gain_rad_per_mps2", "bounce_frequency_hz", "bounce_damping_ratio", "margin",
    "mayo_critical_gearing", "mayo_crossing_frequency_hz", "mayo_critical_loop_gain_rad_per_mps2",
    "mayo_bounce_frequency_hz", "mayo_bounce_damping_ratio", "rotorcraft", "nominal_gearing",
    # the margins at the nominal gearing (arm_coupling.loop.margins) and the loop's elements
    "gain_margin_db", "phase_margin_deg", "gain_crossover_hz", "heave_root_open_per_s",
    "heave_root_closed_per_s", "heave_damping_change", "loop_elements")


def instant_rows(run: RunBounce, study: Study) -> list[list[str]]:
    """One row per instant, :data:`INSTANT_COLUMNS`."""
    rows = []
    for i in run.instants:
        f = i.feedthrough
        rows.append([run.path.name, run.preset, _num(run.tlam_level), _num(i.t),
                     _num(f.stiffness), _num(f.damping), _num(f.inertia),
                     _num(f.acceleration_gain), _num(f.static_gain),
                     _num(math.degrees(f.static_gain) * G0),
                     _num(f.natural_frequency / (2 * math.pi)), _num(f.damping_ratio),
                     _num(i.arm.critical_gearing), _num(i.arm.crossing_frequency_hz),
                     _num(loop_gain(i.arm, f.static_gain)), _num(i.arm.bounce_frequency_hz),
                     _num(i.arm.bounce_damping_ratio), _num(i.arm.margin),
                     _num(i.mayo.critical_gearing), _num(i.mayo.crossing_frequency_hz),
                     _num(loop_gain(i.mayo, f.static_gain)), _num(i.mayo.bounce_frequency_hz),
                     _num(i.mayo.bounce_damping_ratio), study.rotorcraft.name,
                     _num(study.nominal_gearing), _num(i.margins.gain_margin_db),
                     _num(i.margins.phase_margin_deg), _num(i.margins.crossover_hz),
                     _num(i.margins.heave_root_open), _num(i.margins.heave_root_closed),
                     _num(i.margins.heave_damping_change), study.elements])
    return rows


SUMMARY_COLUMNS = ("run", "label", "instants", "static_gain_deg_per_g", "natural_frequency_hz",
                   "damping_ratio", "critical_gearing_lowest", "critical_gearing_median",
                   "crossing_frequency_hz", "bounce_damping_ratio_at_nominal",
                   "mayo_critical_gearing_median", "mayo_crossing_frequency_hz",
                   "mayo_bounce_damping_ratio_at_nominal", "gain_margin_db_median",
                   "heave_damping_change_median", "critical_static_feedthrough_deg_per_g",
                   "mayo_critical_static_feedthrough_deg_per_g")


def _cell(v) -> str:
    """A cell of the printed table (None: stable, no crossing found)."""
    if v is None:
        return "stable"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def gearing_units(study: Study) -> str:
    """The nominal gearing as deg/deg and as % of the first run's cockpit lever travel per
    degree of collective pitch (1/G degrees of lever per degree of pitch)."""
    from arm_ik.cockpit import load_cockpit

    g = study.nominal_gearing
    text = f"{g:g} deg of blade pitch per deg of lever"
    if study.runs:
        travel = math.degrees(load_cockpit(study.runs[0].cockpit).travel)
        text += (f"; {100.0 / (g * travel):.3g} % of the {study.runs[0].cockpit} lever's "
                 f"{travel:g} deg travel per deg of collective pitch")
    return text


def format_table(study: Study) -> str:
    """The printed table: one line per run, then the published pilot models."""
    r = study.rotorcraft
    lines = [f"Collective bounce: {r.name}, hover; nominal gearing G = {study.nominal_gearing:g} "
             f"rad/rad; critical gearing searched up to {study.max_gearing:g}",
             f"the gearing in other units: {gearing_units(study)}",
             f"loop elements: {study.elements}",
             "run                          static gain  f_n   zeta   G_crit (lowest, median)"
             "  f_cross  zeta_bounce@G_nom | critical static feedthrough at G_nom: arm  Mayo",
             "                             [deg/g]      [Hz]                              "
             "  [Hz]                       |                            [deg/g]   [deg/g]"]
    for run in study.runs:
        s = summary(run)
        zeta = s["damping_ratio"]
        if zeta is not None and overdamped_note(zeta):
            lines.append(f"{run.label[:28]:<28} (the lever is overdamped, zeta {zeta:.3g} > 1: "
                         "its f_n is the undamped natural frequency)")
        lines.append(
            f"{run.label[:28]:<28} {_cell(s['static_gain_deg_per_g']):>10}  "
            f"{_cell(s['natural_frequency_hz']):>5} {_cell(s['damping_ratio']):>5}  "
            f"{_cell(s['critical_gearing_lowest']):>8} {_cell(s['critical_gearing_median']):>8}"
            f"        {_cell(s['crossing_frequency_hz']):>6}  "
            f"{_cell(s['bounce_damping_ratio_at_nominal']):>8}           | "
            f"{_cell(s['critical_static_feedthrough_deg_per_g']):>42} "
            f"{_cell(s['mayo_critical_static_feedthrough_deg_per_g']):>9}")
    for pilot, res in study.pilots:
        lines.append(f"{pilot.name[:28]:<28} {_cell(math.degrees(pilot.dc_gain) * G0):>10}  "
                     f"G_crit {_cell(res.critical_gearing)} at {_cell(res.crossing_frequency_hz)}"
                     f" Hz, bounce zeta {res.bounce_damping_ratio:.3g} at G_nom")
    for run in study.runs:
        s = summary(run)
        lines.append(f"{run.label[:28]:<28} gain margin {_cell(s['gain_margin_db_median'])} dB "
                     f"(median), heave damping changed by "
                     + ("stable" if s["heave_damping_change_median"] is None else
                        f"{100 * s['heave_damping_change_median']:+.1f} %")
                     + f" at G = {study.nominal_gearing:g}")
    lines.append("The critical static feedthrough, G_crit |H(0)| / G_nom, is the static gain at "
                 "which a pilot's shape goes critical at the nominal gearing: it compares pilots "
                 "whatever their gain (Mayo's shape has none of its own here). bounce.csv keeps "
                 "Mayo's shape closed at the arm's gain as data, not as a verdict.")
    return "\n".join(lines)


def pilot_rows(study: Study) -> list[list[str]]:
    """The pilot models: Mayo's shape (its loop gain from the first run's instants) and the
    published ones with their own gain."""
    rows = []
    mayo_gains = [loop_gain(i.mayo, i.feedthrough.static_gain)
                  for run in study.runs for i in run.instants]
    poles = " ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in MAYO_MESOMORPH.poles)
    rows.append([MAYO_MESOMORPH.name, "1 (unit shape; used at the arm's static gain)", poles,
                 _num(_median(mayo_gains)), "", "", MAYO_MESOMORPH.source])
    for pilot, res in study.pilots:
        poles = " ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in pilot.poles)
        rows.append([pilot.name, _num(pilot.dc_gain), poles,
                     _num(loop_gain(res, pilot.dc_gain)), _num(res.critical_gearing),
                     _num(res.crossing_frequency_hz), pilot.source])
    return rows


PILOT_COLUMNS = ("pilot", "static_gain_rad_per_mps2", "poles_per_s",
                 "critical_loop_gain_rad_per_mps2", "critical_gearing", "crossing_frequency_hz",
                 "source")


#: Columns of ``coupled_modes.csv``: the bounce root of the coupled simulation and what its
#: time history measures (:func:`.compute.coupled`).
COUPLED_COLUMNS = ("factor_of_gcrit", "gearing", "root_real_per_s", "root_imag_rad_per_s",
                   "measured_real_per_s", "measured_imag_rad_per_s", "real_relative_error",
                   "imag_relative_error")

#: Columns of ``nonlinear_modes.csv``: per gearing, the nonlinear arm's and its
#: linearisation's histories measured alike, the linear loop's bounce root, and their largest
#: difference (:func:`.nonlinear.nonlinear_coupled`).
NONLINEAR_COLUMNS = ("run", "t_s", "factor_of_gcrit", "gearing", "root_real_per_s",
                     "root_imag_rad_per_s", "nonlinear_measured_real_per_s",
                     "nonlinear_measured_imag_rad_per_s", "linear_measured_real_per_s",
                     "linear_measured_imag_rad_per_s", "max_deviation_of_lever_angle",
                     "loop_elements", "note")


def nonlinear_rows(result: NonlinearStudy, elements: str) -> list[list[str]]:
    """:data:`NONLINEAR_COLUMNS`; one row with the note and no numbers when there are no
    runs."""
    if not result.runs:
        return [[result.run, _num(result.t), "", "", "", "", "", "", "", "", "", elements,
                 result.note]]
    return [[result.run, _num(result.t), _num(c.factor), _num(c.gearing), _num(c.root.real),
             _num(c.root.imag), _num(c.measured_nonlinear[0]), _num(c.measured_nonlinear[1]),
             _num(c.measured_linear[0]), _num(c.measured_linear[1]), _num(c.deviation),
             elements, ""] for c in result.runs]


def format_nonlinear(result: NonlinearStudy) -> str:
    """The nonlinear arm's coupled runs, one line each, or the note."""
    if not result.runs:
        return f"the nonlinear arm in the loop: none ({result.note})"
    lines = [f"the nonlinear arm in the loop ({result.run} at {result.t:.1f} s, frozen "
             f"activations; its linearisation's G_crit {result.critical_gearing:.4g}), "
             "measured on the lever angle beside the linear loop's bounce root:"]
    for c in result.runs:
        lines.append(f"  {c.factor:g} G_crit: nonlinear {c.measured_nonlinear[0]:+.4f} ± "
                     f"{c.measured_nonlinear[1]:.4f}i, root {c.root.real:+.4f} ± "
                     f"{c.root.imag:.4f}i 1/s; largest difference from the linear history "
                     f"{100 * c.deviation:.2g} % of its peak")
    return "\n".join(lines)


def _write_nonlinear(study: Study, out: Path, result: NonlinearStudy) -> list[Path]:
    """``nonlinear.csv`` (the histories), ``nonlinear_modes.csv`` and, with runs,
    ``nonlinear.png``."""
    paths = [out / "nonlinear.csv", out / "nonlinear_modes.csv"]
    header = ["t_s"] + [f"{name}_at_{c.factor:g}_gcrit" for c in result.runs
                        for name in ("nonlinear_heave_velocity_mps", "nonlinear_lever_angle_rad",
                                     "linear_heave_velocity_mps", "linear_lever_angle_rad")]
    rows = [[_num(float(ti))] + [_num(float(v)) for c in result.runs
                                 for v in (c.nonlinear.heave_velocity[n],
                                           c.nonlinear.lever_angle[n],
                                           c.linear_heave_velocity[n], c.linear_lever_angle[n])]
            for n, ti in enumerate(result.runs[0].nonlinear.t)] if result.runs else []
    write_text_atomic(paths[0], rows_text(header, rows))
    write_text_atomic(paths[1], rows_text(NONLINEAR_COLUMNS, nonlinear_rows(result,
                                                                            study.elements)))
    if result.runs:
        paths.append(out / "nonlinear.png")
        write_bytes_atomic(paths[2], png(nonlinear_figure(study, result)))
    return paths


#: Columns of ``sensitivity.csv`` (:mod:`.sensitivity`).
SENSITIVITY_COLUMNS = ("run", "pilot", "inflow", "delay_s", "actuator", "instants",
                       "pilot_stable_instants", "critical_gearing_median",
                       "critical_gearing_lowest", "crossing_frequency_median_hz",
                       "critical_loop_gain_median_rad_per_mps2",
                       "critical_static_feedthrough_median_deg_per_g",
                       "static_gain_median_deg_per_g", "gain_margin_db_median")


def sensitivity_rows(rows: list[Row]) -> list[list[str]]:
    out = []
    for r in rows:
        act = r.combination.path.actuator
        out.append([r.run, r.pilot, r.combination.inflow, _num(r.combination.path.delay),
                    "" if act is None else f"{act.natural_frequency_hz:g} Hz, zeta "
                    f"{act.damping_ratio:g}", str(r.instants), str(r.stable_instants),
                    _num(r.critical_gearing_median), _num(r.critical_gearing_lowest),
                    _num(r.crossing_frequency_median_hz), _num(r.critical_loop_gain_median),
                    _num(r.critical_static_feedthrough_median_deg_per_g),
                    _num(r.static_gain_median_deg_per_g), _num(r.gain_margin_db_median)])
    return out


def format_sensitivity(rows: list[Row]) -> str:
    """Per run and pilot: the spread of the critical static feedthrough [deg/g] and of the
    crossing over every combination of the loop's elements."""
    feed, cross = spread(rows, "critical_static_feedthrough_median_deg_per_g"), spread(
        rows, "crossing_frequency_median_hz")
    combos = len({r.combination.label for r in rows})
    lines = [f"sensitivity over {combos} combinations of the loop's elements (sensitivity.csv): "
             "the static feedthrough at which each pilot goes critical at the nominal gearing "
             "[deg/g], and the crossing [Hz]"]
    for (run, pilot), (lo, hi) in feed.items():
        c = cross.get((run, pilot))
        # a sweep's runs differ at the end of their names (…__tlam0.50)
        lines.append(f"  {run[-28:]:<28} {pilot:<18} {lo:8.3g} .. {hi:<8.3g} deg/g"
                     + ("" if c is None else f"   {c[0]:.3g} .. {c[1]:.3g} Hz"))
    return "\n".join(lines)


def write_study(study: Study, out: str | Path, sensitivity: list[Row] | None = None,
                nonlinear: NonlinearStudy | None = None) -> list[Path]:
    """CSV and PNG files into ``out``; each run's own rows into ``<bag>/bounce/bounce.csv``
    (``sensitivity``: the study's :func:`.sensitivity.sensitivity` rows, ``nonlinear``: its
    :func:`.nonlinear.nonlinear_coupled` runs, each computed here when not given). Returns
    the paths written into ``out``."""
    out = Path(out)
    all_rows = [row for run in study.runs for row in instant_rows(run, study)]
    paths = [out / BOUNCE_CSV, out / "summary.csv", out / "pilots.csv", out / "root_locus.csv",
             out / "root_locus.png", out / "critical_gearing.png", out / "feedthrough.png",
             out / "frequency_response.csv", out / "sensitivity.csv", out / "coupled.csv",
             out / "coupled_modes.csv", out / "coupled.png"]
    write_text_atomic(paths[0], rows_text(INSTANT_COLUMNS, all_rows))
    write_text_atomic(paths[1], rows_text(SUMMARY_COLUMNS, [[_num(v) if isinstance(v, float) or v is
                                                        None else str(v) for v in
                                                        summary(run).values()]
                                                       for run in study.runs]))
    write_text_atomic(paths[2], rows_text(PILOT_COLUMNS, pilot_rows(study)))
    gearings, loci = root_locus(study)
    header = ["gearing"] + [f"{key}_root{j + 1}_{part}" for key, roots in loci.items()
                            for j in range(roots.shape[1]) for part in ("re", "im")]
    rows = [[_num(g)] + [_num(v) for roots in loci.values() for r in roots[n]
                         for v in (r.real, r.imag)] for n, g in enumerate(gearings)]
    write_text_atomic(paths[3], rows_text(header, rows))
    responses = frequency_responses(study)
    write_bytes_atomic(paths[4], png(root_locus_figure(study, gearings, loci)))
    write_bytes_atomic(paths[5], png(critical_gearing_figure(study)))
    write_bytes_atomic(paths[6], png(feedthrough_figure(study, responses)))
    header = ["frequency_hz"] + [f"{key}_{part}" for key in responses for part in ("abs", "deg")]
    rows = [[_num(fi)] + [_num(v) for h in responses.values()
                          for v in (abs(h[n]), math.degrees(np.angle(h[n])))]
            for n, fi in enumerate(FREQUENCIES)]
    write_text_atomic(paths[7], rows_text(header, rows))
    runs = coupled(study)
    header = ["t_s"] + [f"{name}_at_{c.factor:g}_gcrit" for c in runs
                        for name in ("heave_velocity_mps", "lever_angle_rad")]
    rows = [[_num(float(ti))] + [_num(float(v)) for c in runs
                                 for v in (c.heave_velocity[n], c.lever_angle[n])]
            for n, ti in enumerate(runs[0].t)] if runs else []
    write_text_atomic(paths[9], rows_text(header, rows))
    write_text_atomic(paths[10], rows_text(COUPLED_COLUMNS, [
        [_num(c.factor), _num(c.gearing), _num(c.root.real), _num(c.root.imag),
         _num(c.measured[0]), _num(c.measured[1]), _num(c.measured[0] / c.root.real - 1),
         _num(c.measured[1] / c.root.imag - 1)] for c in runs]))
    write_bytes_atomic(paths[11], png(coupled_figure(study, runs)))
    if sensitivity is None:
        sensitivity = study_sensitivity(study)
    write_text_atomic(paths[8], rows_text(SENSITIVITY_COLUMNS, sensitivity_rows(sensitivity)))
    paths += _write_nonlinear(study, out, nonlinear_coupled(study) if nonlinear is None
                              else nonlinear)
    for run in study.runs:
        write_text_atomic(bounce_csv(run.path),
                          rows_text(INSTANT_COLUMNS, instant_rows(run, study)))
    return paths

