"""The thesis' low-pass (Butterworth order 2, 5 Hz) and resampling, zero-phase and causal.

Separate from the CSV format because the live path filters samples as they arrive, one at a
time, with no file at all (:class:`CausalCollectiveFilter`), and from the trace so that the
filters can be tested against scipy and their analytic gain on their own. ROS-free
(numpy/scipy only). Why the filter runs after resampling, what zero-phase and causal filtering
do at the edges, their gains and delay: ``docs/log_format.md`` ("Pre-processing").
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy import signal

from ..errors import ParameterError

__all__ = [
    "CUTOFF_HZ", "DEFAULT_RATE_HZ", "EDGE_PAD_S", "FILTER_ORDER",
    "CausalCollectiveFilter", "CausalLowPass", "butterworth_gain", "butterworth_sos",
    "resample_uniform", "zero_phase_chain",
]

#: Uniform rate the logs are resampled to [Hz] (the thesis used 10 kHz).
DEFAULT_RATE_HZ = 1000.0
#: Cut-off of the thesis' low-pass [Hz] and its order (thesis 4.3.1).
CUTOFF_HZ = 5.0
FILTER_ORDER = 2
#: Odd-reflection padding at each end for the zero-phase filter [s].
EDGE_PAD_S = 1.0


def _check_rate(rate_hz: float, cutoff_hz: float, order: int) -> None:
    """Order >= 1, cut-off [Hz] > 0 and rate [Hz] above twice the cut-off (Nyquist)."""
    if not (isinstance(order, (int, np.integer)) and order >= 1):
        raise ParameterError(f"filter order must be a positive integer, got {order!r}")
    if not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise ParameterError(f"cut-off must be a positive frequency, got {cutoff_hz!r} Hz")
    if not (math.isfinite(rate_hz) and rate_hz > 2.0 * cutoff_hz):
        raise ParameterError(f"rate {rate_hz!r} Hz must be finite and above twice the "
                             f"{cutoff_hz:g} Hz cut-off")


def butterworth_sos(rate_hz: float, cutoff_hz: float = CUTOFF_HZ,
                    order: int = FILTER_ORDER) -> np.ndarray:
    """Digital Butterworth low-pass (bilinear transform, pre-warped) as second-order sections.

    ``rate_hz`` is the sampling rate and ``cutoff_hz`` the -3 dB frequency of one pass [Hz].
    Second-order sections so that a higher ``order`` stays numerically stable at a low
    cut-off and a high rate. Raises :class:`ParameterError` for bad values.
    """
    _check_rate(rate_hz, cutoff_hz, order)
    return signal.butter(order, cutoff_hz, btype="low", fs=rate_hz, output="sos")


def butterworth_gain(f_hz: ArrayLike, rate_hz: float, cutoff_hz: float = CUTOFF_HZ,
                     order: int = FILTER_ORDER) -> np.ndarray:
    """Analytic magnitude |H(f)| of :func:`butterworth_sos` (one causal pass), f in Hz:
    1 / sqrt(1 + (tan(pi f/fs) / tan(pi fc/fs))^(2 order)). Zero-phase filtering squares it.

    The reference the filters are tested against, and the gain the docs quote.
    """
    w = np.tan(np.pi * np.asarray(f_hz, dtype=float) / rate_hz) / np.tan(np.pi * cutoff_hz
                                                                         / rate_hz)
    return 1.0 / np.sqrt(1.0 + w ** (2 * order))


def resample_uniform(t: ArrayLike, x: ArrayLike,
                     rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation of ``x(t)`` onto ``t0 + k/rate_hz`` up to the last sample.

    ``t`` [s] strictly increasing, ``rate_hz`` [Hz]; returns the grid [s] and the values (in
    the unit of ``x``). The grid never extrapolates past the last sample (a 1e-9 tolerance on
    ``span * rate_hz`` keeps a last sample that lies on the grid up to rounding). Not
    anti-aliased: downsampling folds content above ``rate_hz / 2`` back.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ParameterError(f"rate must be a positive frequency, got {rate_hz!r} Hz")
    span = t[-1] - t[0]
    n = int(math.floor(span * rate_hz + 1e-9)) + 1
    k = np.arange(n, dtype=float) / rate_hz
    return t[0] + k, np.interp(k, t - t[0], x)


class CausalLowPass:
    """One channel of :func:`butterworth_sos`, filtered causally with a carried state.

    :meth:`step` (one sample) and :meth:`process` (a block) can be mixed; the output equals
    ``scipy.signal.sosfilt`` over the whole sequence with the same initial state. With
    ``steady_start=True`` the state is set, at the first sample, to the steady state for that
    value (``sosfilt_zi * x0``: a constant input passes without transient); otherwise it starts
    at zero.
    """

    def __init__(self, sos: np.ndarray, steady_start: bool = True) -> None:
        self.sos = np.asarray(sos, dtype=float)
        self.steady_start = steady_start
        self._zi_unit = signal.sosfilt_zi(self.sos)
        self.reset()

    def reset(self) -> None:
        """Forget the state: the next sample starts the filter again."""
        self._zi: np.ndarray | None = None

    def _init(self, x0: float) -> None:
        self._zi = self._zi_unit * x0 if self.steady_start else np.zeros_like(self._zi_unit)

    def process(self, x: ArrayLike) -> np.ndarray:
        """Filter a block of samples (any unit; the output is in the same unit)."""
        x = np.asarray(x, dtype=float)
        if x.size == 0:
            return x.copy()
        if self._zi is None:
            self._init(float(x[0]))
        y, self._zi = signal.sosfilt(self.sos, x, zi=self._zi)
        return y

    def step(self, x: float) -> float:
        """Filter one sample (same unit in and out)."""
        return float(self.process(np.array([x], dtype=float))[0])


class CausalCollectiveFilter:
    """Causal thesis chain for live input: filtered value, rate and acceleration.

    value = F(x); rate = F(backward difference of value); acceleration = F(backward difference of
    rate), F = :class:`CausalLowPass` (value filter with steady start, derivative filters from
    zero; ``filter_derivatives=False`` skips F on the derivatives). The first sample's
    derivatives are 0. :meth:`step` and :meth:`process` give identical results.
    """

    def __init__(self, rate_hz: float = DEFAULT_RATE_HZ, cutoff_hz: float = CUTOFF_HZ,
                 order: int = FILTER_ORDER, filter_derivatives: bool = False) -> None:
        self.rate_hz = float(rate_hz)
        self.sos = butterworth_sos(rate_hz, cutoff_hz, order)
        self.filter_derivatives = filter_derivatives
        self._value = CausalLowPass(self.sos, steady_start=True)
        self._rate = CausalLowPass(self.sos, steady_start=False)
        self._acc = CausalLowPass(self.sos, steady_start=False)
        self._prev: tuple[float, float] | None = None

    def reset(self) -> None:
        """Forget all state: the next sample is a first sample again (derivatives 0)."""
        for f in (self._value, self._rate, self._acc):
            f.reset()
        self._prev = None

    def _diff(self, y: np.ndarray, prev: float | None) -> np.ndarray:
        """Backward difference [unit of y per s], continuing from ``prev`` across blocks."""
        d = np.empty_like(y)
        d[0] = 0.0 if prev is None else (y[0] - prev) * self.rate_hz
        d[1:] = (y[1:] - y[:-1]) * self.rate_hz
        return d

    def process(self, x: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Filter a block: value, rate [per s] and acceleration [per s^2] in x's unit.

        (rad, rad/s, rad/s^2 for the lever angle; m, m/s, m/s^2 for the airframe.)
        """
        x = np.asarray(x, dtype=float)
        if x.size == 0:
            return x.copy(), x.copy(), x.copy()
        prev_v, prev_r = self._prev if self._prev is not None else (None, None)
        v = self._value.process(x)
        r = self._diff(v, prev_v)
        if self.filter_derivatives:
            r = self._rate.process(r)
        a = self._diff(r, prev_r)
        if self.filter_derivatives:
            a = self._acc.process(a)
        self._prev = (float(v[-1]), float(r[-1]))
        return v, r, a

    def step(self, x: float) -> tuple[float, float, float]:
        """One sample -> (value, rate [per s], acceleration [per s^2]), in x's unit."""
        v, r, a = self.process(np.array([x], dtype=float))
        return float(v[0]), float(r[0]), float(a[0])


def zero_phase_chain(x: np.ndarray, sos: np.ndarray, rate_hz: float, padlen: int,
                     filter_derivatives: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zero-phase thesis chain on a uniform grid: value, rate and acceleration of ``x``.

    ``x`` sampled at ``rate_hz`` [Hz]; the rate is in the unit of ``x`` per s, the
    acceleration per s^2. Each filtering is ``sosfiltfilt`` with odd padding of ``padlen``
    samples; derivatives by ``numpy.gradient`` (central, second-order one-sided at the ends),
    filtered once more only if ``filter_derivatives``.
    """
    dt = 1.0 / rate_hz

    def filt(y: np.ndarray) -> np.ndarray:
        return signal.sosfiltfilt(sos, y, padtype="odd", padlen=padlen)

    v = filt(x)
    r = np.gradient(v, dt, edge_order=2)
    if filter_derivatives:
        r = filt(r)
    a = np.gradient(r, dt, edge_order=2)
    if filter_derivatives:
        a = filt(a)
    return v, r, a

