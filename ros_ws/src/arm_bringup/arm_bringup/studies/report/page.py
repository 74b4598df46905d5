r"""``arm report``: the report of one run, from its bag alone (thesis 4.3, Figs. 38, 40-46).

:func:`write_report` reads the bag (:mod:`.run_data`), draws each stage's figures (:mod:`.lever`,
:mod:`.kinematics`, :mod:`.dynamics`, :mod:`.impedance`, :mod:`.tlam`, :mod:`.bounce`) and
writes into one folder (:func:`arm_bringup.studies.results.report_dir` by default):

- ``index.html``: one self-contained page (inline CSS, no external resource, readable without
  JavaScript) with a summary table at the top, then one section per stage whose data the bag
  has, each figure a PNG referenced by relative path with a caption saying what is shown and
  in which units, and a list of the sections left out and why (a run without the impedance
  stage, no TLAM level, ...). A five-line inline script only marks each ``<img>`` with
  ``data-loaded="yes"``/``"no"`` (``naturalWidth > 0``) and ``<body data-images-loaded="k/n">``
  once the page has loaded, so a headless browser's dumped DOM tells whether every figure
  loaded;
- one PNG per figure and one CSV per figure with the figure's data (a header row with the
  units in brackets; floats as ``repr``, the shortest text that reads back as the bag's
  number). Per-sample CSVs keep every sample; a long time history is drawn as its min/max
  envelope (:func:`.plots.plotted`), the values at the frozen instants as markers
  (:func:`.plots.instant_style`).

Figures (those whose data is absent are left out):

============================  =====================================================  ========
file                          what                                                    thesis
============================  =====================================================  ========
``lever``                     lever position [% of travel] and angle [deg], rate      Fig. 38
``joint_angles``              the 7 joint angles q [deg]                               (4.3.1)
``joint_torques``             joint torques c = M q̈ + h + g [N m] (+ reserves)        Fig. 40
``activations_shoulder``      activation of the most active shoulder muscles [-]      Fig. 41
``activations_forearm``       activation of the most active elbow/forearm muscles     Fig. 42
``muscles_mean``              mean and peak activation of all 25 muscles               -
``lever_impedance``           lever position [%] over k, r, f_n, ζ at the instants     Fig. 43
``impedance_eigenvalues``     eigenvalues of the hand's 6x6 K and R over time          (4.3.3)
``stiffness_ellipses``        translational stiffness ellipses side by side, 3 planes  -
``linearisation_terms``       lever k of every linearisation term, static stability    -
``tlam``                      TLAM level: k_max, gains of tr K and tr R                Fig. 45
============================  =====================================================  ========

plus ``impedance_matrices.csv`` (the 36 + 36 entries of K and R at each instant, the data
behind the eigenvalues and the ellipses). Body-type comparisons (Fig. 46) need several runs:
a one-run report says so.

plus ``summary.csv``: the summary table's numbers in one row (drops, latency and real-time
factor included, empty where the run has none).

Plots use matplotlib's Agg canvas through the object-oriented API (no pyplot, no screen).

**Speed** (:class:`Speed`): the bag is read through its MCAP indexes and decoded column-wise
(:mod:`.payloads`, :func:`.run_data.read_run`), the long traces are drawn as their min/max
envelope (:func:`.plots.plotted`), the per-sample CSVs are written by :mod:`.csv_text`, and
the figures are drawn by forked worker processes (one per core, at most 2), each writing its
own PNG and CSVs. The files are the same bytes either way.
"""

from __future__ import annotations

import html
import math
import multiprocessing
import os
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from html.parser import HTMLParser
from pathlib import Path

import numpy as np

from arm_pipeline import topics as T
from arm_rostools.atomic import write_bytes_atomic, write_text_atomic

