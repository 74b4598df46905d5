"""Figures of the "maximum isometric joint moments" study (thesis 3.6.1, Figs. 28-33).

One PNG per motion: each direction's moment curve (its agonist group at a = 1) against the
thesis-convention angle, the passive-only moment, and a dashed line at the thesis' peak value
where the thesis gives one. Rendered with matplotlib's Agg canvas through the object-oriented
API (no pyplot, no global backend switch, no screen needed).
"""

from __future__ import annotations

import io
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from arm_dynamics import max_moments as mm
from arm_dynamics.max_moments import MotionResult, StudyResult

from arm_rostools.atomic import write_bytes_atomic, write_text_atomic

_COLOURS = ("tab:red", "tab:blue")


def _label(name: str) -> str:
    return name.replace("_", " ")


def motion_figure(result: MotionResult, preset: str, side: str) -> Figure:
    """The figure of one motion."""
    m = result.motion
    fig = Figure(figsize=(7.5, 4.8), dpi=130)
    FigureCanvasAgg(fig)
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


def write_png(fig: Figure, path: str | Path) -> Path:
    """Render ``fig`` to PNG and write it atomically."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    write_bytes_atomic(path, buf.getvalue())
    return Path(path)


def plot_study(study: StudyResult, out_dir: str | Path) -> list[Path]:
    """Write ``<motion>.png`` for every motion of ``study`` into ``out_dir``."""
    out = Path(out_dir)
    return [write_png(motion_figure(r, study.preset, study.side), out / f"{r.motion.key}.png")
            for r in study.motions]


def write_results(study: StudyResult, out_dir: str | Path
                  ) -> tuple[list[Path], list[mm.SummaryRow]]:
    """Write ``<motion>.csv`` for every motion and ``summary.csv`` into ``out_dir``.

    Each file is written atomically (temporary file + rename). Returns the paths written and
    the summary rows.
    """
    out = Path(out_dir)
    paths = []
    for r in study.motions:
        p = out / f"{r.motion.key}.csv"
        write_text_atomic(p, mm.motion_csv_text(r))
        paths.append(p)
    rows = mm.summary_rows(study)
    p = out / "summary.csv"
    write_text_atomic(p, mm.summary_csv_text(rows))
    paths.append(p)
    return paths, rows
