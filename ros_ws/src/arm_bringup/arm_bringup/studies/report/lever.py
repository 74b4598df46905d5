"""The run report's input figure: the collective lever trace (thesis Fig. 38)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from arm_pipeline import topics as T

from ..results import FigureEntry, figure, rendered
from .csv_text import columns_csv
from .plots import plotted
from .run_data import RunData

#: Lever convention of the logs (thesis 4.3.1): 50 % reference = 17.5 deg, travel 35 deg.
REFERENCE_DEG, TRAVEL_DEG = 17.5, 35.0


def percent(angle_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """Lever position [% of travel about the 50 % reference] of lever angles above horizontal
    [rad]: (deg - 17.5) / 35 x 100."""
    return (np.degrees(angle_rad) - REFERENCE_DEG) / TRAVEL_DEG * 100.0


def lever_figure(run: RunData) -> FigureEntry:
    """Thesis Fig. 38 (upper panel): the lever position [% of travel around the 50 %
    reference] with its angle above horizontal [deg] on the right axis, and the lever rate."""
    lv = run.lever
    assert lv is not None
    moving = run.airframe is not None
    fig = figure(9.0, 7.2 if moving else 5.6)
    axes = fig.subplots(3 if moving else 2, 1, sharex=True,
                        gridspec_kw={"height_ratios": (1.6, 1.0, 1.0)[:3 if moving else 2]})
    ax, ax2 = axes[0], axes[1]
    ax.plot(*plotted(lv.t, percent(lv.angle)), color="tab:blue", lw=1.0)
    ax.set_ylabel("lever position [% of travel]")
    sec = ax.secondary_yaxis("right", functions=(
        lambda p: REFERENCE_DEG + p / 100.0 * TRAVEL_DEG,
        lambda d: (d - REFERENCE_DEG) / TRAVEL_DEG * 100.0))
    sec.set_ylabel("lever angle above horizontal [deg]")
    if run.impedance is not None:
        ti = run.impedance.t
        ax.plot(ti, percent(np.interp(ti, lv.t, lv.angle)), marker="o", ls="None",
                color="k", ms=4, label="frozen instants (impedance)")
        ax.legend(fontsize=8, loc="best")
    ax.set_title("Collective lever (as thesis Fig. 38): position about the 50 % reference "
                 f"({REFERENCE_DEG:g} deg), total travel {TRAVEL_DEG:g} deg", fontsize=10)
    ax2.plot(*plotted(lv.t, np.degrees(lv.rate)), color="tab:green", lw=0.9)
    ax2.set_ylabel("lever rate [deg/s]")
    if moving:
        ta, az = run.airframe
        axes[2].plot(*plotted(ta, az), color="tab:purple", lw=0.9)
        axes[2].set_ylabel("airframe a_z [m/s²]")
    axes[-1].set_xlabel("sample time t [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    fig.subplots_adjust(left=0.085, right=0.91, bottom=0.09, top=0.93, hspace=0.08)
    png, size = rendered(fig)
    names = ["t [s]", "angle [rad]", "angle [deg]", "position [% of travel]", "rate [rad/s]",
             "acceleration [rad/s^2]"]
    columns = [lv.t, lv.angle, np.degrees(lv.angle), percent(lv.angle), lv.rate,
               lv.acceleration]
    if moving and np.array_equal(run.airframe[0], lv.t):  # one message per lever sample
        names.append("airframe acceleration [m/s^2]")
        columns.append(run.airframe[1])
    text = columns_csv(names, columns)
    return FigureEntry(
        "lever", "Lever trace",
        f"Collective lever of the run ({T.COLLECTIVE}), every sample in the CSV: position in "
        "percent of the lever travel about the 50 % reference (left axis; angle above "
        "horizontal in degrees on the right axis) and its rate [deg/s]. Black dots: the "
        "impedance stage's frozen instants. "
        + ("Lower panel: the airframe's vertical acceleration (/airframe/acceleration), the "
           "base acceleration of the dynamics and impedance stages (the thesis' lower panel is "
           "its displacement)." if moving else
           "The log had no airframe motion: the cockpit stood still."), png, size,
        {"lever": text})
