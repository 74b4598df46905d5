"""The files and printed table of the "maximum isometric joint moments" study (thesis 3.6.1,
Figs. 28-33): one CSV and one PNG per motion, ``summary.csv``, and the peak table beside the
thesis'. The numbers are :func:`arm_dynamics.max_moments.run_study`'s.

Each PNG shows each direction's moment curve (its agonist group at a = 1) against the
thesis-convention angle, the passive-only moment, and a dashed line at the thesis' peak value
where the thesis gives one.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from arm_dynamics.max_moments import Motion, MotionResult, StudyResult, SummaryRow, summary_rows
from arm_rostools.atomic import write_text_atomic

from ..results import figure, number, read_columns, rows_text, write_png

_COLOURS = ("tab:red", "tab:blue")


def _label(name: str) -> str:
    """A name with its underscores as spaces."""
    return name.replace("_", " ")


def motion_figure(result: MotionResult, preset: str, side: str):
    """The figure of one motion."""
    m = result.motion
    fig = figure(7.5, 4.8, dpi=130)
    ax = fig.add_subplot(1, 1, 1)
    for d, colour in zip(m.directions, _COLOURS):
        ax.plot(result.angle_deg, result.moments[d.name], color=colour, lw=2.0,
                label=f"{_label(d.name)} moment, {d.group or _label(d.name)} at a = 1")
        if d.thesis_peak is not None:
            ax.axhline(d.thesis_peak, color=colour, ls="--", lw=1.0)
            ax.annotate(f"thesis peak {_label(d.name)} {d.thesis_peak:g} N m",
                        xy=(0.01, d.thesis_peak), xycoords=("axes fraction", "data"),
                        xytext=(0, 3), textcoords="offset points", color=colour, fontsize=8,
                        va="bottom")
    first = m.directions[0]
    ax.plot(result.angle_deg, result.passive, color="0.4", ls=":", lw=1.2,
            label=f"passive only, all a = 0 (positive = {_label(first.name)})")
    ax.axhline(0.0, color="0.7", lw=0.6)
    ax.set_xlabel(m.angle_label)
    ax.set_ylabel("joint moment [N m]")
    if all(d.thesis_peak is None for d in m.directions):
        ax.text(0.99, 0.02, f"thesis: curves only ({m.figure}), no peak value stated",
                transform=ax.transAxes, ha="right", va="bottom", fontsize=8, color="0.3")
    ax.set_title(f"{m.title} (thesis {m.section}, {m.figure})\n"
                 f"preset {preset}, {side} arm; swept at 7 deg/s, others a = 0, no gravity",
                 fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
    fig.tight_layout()
    return fig


def plot_study(study: StudyResult, out_dir: str | Path) -> list[Path]:
    """Write ``<motion>.png`` for every motion of ``study`` into ``out_dir``."""
    out = Path(out_dir)
    return [write_png(motion_figure(r, study.preset, study.side), out / f"{r.motion.key}.png")
            for r in study.motions]


def write_results(study: StudyResult, out_dir: str | Path
                  ) -> tuple[list[Path], list[SummaryRow]]:
    """Write ``<motion>.csv`` for every motion and ``summary.csv`` into ``out_dir``.

    Each file is written atomically (temporary file + rename). Returns the paths written and
    the summary rows.
    """
    out = Path(out_dir)
    paths = []
    for r in study.motions:
        p = out / f"{r.motion.key}.csv"
        write_text_atomic(p, motion_csv_text(r))
        paths.append(p)
    rows = summary_rows(study)
    p = out / "summary.csv"
    write_text_atomic(p, summary_csv_text(rows))
    paths.append(p)
    return paths, rows


def csv_columns(m: Motion) -> list[str]:
    """Column names of a motion's CSV file."""
    first = m.directions[0].name
    return ([f"{m.angle_name}_deg", f"{m.joint}_rad"]
            + [f"{d.name}_moment_Nm" for d in m.directions]
            + [f"passive_{first}_moment_Nm"])


def motion_csv_text(r: MotionResult) -> str:
    """CSV text of one motion: thesis angle [deg], joint coordinate [rad], each direction's
    moment [N m], passive moment [N m] (positive in the first direction)."""
    cols = [r.angle_deg, r.q] + [r.moments[d.name] for d in r.motion.directions] + [r.passive]
    return rows_text(csv_columns(r.motion), ([number(v) for v in row] for row in zip(*cols)))


def summary_csv_text(rows: Sequence[SummaryRow]) -> str:
    """``summary.csv``: per motion and direction our peak moment [N m], the thesis angle at
    the peak [deg], the thesis' peak [N m] (empty where it gives a curve only) and its note."""
    return rows_text(["motion", "direction", "peak_Nm", "angle_at_peak_deg", "thesis_peak_Nm",
                      "thesis_note"],
                     ([row.motion, row.direction, number(row.peak_Nm),
                       number(row.angle_at_peak_deg),
                       "" if row.thesis_peak_Nm is None else number(row.thesis_peak_Nm),
                       row.thesis_note] for row in rows))


def read_motion_csv(path: str | Path) -> dict[str, NDArray[np.float64]]:
    """Read a motion CSV back: column name -> values."""
    return read_columns(path)


def format_summary(rows: Sequence[SummaryRow]) -> str:
    """The peak table as aligned text, our peaks next to the thesis' ones."""
    head = (f"{'motion':<20} {'direction':<17} {'peak [N m]':>10} {'at [deg]':>9} "
            f"{'thesis [N m]':>12} {'ratio':>6}")
    lines = [head, "-" * len(head)]
    for r in rows:
        if r.thesis_peak_Nm is None:
            thesis, ratio = "-", ""
        else:
            thesis, ratio = f"{r.thesis_peak_Nm:.0f}", f"{r.peak_Nm / r.thesis_peak_Nm:.2f}"
        lines.append(f"{r.motion:<20} {r.direction:<17} {r.peak_Nm:>10.1f} "
                     f"{r.angle_at_peak_deg:>9.0f} {thesis:>12} {ratio:>6}")
    return "\n".join(lines)