from ...run_stats import overdamped_note
from ...stages import PIPELINE
from ..errors import ReportError
from ..results import (
    INDEX,
    SCRIPT,
    FigureEntry,
    Section,
    absent_html,
    grid_table,
    kv_table,
    page_start,
    report_dir,
    rows_text,
    section_html,
)
from . import csv_text, plots
from .airframe import airframe_rows, airframe_table
from .bounce import bounce_figure, bounce_rows
from .dynamics import (
    TOP_MUSCLES,
    activation_figure,
    joint_torques_figure,
    muscles_mean_figure,
    ranked,
)
from .impedance import eigenvalues_figure, ellipses_figure, lever_impedance_figure
from .kinematics import joint_angles_figure
from .lever import lever_figure
from .plots import sig
from .run_data import RunData, read_run
from .stability import stability_rows, stability_table
from .terms import terms_figure, unstable_times
from .tlam import tlam_figure, tlam_rows

#: Every file name a report writes (stale ones of an earlier report in the folder are removed).
FIGURE_KEYS = ("lever", "joint_angles", "joint_torques", "activations_shoulder",
               "activations_forearm", "muscles_mean", "lever_impedance",
               "impedance_eigenvalues", "stiffness_ellipses", "linearisation_terms", "tlam",
               "bounce")
EXTRA_CSVS = ("impedance_matrices", "summary")
#: The summary's machine-readable twin (one row).
SUMMARY = "summary"


def _run_kind(run: RunData) -> str:
    if run.timing is None:
        return "not recorded"
    return "batch" if run.timing.batch else "live"


def _stage_drops(run: RunData) -> int:
    """The samples the stages say they dropped (their last diagnostics, summed)."""
    return sum(int(st.values.get("samples_dropped", 0) or 0) for st in run.statuses.values())


def timing_rows(run: RunData) -> list[tuple[str, str]]:
    """The summary's rows of drops, latency and real-time factor (from the bag's counts and
    times: :func:`.run_data.run_timing`)."""
    timing = run.timing
    if timing is None:
        return []
    rows = []
    lost = {t: n for t, n in timing.dropped.items() if n}
    stage_drops = _stage_drops(run)
    if timing.dropped:
        where = ("none: every per-sample topic has all "
                 f"{run.samples} input samples ({len(timing.dropped)} topics)" if not lost else
                 "; ".join(f"{t} {n} of {run.samples}" for t, n in lost.items()))
        rows.append(("dropped samples", f"{where}; the stages' own count: {stage_drops}"))
    if timing.batch:
        rows += [("latency", "none: a batch run (arm process) logs every message at its "
                             "sample time"),
                 ("real-time factor", "none: a batch run (arm process prints its wall time)")]
        return rows
    if timing.latencies:
        rows.append(("latency (p50 / p99)", "; ".join(
            f"{'whole pipeline' if x.stage == 'pipeline' else x.stage} {sig(x.p50_ms)} / "
            f"{sig(x.p99_ms)} ms" for x in timing.latencies)
            + " (a sample's input to its output being published)"))
    rows.append(("real-time factor", f"{sig(timing.real_time_factor)} (sample time per "
                                     "receive time of the last per-sample output)"))
    return rows


