"""What the run report's figures share: the plotted envelope of a long trace, the frozen
instants marked, how instant-wise values are drawn, a grid of one panel per joint.

Every time history is drawn with :func:`plotted`: a trace longer than :data:`PLOT_POINTS` is
drawn as its min/max envelope over :data:`PLOT_BUCKETS` buckets (about two per pixel column
of the widest panel), which looks the same as every sample at that width. The CSVs keep every
sample.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ..results import DPI, figure
from .run_data import RunData

#: Buckets of the min/max envelope a long trace is drawn as: about two per pixel column of
#: the widest panel (10 in at :data:`~arm_bringup.studies.results.DPI` 110: ~900 px of axes).
PLOT_BUCKETS = 2000
#: A trace of up to this many samples is drawn sample by sample (two per bucket).
PLOT_POINTS = 2 * PLOT_BUCKETS
#: Whether long traces are drawn as their envelope (False: every sample, up to
#: :data:`FULL_POINTS` per line, as before issue 22; bench/bench_report.py compares).
DECIMATE = True
#: The most samples a line draws with :data:`DECIMATE` off (then the envelope of 100,000
#: buckets).
FULL_POINTS = 200_000
#: Frozen instants at most this far apart [s] are joined by lines; sparser ones are markers
#: only. 99.9 % of the shipped sample's lever motion is below 2.2 Hz, so instants 50 ms apart
#: sample it about 9 times per cycle: the line between two of them is the trend. The default
#: schedule (every 5 s) is far sparser: a line would invent the values in between.
DENSE_INSTANTS_S = 0.05

assert PLOT_BUCKETS >= 10 * DPI  # two per pixel column of a 9-10 in figure's axes


def plotted(t: NDArray[np.float64], y: NDArray[np.float64]
            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """What a line plot draws of the trace ``y(t)`` (n,): every sample up to
    :data:`PLOT_POINTS`, else the minimum and the maximum of each of :data:`PLOT_BUCKETS`
    buckets of samples, each at its own sample time and in the order they occur (the trace's
    envelope: no peak is lost, a monotonic stretch stays monotonic)."""
    n = len(t)
    if not DECIMATE:
        return _plotted_full(t, y)
    if n <= PLOT_POINTS:
        return t, y
    k = math.ceil(n / PLOT_BUCKETS)
    nb = n // k
    blocks = y[:nb * k].reshape(nb, k)
    base = np.arange(nb) * k
    lo, hi = base + blocks.argmin(axis=1), base + blocks.argmax(axis=1)
    first, second = np.minimum(lo, hi), np.maximum(lo, hi)
    idx = np.column_stack([first, second]).ravel()
    idx = np.concatenate([idx, np.arange(nb * k, n)])
    return t[idx], y[idx]


def _plotted_full(t: NDArray[np.float64], y: NDArray[np.float64]
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The drawing before issue 22: every sample up to :data:`FULL_POINTS`, else the min and
    max of each bucket at the bucket's first time."""
    n = len(t)
    if n <= FULL_POINTS:
        return t, y
    k = math.ceil(2 * n / FULL_POINTS)
    nb = n // k
    blocks = y[:nb * k].reshape(nb, k)
    tt = np.repeat(t[:nb * k:k], 2)
    yy = np.column_stack([blocks.min(axis=1), blocks.max(axis=1)]).ravel()
    return np.concatenate([tt, t[nb * k:]]), np.concatenate([yy, y[nb * k:]])


#: Significant digits of every measured number the report prints (summary, legends).
DIGITS = 4


def sig(x: float, digits: int = DIGITS) -> str:
    """``x`` to ``digits`` significant digits, trailing zeros kept (``60.00``, ``0.4426``,
    ``1000``, ``1.235e+05``): every number the report prints has the same precision."""
    x = float(x)
    if not math.isfinite(x):
        return str(x)
    text = f"{x:#.{digits}g}"
    return text[:-1] if text.endswith(".") else text


def instant_style(t: NDArray[np.float64]) -> dict[str, str]:
    """How values at the frozen instants ``t`` [s] are joined: ``{"ls": "-"}`` when they are
    dense (median spacing at most :data:`DENSE_INSTANTS_S`: a run with ``every_samples``),
    else ``{"ls": "None"}``, markers only: each value holds at its instant, not between."""
    dense = len(t) > 1 and float(np.median(np.diff(t))) <= DENSE_INSTANTS_S
    return {"ls": "-" if dense else "None"}


def readable(name: str) -> str:
    """A name with its underscores as spaces (axis labels and titles)."""
    return name.replace("_", " ")


#: The frozen instants' colour on time histories: not the grid's grey, so an instant that
#: falls on a grid line (every 5 s against ticks every 10 s) stays visible.
INSTANT_COLOUR = "tab:orange"


def instant_marks(ax, run: RunData) -> None:
    """The impedance stage's frozen instants on ``ax``: a thin orange dashed line and a
    triangle at the top edge of the panel at each (told apart from the grey grid)."""
    if run.impedance is None or not len(run.impedance.t):
        return
    t = run.impedance.t
    ax.vlines(t, 0.0, 1.0, transform=ax.get_xaxis_transform(), colors=INSTANT_COLOUR,
              lw=0.7, linestyles=(0, (3, 3)), alpha=0.7, zorder=1)
    ax.plot(t, np.ones(len(t)), marker="v", color=INSTANT_COLOUR, ms=4, ls="None",
            clip_on=False, transform=ax.get_xaxis_transform(), zorder=3)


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
    # fixed margins: a layout engine measures every tick label first (0.4-0.7 s a figure)
    fig.subplots_adjust(left=0.075, right=0.985, bottom=0.06, top=0.935, hspace=0.32,
                        wspace=0.2)
    return fig
