r"""``arm study bounce``: the identified arm in the collective-bounce loop (issue 12).

For every frozen instant of a run, from the run's bag alone:

1. the impedance stage is rebuilt with the run's settings (preset, cockpit, TLAM level, from
   the bag's custom metadata) and fed the instant's recorded joint kinematics and muscle
   activations; its lever message must equal the recorded one byte for byte (the same arm,
   the same numbers), and its linearisation gives the **biodynamic feedthrough**
   :math:`H(s) = b/(m s^2 + r s + k)` [rad per m/s²] (:mod:`arm_impedance.feedthrough`);
2. H is closed with the hover rotorcraft (:mod:`arm_coupling.rotorcraft`, Bo105 by default)
   through the collective gearing G (:mod:`arm_coupling.loop`): the **critical gearing** and
   the **bounce mode** at the nominal gearing;
3. beside it, **Mayo's mesomorph** (15th ERF, 1989; the shape
   :math:`(4.02 s + 555.4)/(s^2 + 13.31 s + 555.4)` as MBDyn's test of it prints it, unit
   static gain): its published gain was not available to us, so it is used with *our arm's*
   static gain at each instant ("Mayo's dynamics, our static deflection") and compared
   through the critical *loop* gain :math:`G_{crit}\,|H(0)|` [rad of blade pitch per m/s²],
   which does not depend on that gain. Pilot models with a known gain (e.g. Venrooij et al.'s,
   CEAS Aeronautical Journal 4, 2013) are added with ``--pilot-model FILE``.

Input: a run (a bag directory of ``arm run`` / ``arm process``), a sweep's output folder
(every run in it: TLAM levels and body types side by side), or a log (processed first, into
``DIR/runs``, for ``--preset`` × ``--tlam``). Output in ``DIR``: ``bounce.csv`` (one row per
run and instant), ``summary.csv`` (per run), ``pilots.csv`` (the pilot models),
``root_locus.csv``, ``frequency_response.csv`` and the figures ``root_locus.png``,
``critical_gearing.png``, ``feedthrough.png``; and for each run ``<bag>/bounce/bounce.csv``,
which the run's report (``arm report``) shows.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from arm_coupling.errors import CouplingError
from arm_coupling.loop import MAX_GEARING, BounceLoop, BounceResult, analyse
from arm_coupling.pilots import PassivePilot, second_order
from arm_coupling.rotorcraft import HoverRotorcraft
from arm_impedance.feedthrough import Feedthrough, feedthrough
from arm_impedance.stage import ImpedanceStage
from arm_pipeline import topics as T
from arm_pipeline.codecs import wire
from arm_rostools.atomic import write_bytes_atomic, write_text_atomic
from arm_rostools.bags import BagReader

from .errors import ArmBringupError
from .reports.run_report import _figure as report_figure
from .reports.run_report import _png as report_png
from .stages import PIPELINE, settings

#: The nominal collective gearing [rad of blade pitch per rad of lever]: the thesis' lever
#: travel of 35° (4.3.1) over about 17.5° of blade collective (an assumption, docs/decisions.md).
NOMINAL_GEARING = 0.5
#: g [m/s²], for the tables' deg per g.
G0 = 9.80665
#: Mayo's mesomorphic pilot, cockpit vertical acceleration to collective rotation, unit gain.
MAYO_MESOMORPH = PassivePilot(
    "Mayo mesomorph", (4.02, 555.4), (1.0, 13.31, 555.4),
    "Mayo, The involuntary participation of a human pilot in a helicopter collective control "
    "loop, 15th European Rotorcraft Forum, Amsterdam, 1989, 81.1-12 (the transfer function as "
    "in MBDyn's tests/genel/statespace/mayo_meso; unit static gain)")
#: The folder of a run's own bounce results (beside its report's).
RUN_SUBDIR = "bounce"
CSV_NAME = "bounce.csv"


class BounceStudyError(ArmBringupError):
    """Input the bounce study cannot use (a bag without impedance, without run metadata, a
    recomputation that differs from the recording, a bad pilot-model file)."""


# ------------------------------------------------------------------------------ data
@dataclass(frozen=True)
class Instant:
    """One frozen instant of one run: its feedthrough, the two pilot models (the arm's H and
    Mayo's dynamics at its static gain) and the loop closed with each."""

    t: float
    feedthrough: Feedthrough
    arm_pilot: PassivePilot
    mayo_pilot: PassivePilot
    arm: BounceResult
    mayo: BounceResult

    def pilot(self, key: str) -> PassivePilot:
        """``"arm"`` or ``"mayo"``."""
        return self.arm_pilot if key == "arm" else self.mayo_pilot


@dataclass(frozen=True)
class RunBounce:
    """A run's instants. ``label``: preset and TLAM level."""

    path: Path
    label: str
    preset: str
    cockpit: str
    tlam_level: float
    instants: list[Instant]


@dataclass(frozen=True)
class Study:
    """Everything the study computed."""

    rotorcraft: HoverRotorcraft
    nominal_gearing: float
    max_gearing: float
    runs: list[RunBounce]
    pilots: list[tuple[PassivePilot, BounceResult]]  # published models with their own gain


# ------------------------------------------------------------------------------ inputs
def is_run(path: Path) -> bool:
    """A bag directory (its ``metadata.yaml``) or an .mcap file."""
    return (path.is_dir() and (path / "metadata.yaml").is_file()) or path.suffix == ".mcap"


def find_runs(path: str | Path) -> list[Path]:
    """The run at ``path``, or every run directly inside it (a sweep's output), sorted.

    Raises:
        BounceStudyError: Neither.
    """
    p = Path(path)
    if is_run(p):
        return [p]
    if p.is_dir():
        runs = sorted(c for c in p.iterdir() if is_run(c))
        if runs:
            return runs
    raise BounceStudyError(f"{p}: not a run (a bag directory of arm run / arm process), a "
                           "folder of runs, or a log")


def _is_input_bag(path: Path) -> bool:
    """A bag whose only pipeline messages are the input's (an imported log)."""
    counts = {t.name: t.count for t in BagReader(path).topics}
    used = {name for name, count in counts.items() if count and name != T.DIAGNOSTICS}
    return used == {T.COLLECTIVE}


def resolve_input(path: str | Path, out: str | Path, presets: Sequence[str] | None = None,
                  tlam_levels: Sequence[float] | None = None, jobs: int = 1) -> list[Path]:
    """The runs to study: those at ``path`` (:func:`find_runs`), or, for a log or an input bag,
    the runs of ``arm process`` for ``presets`` × ``tlam_levels`` written into ``out/runs``.

    Raises:
        BounceStudyError: No such input; --preset/--tlam with runs; a run that failed.
        arm_bringup.sweep.SweepError: ``out/runs`` exists and is not empty.
    """
    from . import sweep
    from .logs.formats import is_log_file

    p = Path(path)
    if not p.exists():
        raise BounceStudyError(f"{p}: no such file or directory")
    if is_log_file(p) or (is_run(p) and _is_input_bag(p)):
        spec = sweep.SweepSpec(tuple(presets or ("collective_pilot",)), ("collective",),
                               tuple(tlam_levels or (0.0,)))
        todo = sweep.items([p], spec)
        results = sweep.run_sweep(todo, Path(out) / "runs", jobs=jobs)
        failed = [r for r in results if not r.ok]
        if failed:
            raise BounceStudyError(f"{p}: {len(failed)} of {len(results)} runs failed, first: "
                                   f"{failed[0].error}")
        return [Path(r.bag) for r in results]
    if presets is not None or tlam_levels is not None:
        raise BounceStudyError(f"{p}: --preset and --tlam apply to a log; a run was recorded "
                               "with its own (give a log, or a folder of runs of arm process)")
    return find_runs(p)


def _instants(path: Path) -> tuple[dict[str, str], list[tuple[int, bytes, bytes, bytes]]]:
    """The run's metadata and, per recorded lever instant in time order, (stamp, kinematics,
    activations, lever) payloads."""
    reader = BagReader(path)
    counts = {t.name: t.count for t in reader.topics}
    if not counts.get(T.IMPEDANCE_LEVER):
        raise BounceStudyError(f"{path}: no {T.IMPEDANCE_LEVER} messages: not a run with the "
                               "impedance stage (or shorter than its first frozen instant)")
    for topic in (T.JOINT_KINEMATICS, T.MUSCLE_ACTIVATIONS):
        if not counts.get(topic):
            raise BounceStudyError(f"{path}: no {topic} messages: the impedance cannot be "
                                   "rebuilt")
    meta = reader.custom_metadata
    if "preset" not in meta or "cockpit" not in meta:
        raise BounceStudyError(f"{path}: the bag records no preset and cockpit (custom "
                               "metadata): record it again with arm run or arm process")
    levers: dict[int, bytes] = {}
    for m in reader.messages([T.IMPEDANCE_LEVER], ordered=False):
        stamp = wire.header_stamp(m.data)
        if stamp is None:
            raise BounceStudyError(f"{path}: {T.IMPEDANCE_LEVER}: a message that is not "
                                   "plain little-endian CDR")
        levers[stamp] = m.data
    parts: dict[str, dict[int, bytes]] = {T.JOINT_KINEMATICS: {}, T.MUSCLE_ACTIVATIONS: {}}
    for m in reader.messages(list(parts), ordered=False):
        stamp = wire.header_stamp(m.data)
        if stamp in levers:
            parts[m.topic][stamp] = m.data
    out = []
    for stamp in sorted(levers):
        missing = [t for t, by in parts.items() if stamp not in by]
        if missing:
            raise BounceStudyError(f"{path}: the instant at {stamp * 1e-9:.6f} s has no "
                                   f"{' or '.join(missing)} message")
        out.append((stamp, parts[T.JOINT_KINEMATICS][stamp], parts[T.MUSCLE_ACTIVATIONS][stamp],
                    levers[stamp]))
    return meta, out


def _tlam_level(path: Path, meta: dict[str, str]) -> float:
    text = meta.get("tlam_level", "0")
    try:
        level = float(text)
    except ValueError:
        raise BounceStudyError(f"{path}: tlam_level {text!r} in its metadata is not a "
                               "number") from None
    return level


def _impedance_stage(path: Path, meta: dict[str, str], level: float) -> ImpedanceStage:
    entry = next(e for e in PIPELINE.entries if e.stage_type is ImpedanceStage)
    # every sample it is fed is an instant: it is fed only the recorded instants, whatever
    # schedule (frozen or every-N) recorded them; the lever bytes do not depend on it
    run_settings = settings(meta["preset"], meta["cockpit"], tlam_level=level, every_samples=1)
    return entry.build(run_settings)


def load_pilot_model(path: str | Path) -> PassivePilot:
    """A pilot model file: YAML with ``name``, ``numerator`` and ``denominator`` (lists,
    highest power of s first, lever rotation [rad] per cockpit vertical acceleration [m/s²],
    lever up and acceleration up positive) and ``source``.

    Raises:
        BounceStudyError: Unreadable, not such a mapping, or an unusable transfer function.
    """
    p = Path(path)
    try:
        doc = yaml.safe_load(p.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise BounceStudyError(f"{p}: cannot read the pilot model: {first}") from None
    keys = {"name", "numerator", "denominator", "source"}
    if not isinstance(doc, dict) or not {"numerator", "denominator"} <= set(doc) \
            or set(doc) - keys:
        raise BounceStudyError(f"{p}: a pilot model is a mapping of {sorted(keys)} "
                               "(numerator and denominator required)")
    try:
        return PassivePilot(str(doc.get("name", p.stem)), tuple(doc["numerator"]),
                            tuple(doc["denominator"]), str(doc.get("source", str(p))))
    except (TypeError, ValueError) as exc:
        raise BounceStudyError(f"{p}: numerator and denominator must be lists of numbers "
                               f"({exc})") from None
    except CouplingError as exc:
        raise BounceStudyError(f"{p}: {exc}") from None


# ------------------------------------------------------------------------------ analysis
def analyse_run(path: Path, rotorcraft: HoverRotorcraft, nominal_gearing: float = NOMINAL_GEARING,
                max_gearing: float = MAX_GEARING) -> RunBounce:
    """Every recorded instant of the run at ``path`` (module docstring, steps 1-3).

    Raises:
        BounceStudyError: See :func:`_instants`; a recomputed lever message that differs from
            the recorded one.
    """
    meta, instants = _instants(path)
    level = _tlam_level(path, meta)
    stage = _impedance_stage(path, meta, level)
    out = []
    for stamp, kin, act, lever in instants:
        produced = stage.offer(T.JOINT_KINEMATICS, kin) + stage.offer(T.MUSCLE_ACTIVATIONS, act)
        recomputed = next((d for topic, d in produced if topic == T.IMPEDANCE_LEVER), None)
        if recomputed != lever:
            raise BounceStudyError(
                f"{path}: the impedance rebuilt at {stamp * 1e-9:.3f} s differs from the "
                "recorded one (another model version or other settings than the metadata's)")
        result = stage.last_result
        ft = feedthrough(stage.model, result.impedance)
        t = stamp * 1e-9
        arm = second_order(f"arm t={t:.1f} s", ft.acceleration_gain, ft.inertia, ft.damping,
                           ft.stiffness, f"{path.name} at {t:.3f} s")
        mayo = MAYO_MESOMORPH.scaled(ft.static_gain, name=f"{MAYO_MESOMORPH.name} at the arm's "
                                     f"static gain, t={t:.1f} s")
        out.append(Instant(t, ft, arm, mayo, analyse(rotorcraft, arm, nominal_gearing, max_gearing),
                           analyse(rotorcraft, mayo, nominal_gearing, max_gearing)))
    label = meta["preset"] + (f", TLAM {level:g}" if level else ", relaxed")
    return RunBounce(path, label, meta["preset"], meta["cockpit"], level, out)


def run_study(paths: Sequence[Path], rotorcraft: HoverRotorcraft,
              nominal_gearing: float = NOMINAL_GEARING, max_gearing: float = MAX_GEARING,
              pilots: Sequence[PassivePilot] = ()) -> Study:
    """The study over the runs at ``paths`` and the published ``pilots`` (their own gain)."""
    runs = [analyse_run(p, rotorcraft, nominal_gearing, max_gearing) for p in paths]
    published = [(p, analyse(rotorcraft, p, nominal_gearing, max_gearing)) for p in pilots]
    return Study(rotorcraft, nominal_gearing, max_gearing, runs, published)


# ------------------------------------------------------------------------------ tables
def _num(x: float | None, fmt: str = ".6g") -> str:
    return "" if x is None else format(x, fmt)


INSTANT_COLUMNS = (
    "run", "preset", "tlam_level", "t_s", "k_lever_Nm_per_rad", "r_lever_Nms_per_rad",
    "m_lever_kgm2", "b_kgm", "static_gain_rad_per_mps2", "static_gain_deg_per_g",
    "natural_frequency_hz", "damping_ratio", "critical_gearing", "crossing_frequency_hz",
    "critical_loop_gain_rad_per_mps2", "bounce_frequency_hz", "bounce_damping_ratio", "margin",
    "mayo_critical_gearing", "mayo_crossing_frequency_hz", "mayo_critical_loop_gain_rad_per_mps2",
    "mayo_bounce_frequency_hz", "mayo_bounce_damping_ratio", "rotorcraft", "nominal_gearing")


def _loop_gain(result: BounceResult, static_gain: float) -> float | None:
    return None if result.critical_gearing is None else result.critical_gearing * abs(static_gain)


def instant_rows(run: RunBounce, study: "Study") -> list[list[str]]:
    """One row per instant, :data:`INSTANT_COLUMNS`."""
    rows = []
    for i in run.instants:
        f = i.feedthrough
        rows.append([run.path.name, run.preset, _num(run.tlam_level), _num(i.t, ".3f"),
                     _num(f.stiffness), _num(f.damping), _num(f.inertia),
                     _num(f.acceleration_gain), _num(f.static_gain),
                     _num(math.degrees(f.static_gain) * G0),
                     _num(f.natural_frequency / (2 * math.pi)), _num(f.damping_ratio),
                     _num(i.arm.critical_gearing), _num(i.arm.crossing_frequency_hz),
                     _num(_loop_gain(i.arm, f.static_gain)), _num(i.arm.bounce_frequency_hz),
                     _num(i.arm.bounce_damping_ratio), _num(i.arm.margin),
                     _num(i.mayo.critical_gearing), _num(i.mayo.crossing_frequency_hz),
                     _num(_loop_gain(i.mayo, f.static_gain)), _num(i.mayo.bounce_frequency_hz),
                     _num(i.mayo.bounce_damping_ratio), study.rotorcraft.name,
                     _num(study.nominal_gearing)])
    return rows


def _csv(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """CSV text (quoted where a field holds a comma or a quote)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buf.getvalue()


def _median(values: Sequence[float | None]) -> float | None:
    finite = [v for v in values if v is not None]
    return float(np.median(finite)) if finite else None


def _lowest(values: Sequence[float | None]) -> float | None:
    finite = [v for v in values if v is not None]
    return min(finite) if finite else None


SUMMARY_COLUMNS = ("run", "label", "instants", "static_gain_deg_per_g", "natural_frequency_hz",
                   "damping_ratio", "critical_gearing_lowest", "critical_gearing_median",
                   "crossing_frequency_hz", "bounce_damping_ratio_at_nominal",
                   "mayo_critical_gearing_median", "mayo_crossing_frequency_hz",
                   "mayo_bounce_damping_ratio_at_nominal")


def summary(run: RunBounce) -> dict[str, float | None | str | int]:
    """Medians over the run's instants (the lowest critical gearing too)."""
    ins = run.instants
    return {
        "run": run.path.name, "label": run.label, "instants": len(ins),
        "static_gain_deg_per_g": _median([math.degrees(i.feedthrough.static_gain) * G0
                                          for i in ins]),
        "natural_frequency_hz": _median([i.feedthrough.natural_frequency / (2 * math.pi)
                                         for i in ins]),
        "damping_ratio": _median([i.feedthrough.damping_ratio for i in ins]),
        "critical_gearing_lowest": _lowest([i.arm.critical_gearing for i in ins]),
        "critical_gearing_median": _median([i.arm.critical_gearing for i in ins]),
        "crossing_frequency_hz": _median([i.arm.crossing_frequency_hz for i in ins]),
        "bounce_damping_ratio_at_nominal": _median([i.arm.bounce_damping_ratio for i in ins]),
        "mayo_critical_gearing_median": _median([i.mayo.critical_gearing for i in ins]),
        "mayo_crossing_frequency_hz": _median([i.mayo.crossing_frequency_hz for i in ins]),
        "mayo_bounce_damping_ratio_at_nominal": _median([i.mayo.bounce_damping_ratio
                                                         for i in ins]),
    }


def _cell(v) -> str:
    if v is None:
        return "stable"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def format_table(study: Study) -> str:
    """The printed table: one line per run, then the published pilot models."""
    r = study.rotorcraft
    lines = [f"Collective bounce: {r.name}, hover; nominal gearing G = {study.nominal_gearing:g} "
             f"rad/rad; critical gearing searched up to {study.max_gearing:g}",
             "run                          static gain  f_n   zeta   G_crit (lowest, median)"
             "  f_cross  zeta_bounce@G_nom | Mayo dynamics at our gain: G_crit  f_cross  zeta",
             "                             [deg/g]      [Hz]                              "
             "  [Hz]                       |                            [Hz]"]
    for run in study.runs:
        s = summary(run)
        lines.append(
            f"{run.label[:28]:<28} {_cell(s['static_gain_deg_per_g']):>10}  "
            f"{_cell(s['natural_frequency_hz']):>5} {_cell(s['damping_ratio']):>5}  "
            f"{_cell(s['critical_gearing_lowest']):>8} {_cell(s['critical_gearing_median']):>8}"
            f"        {_cell(s['crossing_frequency_hz']):>6}  "
            f"{_cell(s['bounce_damping_ratio_at_nominal']):>8}           | "
            f"{_cell(s['mayo_critical_gearing_median']):>27} "
            f"{_cell(s['mayo_crossing_frequency_hz']):>7} "
            f"{_cell(s['mayo_bounce_damping_ratio_at_nominal']):>5}")
    for pilot, res in study.pilots:
        lines.append(f"{pilot.name[:28]:<28} {_cell(math.degrees(pilot.dc_gain) * G0):>10}  "
                     f"G_crit {_cell(res.critical_gearing)} at {_cell(res.crossing_frequency_hz)}"
                     f" Hz, bounce zeta {res.bounce_damping_ratio:.3g} at G_nom")
    lines.append("G_crit x |static gain| (the critical loop gain, rad of blade pitch per m/s^2) "
                 "compares pilots whatever their gain: see summary.csv and bounce.csv.")
    return "\n".join(lines)


def pilot_rows(study: Study) -> list[list[str]]:
    """The pilot models: Mayo's shape (its loop gain from the first run's instants) and the
    published ones with their own gain."""
    rows = []
    mayo_gains = [_loop_gain(i.mayo, i.feedthrough.static_gain)
                  for run in study.runs for i in run.instants]
    poles = " ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in MAYO_MESOMORPH.poles)
    rows.append([MAYO_MESOMORPH.name, "1 (unit shape; used at the arm's static gain)", poles,
                 _num(_median(mayo_gains)), "", "", MAYO_MESOMORPH.source])
    for pilot, res in study.pilots:
        poles = " ".join(f"{p.real:.4g}{p.imag:+.4g}j" for p in pilot.poles)
        rows.append([pilot.name, _num(pilot.dc_gain), poles,
                     _num(_loop_gain(res, pilot.dc_gain)), _num(res.critical_gearing),
                     _num(res.crossing_frequency_hz), pilot.source])
    return rows


PILOT_COLUMNS = ("pilot", "static_gain_rad_per_mps2", "poles_per_s",
                 "critical_loop_gain_rad_per_mps2", "critical_gearing", "crossing_frequency_hz",
                 "source")


def reference_instant(study: Study) -> tuple[RunBounce, Instant]:
    """The instant the root locus is drawn at: the first run's instant of median k."""
    run = study.runs[0]
    ks = [i.feedthrough.stiffness for i in run.instants]
    return run, run.instants[int(np.argsort(ks)[len(ks) // 2])]


def root_locus(study: Study, points: int = 240) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Gearings (points,) from max_gearing·1e-3 to max_gearing and, per pilot, the roots
    (points, n) at the reference instant."""
    _, inst = reference_instant(study)
    gearings = np.geomspace(study.max_gearing * 1e-3, study.max_gearing, points)
    return gearings, {key: BounceLoop(study.rotorcraft, inst.pilot(key)).root_locus(gearings)
                      for key in ("arm", "mayo")}


# ------------------------------------------------------------------------------ figures
def _figure(width: float, height: float):
    return report_figure(width, height, layout="constrained")


def _png(fig) -> bytes:
    return report_png(fig)[0]


def root_locus_figure(study: Study, gearings: np.ndarray, loci: dict[str, np.ndarray]):
    """Closed-loop roots over the gearing (:func:`root_locus`), the arm's and Mayo's dynamics
    at its gain, at the reference instant; the nominal and critical gearings marked."""
    run, inst = reference_instant(study)
    fig = _figure(10.0, 4.6)
    axes = fig.subplots(1, 2)
    for ax, (key, roots), res, title in zip(axes, loci.items(), (inst.arm, inst.mayo),
                                            ("identified arm", "Mayo's dynamics, our gain")):
        colours = np.log10(np.repeat(gearings[:, None], roots.shape[1], axis=1))
        sc = ax.scatter(roots.real.ravel(), roots.imag.ravel() / (2 * np.pi), c=colours.ravel(),
                        s=4, cmap="viridis")
        nominal = res.roots
        ax.plot(nominal.real, nominal.imag / (2 * np.pi), "k+", ms=9,
                label=f"G = {study.nominal_gearing:g} (nominal)")
        if res.critical_gearing is not None:
            crit = BounceLoop(study.rotorcraft, inst.pilot(key)).eigenvalues(
                res.critical_gearing)
            ax.plot(crit.real, crit.imag / (2 * np.pi), "rx", ms=8,
                    label=f"G = {res.critical_gearing:.3g} (critical)")
        ax.axvline(0.0, color="0.4", lw=0.8)
        ax.set_xlim(-40, 10)
        ax.set_ylim(0, 12)
        ax.set_xlabel("real part [1/s]")
        ax.set_ylabel("frequency [Hz]")
        ax.set_title(f"{title}, {run.label}, t = {inst.t:.1f} s", fontsize=9)
        ax.legend(fontsize=7, loc="upper left")
    fig.colorbar(sc, ax=axes, label="log10 gearing [rad/rad]")
    return fig


def critical_gearing_figure(study: Study):
    """Critical gearing over time per run (solid: the arm; dashed: Mayo's dynamics at its
    gain), the nominal gearing as a line; and the bounce damping at the nominal gearing."""
    fig = _figure(9.0, 6.0)
    top, bottom = fig.subplots(2, 1, sharex=True)
    for k, run in enumerate(study.runs):
        colour = f"C{k % 10}"
        t = [i.t for i in run.instants]
        top.plot(t, [np.nan if i.arm.critical_gearing is None else i.arm.critical_gearing
                     for i in run.instants], "o-", color=colour, ms=3, label=run.label)
        top.plot(t, [np.nan if i.mayo.critical_gearing is None else i.mayo.critical_gearing
                     for i in run.instants], "--", color=colour, lw=1)
        bottom.plot(t, [i.arm.bounce_damping_ratio for i in run.instants], "o-", color=colour,
                    ms=3)
        bottom.plot(t, [i.mayo.bounce_damping_ratio for i in run.instants], "--", color=colour,
                    lw=1)
    top.axhline(study.nominal_gearing, color="k", lw=0.8, label="nominal gearing")
    top.set_yscale("log")
    top.set_ylabel("critical gearing [rad/rad]")
    top.set_title(f"{study.rotorcraft.name}: solid the identified arm, dashed Mayo's mesomorph "
                  "dynamics at the arm's static gain", fontsize=9)
    top.legend(fontsize=7)
    bottom.axhline(0.0, color="k", lw=0.8)
    bottom.set_ylabel(f"bounce damping ratio at G = {study.nominal_gearing:g}")
    bottom.set_xlabel("t [s]")
    return fig


#: Frequencies of the frequency responses [Hz].
FREQUENCIES = np.geomspace(0.05, 20.0, 400)


def frequency_responses(study: Study) -> dict[str, np.ndarray]:
    """At the reference instant, over :data:`FREQUENCIES` [Hz] (complex each): the arm's H and
    Mayo's at its gain [rad per m/s²], the rotorcraft's P = a_z/δθ [m/s² per rad], and the open
    loops G_nom P H of both (the loop closes on 1 − G P H = 0: unstable where it circles +1)."""
    _, inst = reference_instant(study)
    f = FREQUENCIES
    arm, mayo = inst.arm_pilot.response(f), inst.mayo_pilot.response(f)
    p = study.rotorcraft.acceleration_response(f)
    g = study.nominal_gearing
    return {"arm": arm, "mayo": mayo, "rotorcraft": p, "loop_arm": g * p * arm,
            "loop_mayo": g * p * mayo}


def feedthrough_figure(study: Study, responses: dict[str, np.ndarray]):
    """|H| [deg/g] and phase of the feedthrough at every instant of every run, Mayo's at the
    first run's median gain, and the open loop G_nom P H at the reference instant
    (:func:`frequency_responses`)."""
    f = FREQUENCIES
    fig = _figure(9.0, 8.6)
    mag, phase, loop = fig.subplots(3, 1, sharex=True)
    scale = math.degrees(1.0) * G0
    for k, run in enumerate(study.runs):
        for j, inst in enumerate(run.instants):
            h = inst.feedthrough.response(f)
            kw = {"label": run.label} if j == 0 else {}
            mag.loglog(f, np.abs(h) * scale, color=f"C{k % 10}", lw=0.7, **kw)
            phase.semilogx(f, np.degrees(np.unwrap(np.angle(h))), color=f"C{k % 10}", lw=0.7)
    gains = [i.feedthrough.static_gain for i in study.runs[0].instants]
    mayo = MAYO_MESOMORPH.scaled(float(np.median(gains))).response(f)
    mag.loglog(f, np.abs(mayo) * scale, "k--", lw=1.2, label="Mayo mesomorph at our gain")
    phase.semilogx(f, np.degrees(np.unwrap(np.angle(mayo))), "k--", lw=1.2)
    for pilot, _ in study.pilots:
        h = pilot.response(f)
        mag.loglog(f, np.abs(h) * scale, ":", lw=1.2, label=pilot.name)
        phase.semilogx(f, np.degrees(np.unwrap(np.angle(h))), ":", lw=1.2)
    mag.set_ylabel("|lever / cockpit acc.| [deg/g]")
    mag.legend(fontsize=7)
    phase.set_ylabel("phase [deg]")
    mag.set_title("Biodynamic feedthrough: cockpit vertical acceleration to lever rotation "
                  "(lever up, acceleration up positive)", fontsize=9)
    run, inst = reference_instant(study)
    loop.loglog(f, np.abs(responses["loop_arm"]), color="C0", label="identified arm")
    loop.loglog(f, np.abs(responses["loop_mayo"]), "k--", label="Mayo's dynamics at our gain")
    loop.axhline(1.0, color="0.5", lw=0.8)
    for key, style in (("loop_arm", "C0o"), ("loop_mayo", "ko")):
        h = responses[key]
        # where the open loop's phase passes 0 (mod 360): the candidates for instability
        ph = np.angle(h)
        cross = np.flatnonzero((np.sign(ph[:-1]) != np.sign(ph[1:])) & (np.abs(ph[:-1]) < 1.5))
        loop.plot(f[cross], np.abs(h[cross]), style, ms=5, mfc="none")
    loop.set_ylabel(f"|G P H| at G = {study.nominal_gearing:g}")
    loop.set_xlabel("frequency [Hz]")
    loop.set_title(f"open loop at {run.label}, t = {inst.t:.1f} s (circles: phase 0; unstable "
                   "where such a point lies above 1)", fontsize=9)
    loop.legend(fontsize=7)
    return fig


# ------------------------------------------------------------------------------ writing
def write_study(study: Study, out: str | Path) -> list[Path]:
    """CSV and PNG files into ``out``; each run's own rows into ``<bag>/bounce/bounce.csv``.
    Returns the paths written into ``out``."""
    out = Path(out)
    all_rows = [row for run in study.runs for row in instant_rows(run, study)]
    paths = [out / CSV_NAME, out / "summary.csv", out / "pilots.csv", out / "root_locus.csv",
             out / "root_locus.png", out / "critical_gearing.png", out / "feedthrough.png",
             out / "frequency_response.csv"]
    write_text_atomic(paths[0], _csv(INSTANT_COLUMNS, all_rows))
    write_text_atomic(paths[1], _csv(SUMMARY_COLUMNS, [[_num(v) if isinstance(v, float) or v is
                                                        None else str(v) for v in
                                                        summary(run).values()]
                                                       for run in study.runs]))
    write_text_atomic(paths[2], _csv(PILOT_COLUMNS, pilot_rows(study)))
    gearings, loci = root_locus(study)
    header = ["gearing"] + [f"{key}_root{j + 1}_{part}" for key, roots in loci.items()
                            for j in range(roots.shape[1]) for part in ("re", "im")]
    rows = [[_num(g)] + [_num(v) for roots in loci.values() for r in roots[n]
                         for v in (r.real, r.imag)] for n, g in enumerate(gearings)]
    write_text_atomic(paths[3], _csv(header, rows))
    responses = frequency_responses(study)
    write_bytes_atomic(paths[4], _png(root_locus_figure(study, gearings, loci)))
    write_bytes_atomic(paths[5], _png(critical_gearing_figure(study)))
    write_bytes_atomic(paths[6], _png(feedthrough_figure(study, responses)))
    header = ["frequency_hz"] + [f"{key}_{part}" for key in responses for part in ("abs", "deg")]
    rows = [[_num(fi)] + [_num(v) for h in responses.values()
                          for v in (abs(h[n]), math.degrees(np.angle(h[n])))]
            for n, fi in enumerate(FREQUENCIES)]
    write_text_atomic(paths[7], _csv(header, rows))
    for run in study.runs:
        write_text_atomic(run_csv(run.path), _csv(INSTANT_COLUMNS, instant_rows(run, study)))
    return paths


def run_csv(run_dir: Path) -> Path:
    """Where :func:`write_study` puts a run's own rows (what the run report reads)."""
    run_dir = Path(run_dir)
    if run_dir.is_file():
        return run_dir.with_name(f"{run_dir.stem}_bounce") / CSV_NAME
    return run_dir / RUN_SUBDIR / CSV_NAME


__all__ = ["MAYO_MESOMORPH", "NOMINAL_GEARING", "BounceStudyError", "Study", "analyse_run",
           "find_runs", "format_table", "load_pilot_model", "resolve_input", "run_csv",
           "run_study", "write_study"]