def summary_csv(run: RunData) -> str:
    """``summary.csv``: the summary's numbers in one row, floats as ``repr``; a quantity the
    run does not have (no impedance, a batch run's latency) is an empty cell."""
    nan = math.nan
    lever_t = run.lever.t if run.lever is not None else np.zeros(0)
    span = float(lever_t[-1] - lever_t[0]) if len(lever_t) else nan
    imp = run.impedance
    means = {}
    for key, name in (("mean k_lever [N m/rad]", "k_lever"),
                      ("mean r_lever [N m s/rad]", "r_lever"),
                      ("mean natural frequency [Hz]", "natural_frequency"),
                      ("mean damping ratio [-]", "damping_ratio")):
        v = float(np.nanmean(imp.lever_value(name))) if imp is not None and len(imp.t) else nan
        means[key] = v / (2 * math.pi) if name == "natural_frequency" else v
    reserve = (float(np.abs(run.reserves.values).max()) if run.reserves is not None
               and run.reserves.values.size else nan)
    timing = run.timing
    lost = max(timing.dropped.values()) if timing is not None and timing.dropped else None
    stage_drops = _stage_drops(run)
    latency = {x.stage: x for x in (timing.latencies if timing is not None else ())}
    row: dict[str, object] = {
        "bag": str(run.path), "run": _run_kind(run), "samples": run.samples,
        "duration [s]": span,
        "rate [Hz]": (len(lever_t) - 1) / span if len(lever_t) > 1 and span > 0 else nan,
        "frozen instants": len(imp.t) if imp is not None else 0, **means,
        "largest reserve torque [N m]": reserve,
        "dropped samples (most on one per-sample topic)": lost,
        "dropped by the stages": stage_drops if run.statuses else None}
    for stage in (*PIPELINE.stage_names, "pipeline"):
        for q in ("p50", "p99"):
            x = latency.get(stage)
            row[f"latency {stage} {q} [ms]"] = None if x is None else getattr(x, f"{q}_ms")
    rtf = timing.real_time_factor if timing is not None else nan
    row["real-time factor [-]"] = rtf if math.isfinite(rtf) else None
    cells = [None if isinstance(v, float) and not math.isfinite(v) else v
             for v in row.values()]
    return rows_text(list(row), [cells])


def summary_rows(run: RunData) -> list[tuple[str, str]]:
    """The summary table at the top of the page: (what, value) pairs, every measured number
    to :data:`DIGITS` significant digits (:func:`sig`)."""
    md = run.metadata
    rows = [("bag", str(run.path)),
            ("input", md.get("source_file") or md.get("input") or "not recorded"),
            ("pipeline", md.get("pipeline", "not recorded")),
            ("preset", md.get("preset", "not recorded")),
            ("cockpit", md.get("cockpit", "not recorded")),
            ("stages", md.get("stages", "not recorded").replace(",", ", "))]
    if run.lever is not None and len(run.lever.t):
        t = run.lever.t
        span = float(t[-1] - t[0])
        rate = (len(t) - 1) / span if span > 0 else math.nan
        rows += [("samples", f"{len(t)} on {T.COLLECTIVE}"),
                 ("duration", f"{sig(span)} s of sample time ({sig(t[0])} .. {sig(t[-1])} s), "
                              f"{sig(rate)} Hz")]
    else:
        rows.append(("duration", f"{sig(run.duration_s)} s of log time (no lever topic)"))
    rows += timing_rows(run)
    if run.impedance is not None:
        imp = run.impedance
        fn = imp.lever_value("natural_frequency") / (2 * math.pi)
        zeta = float(np.nanmean(imp.lever_value("damping_ratio")))
        rows += [("frozen instants", f"{len(imp.t)}: " + ", ".join(sig(t) for t in imp.t[:16])
                  + (" ..." if len(imp.t) > 16 else "") + " s"),
                 ("mean lever stiffness k",
                  f"{sig(np.nanmean(imp.lever_value('k_lever')))} N m/rad"),
                 ("mean lever damping r",
                  f"{sig(np.nanmean(imp.lever_value('r_lever')))} N m s/rad"),
                 ("mean natural frequency", f"{sig(np.nanmean(fn))} Hz" + overdamped_note(zeta)),
                 ("mean damping ratio", sig(zeta))]
    levels = {v.get("tlam_level") for _, v in run.impedance_reports}
    if levels:
        rows.append(("TLAM level", ", ".join(sig(float(x)) for x in sorted(levels))
                     + " (fraction of k_max; 0 = minimum activation)"))
    if run.activations is not None:
        mean, labels, _ = ranked(run)
        top = np.argsort(-mean)[:TOP_MUSCLES]
        rows.append(("most active muscles", "; ".join(f"{labels[i]} {sig(mean[i])}"
                                                      for i in top) + " (mean activation)"))
    if run.reserves is not None:
        peak = float(np.abs(run.reserves.values).max()) if run.reserves.values.size else 0.0
        rows.append(("largest reserve torque", f"{sig(peak)} N m"))
    return rows


