"""What the run report's figures share: the plotted envelope of a long trace, the frozen
instants marked, a grid of one panel per joint.

Every time history is drawn with :func:`plotted` (every sample up to :data:`PLOT_POINTS` per
line, the min/max envelope of a longer trace); the CSVs keep every sample.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ..results import figure
from .run_data import RunData

#: The most points one line of a time-history plot draws: a longer trace is drawn as the
#: minimum and maximum of each bucket of samples (its envelope, no aliasing); below that every
#: sample is drawn (Agg's path simplification keeps that fast: ~0.1 s per 60,001 points).
PLOT_POINTS = 200_000


def plotted(t: NDArray[np.float64], y: NDArray[np.float64]
            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """What a line plot draws of the trace ``y(t)`` (n,): every sample up to
    :data:`PLOT_POINTS`, else the min and max of each bucket of k samples at the bucket's
    first time (the trace's envelope)."""
    n = len(t)
    if n <= PLOT_POINTS:
        return t, y
    k = math.ceil(2 * n / PLOT_POINTS)
    nb = n // k
    blocks = y[:nb * k].reshape(nb, k)
    tt = np.repeat(t[:nb * k:k], 2)
    yy = np.column_stack([blocks.min(axis=1), blocks.max(axis=1)]).ravel()
    return np.concatenate([tt, t[nb * k:]]), np.concatenate([yy, y[nb * k:]])


def readable(name: str) -> str:
    """A name with its underscores as spaces (axis labels and titles)."""
    return name.replace("_", " ")


def instant_marks(ax, run: RunData) -> None:
    """The impedance stage's frozen instants as dotted vertical lines on ``ax``."""
    if run.impedance is not None:
        for t in run.impedance.t:
            ax.axvline(t, color="0.75", lw=0.6, ls=":", zorder=0)


def series_grid(t: NDArray[np.float64], names: Sequence[str], values: NDArray[np.float64],
                unit: str, title: str, run: RunData, colour: str,
                extra: NDArray[np.float64] | None = None, extra_label: str = ""):
    """One panel per joint (up to 7, in a 4 x 2 grid) of ``values`` (n, m) over ``t`` (n,) [s]
    in ``unit``, the frozen instants marked; ``extra`` (n, m), dashed red where above 1e-3
    (the reserves beside the torques)."""
    fig = figure(10.0, 8.6)
    axes = fig.subplots(4, 2, sharex=True).ravel()
    n = len(names[:7])
    for j, name in enumerate(names[:7]):
        ax = axes[j]
        ax.plot(*plotted(t, values[:, j]), color=colour, lw=1.0)
        if extra is not None and np.any(np.abs(extra[:, j]) > 1e-3):
            ax.plot(*plotted(t, extra[:, j]), color="tab:red", lw=0.9, ls="--", label=extra_label)
            ax.legend(fontsize=7, loc="best")
        instant_marks(ax, run)
        ax.set_title(readable(name), fontsize=9)
        ax.set_ylabel(unit, fontsize=8)
        ax.tick_params(labelsize=8)
        ax.grid(True, alpha=0.3)
        ax.yaxis.get_major_formatter().set_useOffset(False)
    for ax in axes[n:]:
        ax.axis("off")
    for ax in axes[max(0, n - 2):n]:  # the lowest panel of each column
        ax.set_xlabel("sample time t [s]", fontsize=8)
        ax.xaxis.set_tick_params(labelbottom=True)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
