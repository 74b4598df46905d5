"""The run report's parts that need no bag (issue 22 item 7): the fast CSV text is the
``csv`` module's byte for byte, the plotted envelope keeps every extreme, frozen instants are
markers unless dense, and every printed number has the same precision."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arm_bringup.studies.report import csv_text, plots
from arm_bringup.studies.report.csv_text import columns_csv
from arm_bringup.studies.report.plots import PLOT_BUCKETS, instant_style, plotted, sig
from arm_bringup.studies.results import columns_text, read_columns_text


# ------------------------------------------------------------------------------ CSV text
def _awkward(n: int, seed: int) -> list[np.ndarray]:
    """Columns of every kind of float repr: exponents both ways, nan, inf, -0.0, the
    smallest subnormal, the largest float, integers, values of 1 to 17 digits."""
    rng = np.random.default_rng(seed)
    cols = [np.arange(n) * 1e-3, rng.normal(size=n) * 10.0 ** rng.uniform(-30, 30, n),
            rng.integers(-10**6, 10**6, n).astype(float), np.round(rng.normal(size=n), 3),
            rng.uniform(size=n).astype(np.float32)]
    special = [math.nan, math.inf, -math.inf, -0.0, 0.0, 5e-324, 1.7976931348623157e308,
               1e16, 1e-5, 1e-4, 123456789012345678.0, 0.1, 1 / 3]
    k = min(n, len(special))
    cols[1][:k] = special[:k]
    return cols


@pytest.mark.parametrize("n", [1, 2, 997])
def test_the_fast_csv_text_is_the_csv_modules_byte_for_byte(n):
    cols = _awkward(n, n)
    header = ["t [s]", "K[x,y] [N/m]", "a \"quoted\" name", "plain", "float32 [-]"]
    fast = columns_csv(header, cols)
    assert fast == columns_text(header, cols)
    back = read_columns_text(fast)
    for name, c in zip(header, cols):  # and it reads back as the same floats
        assert np.array_equal(back[name], c.astype(float), equal_nan=True)
    # one column, and the path it takes must be the fast one (not columns_text itself)
    assert columns_csv(["x"], cols[:1]) == columns_text(["x"], cols[:1])
    saved = csv_text.columns_text
    try:
        csv_text.columns_text = None  # the fast path must not call it
        assert columns_csv(header, cols) == fast
    finally:
        csv_text.columns_text = saved


def test_other_columns_take_the_csv_modules_path():
    t = np.array([0.5, 1.5])
    for header, cols in ((["t", "name"], [t, ["a,b", "c"]]),  # strings (one quoted)
                         (["t", "n"], [t, np.array([1, 2])]),  # integers
                         (["t", "u"], [t, np.array([1.0])]),  # unequal lengths: zip's rows
                         (["t"], [np.zeros(0)]), ([], [])):
        assert columns_csv(header, cols) == columns_text(header, cols)


# ------------------------------------------------------------------------------ plots
def test_the_plotted_envelope_keeps_every_extreme_at_its_own_time():
    n = 60_001
    t = np.arange(n) * 1e-3
    rng = np.random.default_rng(1)
    y = np.sin(2 * np.pi * 0.3 * t) + 0.01 * rng.normal(size=n)
    spikes = rng.choice(n, 40, replace=False)
    y[spikes] += rng.choice([-5.0, 5.0], 40)
    tt, yy = plotted(t, y)
    assert len(tt) <= 2 * PLOT_BUCKETS + n // PLOT_BUCKETS + 1 < n / 10
    # every point drawn is a sample (time and value), in time order
    idx = np.searchsorted(t, tt)
    assert np.array_equal(t[idx], tt) and np.array_equal(y[idx], yy)
    assert np.all(np.diff(tt) >= 0)
    # no spike is lost, and every bucket's minimum and maximum are drawn
    assert set(spikes) <= set(idx)
    k = math.ceil(n / PLOT_BUCKETS)
    blocks = y[:n // k * k].reshape(-1, k)
    drawn = set(yy.tolist())
    assert set(blocks.min(axis=1).tolist()) <= drawn and set(blocks.max(axis=1).tolist()) <= drawn
    # a monotonic trace stays monotonic; a short one is drawn sample by sample
    assert np.all(np.diff(plotted(t, t ** 2)[1]) >= 0)
    short = plotted(t[:3000], y[:3000])
    assert np.array_equal(short[0], t[:3000]) and np.array_equal(short[1], y[:3000])


def test_without_decimation_every_sample_is_drawn():
    t = np.arange(60_001) * 1e-3
    saved = plots.DECIMATE
    try:
        plots.DECIMATE = False
        assert len(plotted(t, np.sin(t))[0]) == len(t)
    finally:
        plots.DECIMATE = saved


def test_frozen_instants_are_markers_unless_dense():
    assert instant_style(np.arange(2.5, 60.0, 5.0)) == {"ls": "None"}  # the default schedule
    assert instant_style(np.arange(0.0, 3.0, 0.01)) == {"ls": "-"}  # every 10 samples
    assert instant_style(np.array([2.5])) == {"ls": "None"}
    assert instant_style(np.arange(0.0, 1.0, plots.DENSE_INSTANTS_S * 1.01)) == {"ls": "None"}


def test_the_sweep_page_draws_the_frozen_instants_as_markers_too(monkeypatch):
    """The sweep page's lever figure follows the run report's rule: an item's values at the
    default schedule's instants are markers with no line between them; dense ones a curve."""
    from arm_bringup.studies.report import sweep_report

    drawn = []
    monkeypatch.setattr(sweep_report, "rendered",
                        lambda fig: (drawn.append(fig), (b"", (1, 1)))[1])
    sparse = np.arange(2.5, 60.0, 5.0)
    dense = np.arange(0.0, 3.0, 0.01)
    runs = [sweep_report.SweepRun({"item": name, "status": "ok"}, t, 9.0 + 0 * t, 1.4 + 0 * t)
            for name, t in (("frozen", sparse), ("every 10", dense))]
    sweep_report._lever_runs_figure(runs)
    styles = {line.get_label(): (line.get_linestyle(), line.get_marker())
              for ax in drawn[0].axes for line in ax.get_lines()}
    assert styles == {"frozen": ("None", "o"), "every 10": ("-", "o")}


def test_every_number_printed_has_four_significant_digits():
    assert [sig(x) for x in (60.00000000000001, 999.9999999999999, 0.0, 2.5, 7.500000000000001,
                             0.0705, 9.2406971, 123456.0, -1.5e-7)] == \
        ["60.00", "1000", "0.000", "2.500", "7.500", "0.07050", "9.241", "1.235e+05",
         "-1.500e-07"]
    assert sig(math.nan) == "nan" and sig(math.inf) == "inf"