def _status_rows(run: RunData) -> list[list[str]]:
    out = []
    for name, st in run.statuses.items():
        v = st.values
        out.append([name.split(":")[0], st.level, st.message, v.get("samples_received", ""),
                    v.get("samples_processed", ""), v.get("samples_dropped", "")])
    return out


def page_html(run: RunData, sections: Sequence[Section], absent: Sequence[tuple[str, str]]
              ) -> str:
    """The ``index.html`` text: summary, sections (figures by relative path), absences."""
    parts = page_start(f"Run report: {run.path.name}")
    parts += ["<p>The pilot's arm on the collective lever, from the bag alone (thesis 4.3, "
              "Figs. 38, 40-46). Every figure's data is in the CSV linked under it.</p>",
              "<nav>" + "".join(f"<a href=\"#{s.key}\">{html.escape(s.title)}</a>"
                                for s in sections) + "</nav>",
              "<h2 id=\"summary\">Summary</h2>", kv_table(summary_rows(run)),
              f"<p>Data: <a href=\"{SUMMARY}.csv\">{SUMMARY}.csv</a> (the numbers in one "
              "row, in full).</p>"]
    parts.append(grid_table(["topic", "type", "messages"],
                             [[n, ty, str(c)] for n, (ty, c) in run.topics.items()],
                             "Messages per topic"))
    if run.statuses:
        parts.append(grid_table(["stage", "level", "last report", "received", "processed",
                                  "dropped"], _status_rows(run), "Stage diagnostics (last)"))
    parts += [section_html(s) for s in sections]
    parts.append(absent_html(absent))
    parts.append(f"<p class=\"absent\">Written by <code>arm report</code> "
                 f"(arm_bringup.studies.report).</p>{SCRIPT}</body></html>\n")
    return "\n".join(parts)


@dataclass(frozen=True)
class FigureJob:
    """One figure of a section to draw: ``draw(run, *args)`` gives its entry (or None when
    its data turns out to be absent); ``weight``: how much work it is, for the order the
    workers take them in (the per-sample figures first: their CSVs are most of the work)."""

    section: str
    draw: Callable[..., FigureEntry | None]
    args: tuple = ()
    weight: float = 1.0


