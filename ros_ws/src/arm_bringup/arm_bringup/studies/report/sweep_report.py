r"""``arm report SWEEP_DIR``: the comparison page of an ``arm process`` sweep (Figs. 45-46).

A sweep folder holds one bag per item and ``results.csv`` (:mod:`arm_bringup.sweep`). From
them, :func:`write_sweep_report` writes ``SWEEP_DIR/report/`` (``index.html``, PNG and CSV
files), in the style of the one-run report (:mod:`.page`):

- the results table (every item, its parameters, status or error, the key results);
- ``lever_runs``: the lever's stiffness k and damping r at the frozen instants of every run;
- ``body_types`` (when the presets vary and the mesomorph ``collective_pilot`` is among them):
  for each group of items that differ only in the preset, the difference of the time-mean
  k and r against the mesomorph's, :math:`\bar k_{pilot}/\bar k_{meso} - 1`, beside the
  thesis' (4.3.5: endomorph +10 % / +6 %, ectomorph −5 % / −3 %);
- ``tlam_levels`` (when the TLAM levels vary and 0 is among them): for each group that differs
  only in the level, the time-mean k and r against level 0, beside the thesis' +30 % and ×4
  (4.3.4).

The lever model is read from each item's bag (``/arm/impedance/lever``), not from the table,
so the page shows what the bags hold.
"""

from __future__ import annotations

import html
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arm_pipeline import topics as T
from arm_pipeline.codecs import impedance as codec
from arm_rostools.atomic import write_text_atomic
from arm_rostools.bags import BagReader

from ...run_stats import overdamped_note
from ..errors import ReportError
from ..results import (
    INDEX,
    SCRIPT,
    SWEEP_TABLE,
    FigureEntry,
    Section,
    absent_html,
    columns_text,
    figure,
    grid_table,
    page_start,
    read_rows,
    rendered,
    section_html,
    sweep_report_dir,
    write_figures,
)
from ..thesis import (
    MESOMORPH,
    THESIS_BODY_TYPE_DIFFERENCES,
    THESIS_TLAM_DAMPING_GAIN,
    THESIS_TLAM_STIFFNESS_GAIN,
)
from .bounce import bounce_column, bounce_rows
from .plots import instant_style

FIGURE_KEYS = ("lever_runs", "body_types", "tlam_levels", "bounce_runs")


@dataclass(frozen=True)
class SweepRun:
    """One item of the sweep: its row of ``results.csv`` and its lever model (n instants)."""

    row: dict[str, str]
    t: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray

    @property
    def name(self) -> str:
        return self.row["item"]

    @property
    def ok(self) -> bool:
        return self.row["status"] == "ok" and len(self.t) > 0


def _bag(folder: Path, row: dict[str, str]) -> Path:
    """The bag of an item's results row: as listed, or under the sweep folder (a moved
    sweep)."""
    bag = Path(row["bag"])
    return bag if bag.is_absolute() and bag.exists() else folder / row["item"]


def read_sweep(path: str | Path) -> list[SweepRun]:
    """The items of the sweep at ``path``, each with its lever model read from its bag.

    Raises:
        ReportError: no or a malformed ``results.csv``, a listed bag that is missing.
    """
    folder = Path(path)
    try:
        rows = read_rows(folder / SWEEP_TABLE)
    except OSError as exc:
        raise ReportError(f"{folder}: not a sweep folder ({SWEEP_TABLE}: {exc.strerror})") from None
    needed = {"item", "preset", "cockpit", "tlam_level", "status", "input", "bag"}
    if not rows or not needed <= set(rows[0]):
        raise ReportError(f"{folder / SWEEP_TABLE}: not the results table of arm process (needs "
                          f"the columns {', '.join(sorted(needed))})")
    out = []
    for row in rows:
        t = k = r = np.zeros(0)
        if row["status"] == "ok":
            bag = _bag(folder, row)
            if not (bag / "metadata.yaml").exists():
                raise ReportError(f"{folder}: the bag of item {row['item']} is missing ({bag})")
            reader = BagReader(bag)
            levers = ([codec.decode_lever(m.data)
                       for m in reader.messages([T.IMPEDANCE_LEVER], ordered=False)]
                      if any(x.name == T.IMPEDANCE_LEVER for x in reader.topics) else [])
            levers.sort(key=lambda v: v.stamp_ns)
            t = np.array([v.stamp_ns * 1e-9 for v in levers])
            k = np.array([v.stiffness for v in levers])
            r = np.array([v.damping for v in levers])
        out.append(SweepRun(row, t, k, r))
    return out


