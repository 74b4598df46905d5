"""The run report's TLAM figure: one level's k_max and impedance gains (thesis Fig. 45),
from the impedance stage's diagnostics."""

from __future__ import annotations

import numpy as np

from ..results import FigureEntry, columns_text, figure, rendered
from .plots import instant_style, readable
from .run_data import RunData


def tlam_rows(run: RunData) -> list[tuple[float, dict[str, str]]]:
    """The impedance stage's per-instant reports that carry TLAM values (a level above 0)."""
    return [(t, v) for t, v in run.impedance_reports if "tlam_k_max" in v]


def tlam_figure(run: RunData) -> FigureEntry:
    """Thesis Fig. 45 for one level: the co-contraction's k_max and the gains of tr K and
    tr R over a_min at each reported instant (the impedance stage's diagnostics)."""
    rows = tlam_rows(run)
    t = np.array([r[0] for r in rows])
    level = np.array([float(r[1].get("tlam_level", "nan")) for r in rows])
    kmax = np.array([float(r[1]["tlam_k_max"]) for r in rows])
    gk = np.array([float(r[1].get("tlam_mean_stiffness_gain", "nan")) for r in rows])
    gr = np.array([float(r[1].get("tlam_mean_damping_gain", "nan")) for r in rows])
    sat = [r[1].get("tlam_saturating_muscle", "") for r in rows]
    style = instant_style(t)
    fig = figure(9.0, 4.2)
    ax, ax2 = fig.subplots(1, 2)
    ax.plot(t, gk, marker="o", color="tab:blue", label="tr K / tr K(a_min)", **style)
    ax.plot(t, gr, marker="s", color="tab:red", label="tr R / tr R(a_min)", **style)
    ax.axhline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel("frozen instant t [s]")
    ax.set_ylabel("gain over the minimum activation [-]")
    ax.set_title(f"impedance gain at TLAM level {level[0]:g} k_max", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    ax2.plot(t, kmax, marker="o", color="k", **style)
    previous = None
    for ti, ki, s in zip(t, kmax, sat):  # the saturating muscle where it changes
        if s != previous:
            ax2.annotate(readable(s), (ti, ki), xytext=(2, 6), textcoords="offset points",
                         fontsize=7, ha="left", va="bottom")
        previous = s
    ax2.set_xlabel("frozen instant t [s]")
    ax2.set_ylabel("k_max [-]")
    ax2.set_title("largest TLAM factor k_max (label: the muscle that saturates)", fontsize=9)
    ax2.margins(y=0.25)
    ax2.grid(True, alpha=0.3)
    fig.suptitle("Torque-less activation modes (as thesis Fig. 45, one level)", fontsize=10)
    fig.subplots_adjust(left=0.08, right=0.985, bottom=0.12, top=0.86, wspace=0.25)
    png, size = rendered(fig)
    text = columns_text(["t [s]", "tlam_level [fraction of k_max]", "k_max [-]",
                     "saturating muscle", "tr K / tr K(a_min) [-]", "tr R / tr R(a_min) [-]"],
                    [t, level, kmax, sat, gk, gr])
    return FigureEntry(
        "tlam", "TLAM level",
        "The run's impedance was computed with the torque-less co-contraction a = a_min + "
        "f k_max V b (f = the TLAM level): left, the gains of the hand's tr K and tr R over "
        "those at the minimum activation a_min; right, k_max, the largest factor before the "
        "labelled muscle saturates. Values as the impedance stage's diagnostics report them "
        "at each frozen instant (4 significant digits).", png, size, {"tlam": text})