def plan_sections(run: RunData) -> tuple[list[Section], list[FigureJob],
                                         list[tuple[str, str]]]:
    """The sections the bag's data supports (without their figures), the figures to draw
    into them in order, and (section, why absent) for the others."""
    sections: list[Section] = []
    absent: list[tuple[str, str]] = []
    jobs: list[FigureJob] = []

    def job(section: Section, draw: Callable[..., FigureEntry | None], *args,
            samples: int = 0, columns: int = 0) -> None:
        jobs.append(FigureJob(section.key, draw, args, 1.0 + samples * columns / 60_000))

    def topic_missing(*names: str) -> str:
        return "the bag has no messages on " + " or ".join(names)

    if run.lever is not None:
        sections.append(Section("lever", "Lever trace (Fig. 38)"))
        job(sections[-1], lever_figure, samples=len(run.lever.t), columns=6)
    else:
        absent.append(("Lever trace", topic_missing(T.COLLECTIVE)))
    if run.joints is not None:
        sections.append(Section("kinematics", "Joint angles (inverse kinematics)"))
        job(sections[-1], joint_angles_figure, samples=len(run.joints.t),
            columns=1 + len(run.joints.names))
    else:
        absent.append(("Joint angles", topic_missing(T.JOINT_KINEMATICS, T.JOINT_STATES)
                       + " (no IK stage in this run)"))
    dyn = Section("dynamics", "Joint torques and muscle activations (Figs. 40-42)")
    if run.torques is not None:
        job(dyn, joint_torques_figure, samples=len(run.torques.t),
            columns=1 + 2 * len(run.torques.names))
    else:
        absent.append(("Joint torques", topic_missing(T.JOINT_TORQUES)
                       + " (no dynamics stage in this run)"))
    if run.activations is not None:
        for group in ("shoulder", "forearm"):
            job(dyn, activation_figure, group, samples=len(run.activations.t),
                columns=1 + 2 * TOP_MUSCLES)
        job(dyn, muscles_mean_figure)
    else:
        absent.append(("Muscle activations", topic_missing(T.MUSCLE_ACTIVATIONS)
                       + " (no dynamics stage in this run)"))
    if any(j.section == dyn.key for j in jobs):
        sections.append(dyn)
    if run.impedance is not None and len(run.impedance.t):
        imp = Section("impedance", "Impedance at the lever and the hand (Fig. 43)",
                      intro=f"{len(run.impedance.t)} frozen instants.")
        job(imp, lever_impedance_figure)
        if run.impedance.stiffness is not None or run.impedance.damping is not None:
            job(imp, eigenvalues_figure)
            job(imp, ellipses_figure)
        else:
            absent.append(("6x6 impedance", topic_missing(T.IMPEDANCE_STIFFNESS,
                                                          T.IMPEDANCE_DAMPING)))
        if run.impedance.variants is not None:
            job(imp, terms_figure)
            flagged = unstable_times(run)
            if flagged:
                imp.intro += (f" At {len(flagged)} of them the arm is not statically stable "
                              "on the lever once every linearisation term is included "
                              "(K_θ + G + K_g: the figure of every term).")
        else:
            absent.append(("Every linearisation term", topic_missing(T.IMPEDANCE_VARIANTS)
                           + " (a bag recorded before issue 20)"))
        sections.append(imp)
    else:
        absent.append(("Impedance", topic_missing(T.IMPEDANCE_LEVER)
                       + " (no impedance stage in this run, or a run shorter than its "
                         "first frozen instant)"))
    if tlam_rows(run):
        sections.append(Section("tlam", "Torque-less activation modes (Figs. 44-45)"))
        job(sections[-1], tlam_figure)
    elif run.impedance is not None:
        absent.append(("TLAM", "the run was processed at the minimum activation (TLAM level "
                               "0): no tlam_* values in the impedance diagnostics"))
    stability = stability_rows(run.path)
    if stability:
        intro, table = stability_table(stability)
        sections.append(Section("stability", "Co-contraction for stability on the lever",
                                intro=intro, tables=[table]))
    else:
        absent.append(("Co-contraction for stability", "no <bag>/stability/stability.csv: arm "
                                                       "study stability RUN -o DIR writes it "
                                                       "(and updates this report)"))
    moving = airframe_rows(run.path)
    if moving:
        intro, table = airframe_table(moving)
        sections.append(Section("airframe", "The airframe's motion", intro=intro,
                                tables=[table]))
    elif run.metadata.get("airframe_acceleration") == "True":
        absent.append(("The airframe's motion", "no <bag>/airframe/airframe.csv: arm study "
                                                "airframe RUN writes it (and updates this "
                                                "report)"))
    bounce = bounce_rows(run.path)
    if bounce:
        sections.append(Section("bounce", "Collective bounce"))
        job(sections[-1], bounce_figure, bounce)
    else:
        absent.append(("Collective bounce", "no <bag>/bounce/bounce.csv: arm study bounce RUN "
                                            "-o DIR writes it (and updates this report)"))
    absent.append(("Body types and TLAM levels compared (Fig. 46)",
                   "a comparison needs several runs: the report of an arm process sweep "
                   "(arm report SWEEP_DIR) has it; this report shows one run "
                   f"(preset {run.metadata.get('preset', 'not recorded')})"))
    return sections, jobs, absent


