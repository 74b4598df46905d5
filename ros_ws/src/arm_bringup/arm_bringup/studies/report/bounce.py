"""The run report's collective-bounce figure, from the run's ``arm study bounce`` rows
(``<bag>/bounce/bounce.csv``), and the reader of those rows (the sweep page's too)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import ReportError
from ..results import FigureEntry, bounce_csv, columns_text, figure, rendered, study_rows
from .plots import instant_style
from .run_data import RunData


def bounce_rows(bag: Path) -> list[dict[str, str]]:
    """The rows of ``arm study bounce`` for the run at ``bag`` (``<bag>/bounce/bounce.csv``),
    or none (also what the sweep page reads).

    Raises:
        ReportError: the file exists but cannot be read as CSV.
    """
    return study_rows(bounce_csv(bag), "the bounce study's results",
                      "the bounce study's results lack", "arm study bounce")


def bounce_column(rows: list[dict[str, str]], key: str, where: Path) -> NDArray[np.float64]:
    """One numeric column of :func:`bounce_rows` (an empty cell: nan: no crossing found).

    Raises:
        ReportError: the column is missing or a cell is not a number (naming ``where``).
    """
    try:
        return np.array([float(r[key]) if r[key] else math.nan for r in rows])
    except (KeyError, ValueError) as exc:
        raise ReportError(f"{where}: the bounce study's results lack a column or a number "
                          f"({exc}): run arm study bounce again") from None


def bounce_figure(run: RunData, rows: list[dict[str, str]]) -> FigureEntry:
    """The collective-bounce study of this run: the critical gearing over the frozen instants
    (the identified arm, and Mayo's dynamics at its static gain) and the bounce mode's damping
    at the nominal gearing."""
    t = bounce_column(rows, "t_s", run.path)
    cols = {k: bounce_column(rows, k, run.path) for k in (
        "critical_gearing", "mayo_critical_gearing", "bounce_damping_ratio",
        "mayo_bounce_damping_ratio", "crossing_frequency_hz", "static_gain_deg_per_g",
        "critical_loop_gain_rad_per_mps2", "mayo_critical_loop_gain_rad_per_mps2")}
    nominal = float(bounce_column(rows[:1], "nominal_gearing", run.path)[0])
    if "rotorcraft" not in rows[0]:
        raise ReportError(f"{run.path}: the bounce study's results lack a column or a number "
                          "('rotorcraft'): run arm study bounce again")
    craft = rows[0]["rotorcraft"]
    # a table written before the loop elements existed had none of them
    elements = rows[0].get("loop_elements") or "quasi-steady inflow; none"
    style = instant_style(t)
    fig = figure(9.0, 4.2)
    ax, ax2 = fig.subplots(1, 2)
    # the gain-free comparison: the static feedthrough at which each shape goes critical at
    # the nominal gearing, G_crit |H(0)| / G_nom [deg/g], beside the arm's own static gain
    per_g = math.degrees(1.0) * 9.80665 / nominal
    ax.semilogy(t, cols["critical_loop_gain_rad_per_mps2"] * per_g, marker="o",
                color="tab:blue", label="identified arm: critical", **style)
    ax.semilogy(t, cols["mayo_critical_loop_gain_rad_per_mps2"] * per_g, marker="s",
                color="k", label="Mayo's shape: critical", **style)
    ax.semilogy(t, np.abs(cols["static_gain_deg_per_g"]), marker="^", color="tab:red",
                label="identified arm: its own |static gain|", **style)
    ax.set_xlabel("frozen instant t [s]")
    ax.set_ylabel(f"static feedthrough [deg/g]\ncritical at G = {nominal:g}")
    ax.set_title(f"loss of stability, {craft}\nloop elements: {elements}", fontsize=8)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    ax2.plot(t, cols["bounce_damping_ratio"], marker="o", color="tab:blue",
             label="identified arm", **style)
    ax2.plot(t, cols["mayo_bounce_damping_ratio"], marker="s", color="k",
             label="Mayo's dynamics", **style)
    ax2.axhline(0.0, color="0.6", lw=0.8)
    ax2.set_xlabel("frozen instant t [s]")
    ax2.set_ylabel("bounce damping ratio [-]")
    ax2.set_title(f"bounce mode at the nominal gearing {nominal:g}", fontsize=9)
    ax2.legend(fontsize=8)
    ax2.grid(True, alpha=0.3)
    fig.suptitle("Collective bounce (arm study bounce)", fontsize=10)
    fig.tight_layout()
    png, size = rendered(fig)
    text = columns_text(["t [s]", "static gain [deg/g]", "critical gearing [rad/rad]",
                     "crossing frequency [Hz]", "bounce damping ratio [-]",
                     "Mayo critical gearing [rad/rad]", "Mayo bounce damping ratio [-]"],
                    [t, cols["static_gain_deg_per_g"], cols["critical_gearing"],
                     cols["crossing_frequency_hz"], cols["bounce_damping_ratio"],
                     cols["mayo_critical_gearing"], cols["mayo_bounce_damping_ratio"]])
    return FigureEntry(
        "bounce", "Collective bounce",
        "The arm's biodynamic feedthrough at each frozen instant (cockpit vertical acceleration "
        "to lever rotation, b/(m s^2 + r s + k)) closed with the hover rotorcraft through the "
        "collective gearing. Left: the static feedthrough at which each pilot's shape would go "
        "critical at the nominal gearing, G_crit |H(0)| / G_nom, a comparison that does not "
        "depend on a pilot's gain, beside the arm's own static gain: the loop is stable while "
        "that stays below its critical value. Right: the bounce mode's damping at the nominal "
        "gearing (dashed: Mayo's shape closed at the arm's gain, as data). Loop elements: "
        f"{elements}. From <bag>/bounce/bounce.csv (arm study bounce).",
        png, size, {"bounce": text})