def _groups(runs: list[SweepRun], vary: str) -> dict[tuple, dict[str, SweepRun]]:
    """Items grouped by every parameter but ``vary`` (input, preset, cockpit, tlam_level)."""
    keys = [c for c in ("input", "preset", "cockpit", "tlam_level") if c != vary]
    groups: dict[tuple, dict[str, SweepRun]] = defaultdict(dict)
    for run in runs:
        if run.ok:
            groups[tuple(run.row[c] for c in keys)][run.row[vary]] = run
    return dict(groups)


def _lever_runs_figure(runs: list[SweepRun]) -> FigureEntry:
    fig = figure(10.0, 4.2, layout="constrained")
    ax_k, ax_r = fig.subplots(1, 2)
    ok = [r for r in runs if r.ok]
    for run in ok:
        # the run report's rule: values at the frozen instants are markers, not a curve
        kw = {"marker": "o", "ms": 3, "lw": 1.2, "label": run.name, **instant_style(run.t)}
        ax_k.plot(run.t, run.stiffness, **kw)
        ax_r.plot(run.t, run.damping, **kw)
    ax_k.set(xlabel="frozen instant t [s]", ylabel="lever stiffness k [N m/rad]")
    ax_r.set(xlabel="frozen instant t [s]", ylabel="lever damping r [N m s/rad]")
    for ax in (ax_k, ax_r):
        ax.grid(alpha=0.3)
    if len(ok) <= 12:
        ax_r.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    png, size = rendered(fig)
    columns = [[], [], [], []]
    for run in ok:
        for i in range(len(run.t)):
            for col, v in zip(columns, (run.name, run.t[i], run.stiffness[i], run.damping[i])):
                col.append(v)
    return FigureEntry("lever_runs", "The lever's stiffness and damping of every run",
                       "At the frozen instants of each run (from its bag).", png, size,
                       {"lever_runs": columns_text(["item", "t [s]", "k_lever [N m/rad]",
                                                "r_lever [N m s/rad]"], columns)})