def build_sections(run: RunData) -> tuple[list[Section], list[tuple[str, str]]]:
    """The sections the bag's data supports with their figures (drawn here, in this
    process), and (section, why absent) for the others."""
    sections, jobs, absent = plan_sections(run)
    by_key = {s.key: s for s in sections}
    for j in jobs:
        entry = j.draw(run, *j.args)
        if entry is not None:
            by_key[j.section].figures.append(entry)
    return sections, absent


@dataclass(frozen=True)
class Speed:
    """How :func:`write_report` goes fast; the files are the same bytes with any of these
    off (the PNGs but for the envelope's drawing). :meth:`baseline` turns every one off:
    the path before issue 22, which ``bench/bench_report.py`` measures against.

    Attributes:
        indexed: Read the bag through its MCAP indexes (:mod:`.payloads`).
        workers: Processes drawing the figures (None: one per core, at most 2; 1: this
            process). More than one needs the ``fork`` start method and a process without
            other threads (forking a threaded process can deadlock): else this process.
        decimate: Draw long traces as their min/max envelope (:data:`.plots.PLOT_BUCKETS`).
        fast_csv: Write the per-sample CSVs with :func:`.csv_text.columns_csv`.
    """

    indexed: bool = True
    workers: int | None = None
    decimate: bool = True
    fast_csv: bool = True

    @classmethod
    def baseline(cls) -> Speed:
        """Every speed-up off."""
        return cls(indexed=False, workers=1, decimate=False, fast_csv=False)

    def processes(self, jobs: int) -> int:
        """How many processes draw ``jobs`` figures (1: this one)."""
        wanted = self.workers if self.workers is not None else min(2, os.cpu_count() or 1)
        if wanted <= 1 or jobs <= 1 or "fork" not in multiprocessing.get_all_start_methods() \
                or threading.active_count() > 1:
            return 1
        return min(wanted, jobs)


@contextmanager
def applied(speed: Speed) -> Iterator[None]:
    """The figure modules' switches set for the duration (forked workers inherit them)."""
    saved = plots.DECIMATE, csv_text.FAST
    plots.DECIMATE, csv_text.FAST = speed.decimate, speed.fast_csv
    try:
        yield
    finally:
        plots.DECIMATE, csv_text.FAST = saved


@dataclass(frozen=True)
class WrittenFigure:
    """A figure whose PNG and CSVs are written: what the page needs of it (the fields of
    :class:`~arm_bringup.studies.results.FigureEntry` that ``section_html`` reads; ``csvs``:
    the CSV file stems)."""

    key: str
    title: str
    caption: str
    size: tuple[int, int]
    csvs: tuple[str, ...]

    def files(self) -> list[str]:
        """The file names written."""
        return [f"{self.key}.png", *(f"{c}.csv" for c in self.csvs)]


#: What forked workers draw: (run, jobs, output folder), set by :func:`draw_figures` before
#: forking.
_WORK: tuple[RunData, list[FigureJob], Path] | None = None


def _draw_one(i: int) -> tuple[int, WrittenFigure | None]:
    """Draw job ``i`` of :data:`_WORK` and write its PNG and CSVs (atomically)."""
    assert _WORK is not None
    run, jobs, out = _WORK
    entry = jobs[i].draw(run, *jobs[i].args)
    if entry is None:
        return i, None
    write_bytes_atomic(out / f"{entry.key}.png", entry.png)
    for stem, text in entry.csvs.items():
        write_text_atomic(out / f"{stem}.csv", text)
    return i, WrittenFigure(entry.key, entry.title, entry.caption, entry.size,
                            tuple(entry.csvs))


def _warm() -> None:
    """Load what every figure needs (matplotlib, its font list and the font files) once,
    before forking: else each worker does it for its first figure (~0.3 s)."""
    from matplotlib.backends.backend_agg import RendererAgg
    from matplotlib.font_manager import FontProperties

    renderer = RendererAgg(10, 10, 72)
    for size in (7, 8, 9, 10):
        renderer.get_text_width_height_descent("0.5 λ ζ", FontProperties(size=size), False)


def draw_figures(run: RunData, jobs: list[FigureJob], out: Path, processes: int
                 ) -> list[WrittenFigure | None]:
    """Every job drawn and written, in the order of ``jobs``: here, or by ``processes``
    forked workers taking the heaviest first."""
    global _WORK
    _WORK = (run, jobs, out)
    try:
        if processes <= 1:
            return [_draw_one(i)[1] for i in range(len(jobs))]
        _warm()

        order = sorted(range(len(jobs)), key=lambda i: -jobs[i].weight)
        done: list[WrittenFigure | None] = [None] * len(jobs)
        with multiprocessing.get_context("fork").Pool(processes) as pool:
            for i, written in pool.imap_unordered(_draw_one, order, chunksize=1):
                done[i] = written
        return done
    finally:
        _WORK = None


def write_report(run_dir: Path, out_dir: Path | None = None, *, speed: Speed = Speed()
                 ) -> Path:
    """Write the report of the run recorded in ``run_dir`` (a bag directory as ``arm run``
    and ``arm process`` write it, or an .mcap file) into ``out_dir`` (default
    :func:`~arm_bringup.studies.results.report_dir`) and return the path of its ``index.html``.

    Every file is written atomically; PNG and CSV files of an earlier report in ``out_dir``
    that this one does not write are removed (only names of :data:`FIGURE_KEYS` and
    :data:`EXTRA_CSVS`; nothing else is touched). ``speed``: :class:`Speed`.

    Raises:
        arm_rostools.bags.BagError: not a bag, or a corrupt one.
        ReportError: not a run of the pipeline, a message breaking its contract, an output
            path that is not a directory.
    """
    run_dir = Path(run_dir)
    out = Path(out_dir) if out_dir is not None else report_dir(run_dir)
    if out.exists() and not out.is_dir():
        raise ReportError(f"{out}: the report's output is not a directory")
    run = read_run(run_dir, indexed=speed.indexed)
    with applied(speed):
        sections, jobs, absent = plan_sections(run)
        out.mkdir(parents=True, exist_ok=True)
        drawn = draw_figures(run, jobs, out, speed.processes(len(jobs)))
    by_key = {s.key: s for s in sections}
    written = {f"{SUMMARY}.csv"}
    for j, figure in zip(jobs, drawn):
        if figure is not None:
            by_key[j.section].figures.append(figure)
            written.update(figure.files())
    write_text_atomic(out / f"{SUMMARY}.csv", summary_csv(run))
    for stem in (*FIGURE_KEYS, *EXTRA_CSVS):
        for name in (f"{stem}.png", f"{stem}.csv"):
            if name not in written:
                (out / name).unlink(missing_ok=True)
    index = out / INDEX
    write_text_atomic(index, page_html(run, sections, absent))
    return index


class _Files(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.images: list[str] = []
        self.csvs: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img" and a.get("src"):
            self.images.append(a["src"])
        elif tag == "a" and (a.get("href") or "").endswith(".csv"):
            self.csvs.append(a["href"])


def report_files(index: Path) -> tuple[list[Path], list[Path]]:
    """The figures (PNGs) and the CSVs a report page ``index`` links, in page order, each
    once (a run's page or a sweep's)."""
    parser = _Files()
    parser.feed(Path(index).read_text(encoding="utf-8"))
    folder = Path(index).parent
    return ([folder / p for p in dict.fromkeys(parser.images)],
            [folder / p for p in dict.fromkeys(parser.csvs)])


__all__ = ["EXTRA_CSVS", "FIGURE_KEYS", "FigureJob", "Speed", "WrittenFigure", "applied",
           "build_sections", "draw_figures", "page_html", "plan_sections", "report_files",
           "summary_csv", "summary_rows", "timing_rows", "write_report"]