def _body_types(runs: list[SweepRun]) -> tuple[FigureEntry, list[list[str]]] | None:
    rows = []
    for by_preset in _groups(runs, "preset").values():
        meso = by_preset.get(MESOMORPH)
        if meso is None or len(by_preset) < 2:
            continue
        for preset, run in by_preset.items():
            if preset == MESOMORPH:
                continue
            dk = run.stiffness.mean() / meso.stiffness.mean() - 1.0
            dr = run.damping.mean() / meso.damping.mean() - 1.0
            thesis = THESIS_BODY_TYPE_DIFFERENCES.get(preset)
            rows.append([run.name, preset, f"{100 * dk:+.1f} %", f"{100 * dr:+.1f} %",
                         f"{100 * thesis[0]:+.0f} % / {100 * thesis[1]:+.0f} %"
                         if thesis else "-", dk, dr, preset])
    if not rows:
        return None
    fig = figure(7.5, 3.8, layout="constrained")
    ax = fig.subplots()
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [100 * r[5] for r in rows], 0.4, label="ours: mean k_lever")
    ax.bar(x + 0.2, [100 * r[6] for r in rows], 0.4, label="ours: mean r_lever")
    for i, r in enumerate(rows):
        thesis = THESIS_BODY_TYPE_DIFFERENCES.get(r[7])
        if thesis:
            ax.plot([i - 0.4, i], [100 * thesis[0]] * 2, "k--", lw=1.5)
            ax.plot([i, i + 0.4], [100 * thesis[1]] * 2, "k:", lw=1.5)
    ax.plot([], [], "k--", label="thesis: stiffness")
    ax.plot([], [], "k:", label="thesis: damping")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xticks(x, [r[0] for r in rows], fontsize=7, rotation=15)
    ax.set_ylabel("difference against the mesomorph [%]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, axis="y")
    png, size = rendered(fig)
    csv_cols = [[r[0] for r in rows], [r[1] for r in rows], [r[5] for r in rows],
                [r[6] for r in rows]]
    entry = FigureEntry("body_types", "Body types against the mesomorph (Fig. 46)",
                        "Time-mean lever stiffness and damping of each pilot over the "
                        "mesomorph's (collective_pilot) on the same log, cockpit and TLAM "
                        "level, beside the thesis' 4.3.5 figures (dashed, dotted).", png, size,
                        {"body_types": columns_text(["item", "preset", "d_k_lever [-]",
                                                 "d_r_lever [-]"], csv_cols)})
    return entry, [r[:5] for r in rows]


def _tlam_levels(runs: list[SweepRun]) -> tuple[FigureEntry, list[list[str]]] | None:
    curves = []
    for key, by_level in _groups(runs, "tlam_level").items():
        levels = sorted(by_level, key=float)
        if len(levels) < 2 or float(levels[0]) != 0.0:
            continue
        base = by_level[levels[0]]
        gk = [by_level[v].stiffness.mean() / base.stiffness.mean() for v in levels]
        gr = [by_level[v].damping.mean() / base.damping.mean() for v in levels]
        curves.append((key, [float(v) for v in levels], gk, gr,
                       [by_level[v].name for v in levels]))
    if not curves:
        return None
    fig = figure(10.0, 3.8, layout="constrained")
    ax_k, ax_r = fig.subplots(1, 2)
    rows, cols = [], [[], [], [], []]
    for key, levels, gk, gr, names in curves:
        label = f"{Path(key[0]).stem}, {key[1]}"
        ax_k.plot(levels, gk, "o-", label=label)
        ax_r.plot(levels, gr, "o-", label=label)
        for v, a, b, n in zip(levels, gk, gr, names):
            rows.append([n, f"{v:g}", f"x{a:.3f}", f"x{b:.2f}"])
            for col, x in zip(cols, (n, v, a, b)):
                col.append(x)
    ax_k.axhline(THESIS_TLAM_STIFFNESS_GAIN, color="k", ls="--", lw=1, label="thesis: +30 %")
    ax_r.axhline(THESIS_TLAM_DAMPING_GAIN, color="k", ls=":", lw=1, label="thesis: x4")
    ax_k.set(xlabel="TLAM level [fraction of k_max]", ylabel="mean k_lever / level 0")
    ax_r.set(xlabel="TLAM level [fraction of k_max]", ylabel="mean r_lever / level 0")
    for ax in (ax_k, ax_r):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    png, size = rendered(fig)
    entry = FigureEntry("tlam_levels", "Co-contraction along the torque-less mode (Fig. 45)",
                        "Time-mean lever stiffness and damping at each TLAM level over level "
                        "0 (the minimal activation), per log and preset, beside the thesis' "
                        "4.3.4 figures.", png, size,
                        {"tlam_levels": columns_text(["item", "tlam_level [-]",
                                                  "k_gain [-]", "r_gain [-]"], cols)})
    return entry, rows


def _median(values: list[float]) -> float:
    finite = [v for v in values if np.isfinite(v)]
    return float(np.median(finite)) if finite else float("nan")


def _bounce_runs(folder: Path, runs: list[SweepRun]
                 ) -> tuple[FigureEntry, list[list[str]]] | None:
    """The items' ``arm study bounce`` results (``<bag>/bounce/bounce.csv``) side by side:
    the critical gearing over the instants, and a table of medians."""
    found = []
    for run in runs:
        if run.ok:
            rows = bounce_rows(_bag(folder, run.row))
            if rows:
                found.append((run, rows))
    if not found:
        return None

    def col(rows, key):
        return bounce_column(rows, key, folder)

    fig = figure(12.0, 4.2, layout="constrained")
    ax = fig.subplots(1, 1)
    table, cols = [], [[], [], [], [], [], []]
    nominal = float(found[0][1][0].get("nominal_gearing") or "nan")
    for k, (run, rows) in enumerate(found):
        t, g = col(rows, "t_s"), col(rows, "critical_gearing")
        mayo = col(rows, "mayo_critical_gearing")
        style = instant_style(t)
        ax.semilogy(t, g, marker="o", color=f"C{k % 10}", ms=3, label=run.name, **style)
        ax.semilogy(t, mayo, marker="x", color=f"C{k % 10}", ms=3, lw=0.8,
                    **({"ls": "--"} if style["ls"] == "-" else style))
        stats = (_median(list(col(rows, "static_gain_deg_per_g"))), _median(list(g)),
                 float(np.nanmin(g)) if np.isfinite(g).any() else float("nan"),
                 _median(list(col(rows, "bounce_damping_ratio"))), _median(list(mayo)))
        table.append([run.name, f"{stats[0]:.2f}", f"{stats[1]:.3g} ({stats[2]:.3g})",
                      f"{stats[3]:.3f}", f"{stats[4]:.3g}"])
        for c, v in zip(cols, (run.name, *stats)):
            c.append(v)
    ax.axhline(nominal, color="k", lw=0.8, label=f"nominal gearing {nominal:g}")
    ax.set(xlabel="frozen instant t [s]", ylabel="critical gearing [rad/rad]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    png, size = rendered(fig)
    entry = FigureEntry(
        "bounce_runs", "Collective bounce",
        f"The critical collective gearing at each frozen instant of every item that arm study "
        f"bounce analysed ({found[0][1][0].get('rotorcraft', '')}); solid the identified arm, "
        "dashed Mayo's mesomorph dynamics at its static gain.", png, size,
        {"bounce_runs": columns_text(["item", "static gain [deg/g]", "critical gearing median",
                                  "critical gearing lowest", "bounce damping ratio at nominal",
                                  "Mayo critical gearing median"], cols)})
    return entry, table


def _results_table(runs: list[SweepRun]) -> str:
    header = ["item", "preset", "cockpit", "TLAM level", "status", "k_lever [N m/rad]",
              "r_lever [N m s/rad]", "f_n [Hz]", "zeta", "error"]

    def num(row: dict[str, str], key: str, fmt: str) -> str:
        value = row.get(key, "")
        return format(float(value), fmt) if value else ""

    rows = [[r.name, r.row["preset"], r.row["cockpit"], r.row["tlam_level"], r.row["status"],
             num(r.row, "k_lever [N m/rad]", ".3f"), num(r.row, "r_lever [N m s/rad]", ".4f"),
             num(r.row, "natural_frequency [Hz]", ".3f") + (
                 overdamped_note(float(r.row["damping_ratio"])) if r.row.get("damping_ratio")
                 else ""), num(r.row, "damping_ratio", ".3f"),
             r.row.get("error", "")] for r in runs]
    return grid_table(header, rows, f"The {len(runs)} runs of the sweep ({SWEEP_TABLE})")


def write_sweep_report(sweep_dir: str | Path, out_dir: str | Path | None = None) -> Path:
    """Write the comparison page of the sweep at ``sweep_dir`` into ``out_dir`` (default
    ``sweep_dir/report``); returns its ``index.html``.

    Raises:
        ReportError: not a sweep folder, a bag missing.
    """
    folder = Path(sweep_dir)
    out = Path(out_dir) if out_dir is not None else sweep_report_dir(folder)
    runs = read_sweep(folder)
    sections = [Section("runs", "Runs", tables=[_results_table(runs)])]
    absent = []
    if any(r.ok for r in runs):
        sections[0].figures.append(_lever_runs_figure(runs))
    for key, title, build, why in (
            ("body_types", "Body types (Fig. 46)", _body_types,
             f"needs items that differ only in the preset, {MESOMORPH} among them"),
            ("tlam_levels", "TLAM levels (Figs. 44-45)", _tlam_levels,
             "needs items that differ only in the TLAM level, 0 among them")):
        built = build(runs)
        if built is None:
            absent.append((title, why))
            continue
        entry, rows = built
        header = (["item", "preset", "d k_lever", "d r_lever", "thesis dK / dR"]
                  if key == "body_types" else ["item", "TLAM level", "k gain", "r gain"])
        sections.append(Section(key, title, figures=[entry],
                                tables=[grid_table(header, rows, title)]))
    built = _bounce_runs(folder, runs)
    if built is None:
        absent.append(("Collective bounce", "no item has arm study bounce results (arm study "
                                            f"bounce {folder} -o DIR writes them)"))
    else:
        entry, rows = built
        title = "Collective bounce"
        sections.append(Section("bounce_runs", title, figures=[entry], tables=[grid_table(
            ["item", "static gain [deg/g]", "critical gearing, median (lowest)",
             "bounce ζ at nominal", "Mayo's dynamics: critical gearing"], rows, title)]))
    for stem in FIGURE_KEYS:
        for suffix in (".png", ".csv"):
            (out / f"{stem}{suffix}").unlink(missing_ok=True)
    write_figures(out, sections)
    index = out / INDEX
    write_text_atomic(index, _page(folder, sections, absent))
    return index


def _page(folder: Path, sections: list[Section], absent: list[tuple[str, str]]) -> str:
    parts = page_start(f"Sweep report: {folder.name}")
    parts += ["<p>The runs of one <code>arm process</code> sweep compared; each run's own "
              "report: <code>arm report " + html.escape(str(folder)) + "/ITEM</code>.</p>"]
    parts += [section_html(s) for s in sections]
    parts.append(absent_html(absent))
    parts.append(f"{SCRIPT}</body></html>\n")
    return "\n".join(parts)


__all__ = ["SweepRun", "read_sweep", "write_sweep_report"]
