"""Collective-lever logs: the CSV format, strict validation and the thesis pre-processing.

ROS-free (numpy/scipy only). :func:`import_log` turns a log file into a :class:`CollectiveTrace`
(uniform time grid, lever angle, rate and acceleration in SI units); the message conversion for
``/inceptor/collective`` is :mod:`arm_pipeline.codecs.collective` (and
:func:`arm_bringup.inputs.trace_messages`). The same text is in
``docs/log_format.md``.

CSV format
----------
UTF-8 text (a BOM is accepted), comma separated, one header row, one row per sample::

    # SYNTHETIC ... (optional comment lines: provenance; kept in the trace metadata)
    time,collective_percent,airframe_z_m
    0.00,0.0312,0.0004
    0.01,0.0297,0.0004

- Lines whose first non-blank character is ``#`` are comments; blank lines are ignored. Line
  numbers in error messages are physical lines of the file (comments counted), 1-based.
- Header names are matched case-insensitively after stripping blanks.
- Time, exactly one of ``time``, ``t``, ``time_s``: seconds, strictly increasing, >= 0 (it
  becomes the header stamp of every message), no step larger than ``max_gap_s``. The sampling
  need not be uniform.
- Collective position, exactly one of

  ``collective_percent``
      percent of the total lever travel (35 deg) **relative to the 50 % reference position**,
      as the Liverpool logs record it and thesis Fig. 38 plots it (about -6 % ... +5 %):
      angle above horizontal = 17.5 deg + p/100 * 35 deg; so 0 means the lever at 17.5 deg,
      -50 the bottom stop, +50 the top stop. (Not the absolute 0..100 % scale.)
  ``collective_deg``
      lever angle above horizontal, degrees (17.5 at the reference).
  ``collective_rad``
      lever angle above horizontal, radians (0.30543 at the reference).

  Any other header starting with ``collective`` is an error (a unit must be named).
- Optional ``airframe_z_m``: airframe vertical displacement, metres, up positive. Any other
  header starting with ``airframe`` is an error.
- Other columns are allowed and ignored (listed in the metadata as ``ignored_columns``).
- Every row has exactly as many cells as the header; the cells used must be plain decimal
  numbers (``12``, ``-0.5``, ``1e-3``); ``nan``/``inf`` and empty cells are rejected.

Validation
----------
:func:`read_log` raises :class:`arm_bringup.errors.LogFormatError`, whose ``str`` is one line
``FILE: line L, column C (NAME): PROBLEM``, for the first problem it finds, checking in this order:
unreadable / not UTF-8 / empty file; header (missing, unknown or duplicate columns); row length;
cell syntax (non-numeric, empty, NaN/inf) row by row; time (negative, not increasing, duplicate,
gap > ``max_gap_s``, default 0.1 s = half a period of the 5 Hz cut-off, so interpolation never
bridges a gap that could hide lever motion the filter would pass; ``math.inf`` disables the
check); collective outside the lever travel 0..35 deg by more than ``range_margin_deg`` (default
2 deg): this catches degrees written in the ``_rad`` column, percent of 0..100 written where
percent around the reference is expected (for values above about 55.7 %) and similar unit
slips. It cannot catch radians written in the ``_deg`` column (0.3 deg is a possible angle).
At least 2 samples are required. Nothing is written anywhere: a failed import leaves no output.

Pre-processing (thesis 4.3.1), in this order
--------------------------------------------
1. Convert the collective to the lever angle above horizontal [rad].
2. Resample onto the uniform grid ``t_k = t_0 + k / rate_hz``, ``k = 0 .. floor((t_end - t_0)
   rate_hz)`` (the grid never extrapolates past the last sample) by linear interpolation
   (exact for piecewise-linear input). Resampling comes first so that the filter runs at one
   known rate even if the log's own sampling jitters; the kinks linear interpolation leaves at
   the log's samples lie above the cut-off and the filter removes them. Downsampling below the
   log's own rate is allowed but not anti-aliased (noise above ``rate_hz/2`` folds back).
3. Low-pass: Butterworth order 2, cut-off 5 Hz (``scipy.signal.butter(2, 5, fs=rate_hz)``,
   second-order sections).
4. Rate: numerical derivative of the filtered angle (``numpy.gradient``, central differences,
   second-order one-sided at the two ends); acceleration: the derivative of the rate. Filtering
   and differentiating are both linear and shift-invariant, so in the interior this *is* "each
   derivative of the log filtered with the same filter" (thesis 4.3.1): D(F x) = F(D x). And it
   keeps angle, rate and acceleration mutually consistent, which the IK needs: its velocity
   constraint must be the derivative of its position constraint. ``filter_derivatives=True``
   filters the derivatives of the *filtered* angle once more (the thesis read literally): the
   rate is then attenuated by a further |H(f)|^2 (1 - 2e-4 at 0.5 Hz, 0.96 at 2.3 Hz, 0.25 at
   5 Hz) against the derivative of the published angle.
5. The airframe displacement, if present, goes through the same chain (z, dz/dt, d2z/dt2); the
   trace keeps z and the acceleration.

Zero-phase (default, for recorded logs): each filtering is ``scipy.signal.sosfiltfilt`` (forward
then backward), so the phase is exactly zero and the magnitude is |H(f)|^2 =
1 / (1 + (tan(pi f/fs) / tan(pi 5 Hz/fs))^4): -6 dB at 5 Hz, 1/257 (-48 dB) at 20 Hz, i.e. an
effective 4th-order response. Edges: each end is extended by an odd reflection of 1 s (22 time
constants 1/(2 pi 5 Hz / sqrt 2) of the filter; the whole signal if shorter), which keeps the
value and the slope continuous at the end (``padtype="odd"``), and each pass starts from the
filter's steady state for the first extended value; the start-up transient of a pass (for a
ramp: its lag, decaying as exp(-22/s t)) has died out (to 2e-10) before the data begin. A
constant or a linear trend therefore passes undistorted up to the first and last sample;
curvature at an end is mirrored with the opposite sign, so the first and last ~0.1 s carry a
small error (measured for a 2 deg, 0.5 Hz sinusoid at 1 kHz: see ``docs/log_format.md``),
largest in the acceleration. No sample is dropped.

Causal (``zero_phase=False``, for live input): ``scipy.signal.sosfilt`` with a carried state
(:class:`CausalLowPass`, :class:`CausalCollectiveFilter`: usable one sample at a time), the
derivatives by backward differences (the first sample's derivative is 0). The angle filter starts
in steady state at the first sample (no start-up transient for a lever at rest), the derivative
filters from zero. Magnitude |H(f)|, group delay about sqrt(2)/(2 pi 5 Hz) = 45 ms at low
frequency (plus half a sample per differentiation).
"""

from __future__ import annotations

import csv
import hashlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import signal

from .errors import LogFormatError, ParameterError

__all__ = [
    "AIRFRAME_Z_COLUMN", "COLLECTIVE_COLUMNS", "CUTOFF_HZ", "DEFAULT_MAX_GAP_S",
    "DEFAULT_RANGE_MARGIN_DEG", "DEFAULT_RATE_HZ", "EDGE_PAD_S", "FILTER_ORDER",
    "LEVER_TRAVEL_DEG", "REFERENCE_DEG", "TIME_COLUMNS",
    "CausalCollectiveFilter", "CausalLowPass", "CollectiveTrace", "RawLog",
    "butterworth_gain", "butterworth_sos", "deg_to_percent", "import_log", "percent_to_deg",
    "preprocess", "read_log", "resample_uniform",
]

#: Accepted names of the time column [s].
TIME_COLUMNS = ("time", "t", "time_s")
#: Accepted collective columns and their unit.
COLLECTIVE_COLUMNS = {"collective_percent": "percent", "collective_deg": "deg",
                      "collective_rad": "rad"}
#: Optional airframe vertical displacement [m], up positive.
AIRFRAME_Z_COLUMN = "airframe_z_m"
#: Total lever travel and the 50 % reference position, degrees above horizontal (thesis 4.3.1).
LEVER_TRAVEL_DEG = 35.0
REFERENCE_DEG = 17.5

DEFAULT_RATE_HZ = 1000.0
CUTOFF_HZ = 5.0
FILTER_ORDER = 2
DEFAULT_MAX_GAP_S = 0.1
DEFAULT_RANGE_MARGIN_DEG = 2.0
#: Odd-reflection padding at each end for the zero-phase filter [s].
EDGE_PAD_S = 1.0
#: builtin_interfaces/Time has an int32 seconds field.
_MAX_STAMP_S = float(2**31 - 1)

_NUMBER = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)


# --------------------------------------------------------------------------- unit conversion

def percent_to_deg(percent):
    """Percent of travel around the 50 % reference -> degrees above horizontal."""
    return REFERENCE_DEG + np.asarray(percent, dtype=float) / 100.0 * LEVER_TRAVEL_DEG


def deg_to_percent(deg):
    """Degrees above horizontal -> percent of travel around the 50 % reference."""
    return (np.asarray(deg, dtype=float) - REFERENCE_DEG) / LEVER_TRAVEL_DEG * 100.0


def _to_rad(values: np.ndarray, unit: str) -> np.ndarray:
    if unit == "percent":
        return np.radians(percent_to_deg(values))
    if unit == "deg":
        return np.radians(values)
    return np.asarray(values, dtype=float)


# --------------------------------------------------------------------------- reading

@dataclass(frozen=True)
class RawLog:
    """A parsed and validated log, before pre-processing (time as recorded, angle in rad)."""

    path: str
    t: np.ndarray
    angle: np.ndarray
    airframe_z: np.ndarray | None
    collective_column: str
    time_column: str
    comments: tuple[str, ...]
    ignored_columns: tuple[str, ...]
    sha256: str


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def read_log(path, *, max_gap_s: float = DEFAULT_MAX_GAP_S,
             range_margin_deg: float = DEFAULT_RANGE_MARGIN_DEG) -> RawLog:
    """Parse and validate a collective log (format: module docstring). Raises LogFormatError."""
    if not (max_gap_s > 0):
        raise ParameterError(f"max_gap_s must be > 0 s, got {max_gap_s!r}")
    if not (math.isfinite(range_margin_deg) and range_margin_deg >= 0):
        raise ParameterError(f"range_margin_deg must be a finite angle >= 0, got "
                             f"{range_margin_deg!r}")
    name = str(path)
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise LogFormatError(name, "no such file") from None
    except IsADirectoryError:
        raise LogFormatError(name, "is a directory, not a CSV log") from None
    except OSError as exc:
        raise LogFormatError(name, f"cannot read: {exc.strerror or exc}") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise LogFormatError(name, f"not UTF-8 text (byte 0x{data[exc.start]:02x}): "
                                   "not a CSV log", line) from None
    if "\x00" in text:
        line = text[:text.index("\x00")].count("\n") + 1
        raise LogFormatError(name, "contains NUL bytes: not a CSV log", line)

    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    comments: list[str] = []
    header: list[str] | None = None
    header_line = 0
    rows: list[tuple[int, list[str]]] = []
    for lineno, raw in enumerate(lines, start=1):
        stripped = raw.strip()
        if not stripped:
            continue
        if stripped.startswith("#"):
            comments.append(stripped[1:].strip())
            continue
        try:
            cells = next(csv.reader([raw], strict=True))
        except csv.Error as exc:
            raise LogFormatError(name, f"malformed CSV ({exc})", lineno) from None
        cells = [c.strip() for c in cells]
        if header is None:
            header, header_line = [c.lower() for c in cells], lineno
        else:
            rows.append((lineno, cells))
    if header is None:
        raise LogFormatError(name, "empty file: no header row" if not comments
                             else "empty file: only comment lines, no header row")

    cols = _parse_header(name, header, header_line)
    time_col, coll_col, z_col = cols["time"], cols["collective"], cols["z"]
    used = [time_col, coll_col] + ([z_col] if z_col is not None else [])

    if not rows:
        raise LogFormatError(name, "no data rows after the header", header_line)
    ncol = len(header)
    values = np.empty((len(rows), len(used)))
    for r, (lineno, cells) in enumerate(rows):
        if len(cells) != ncol:
            raise LogFormatError(name, f"{len(cells)} cells, but the header (line {header_line}) "
                                       f"has {ncol}", lineno)
        for j, c in enumerate(used):
            cell = cells[c]
            if _NUMBER.fullmatch(cell):
                values[r, j] = float(cell)
                continue
            if cell == "":
                problem = "empty cell"
            elif _NONFINITE.fullmatch(cell):
                problem = f"non-finite value {cell!r} (NaN/inf are not allowed)"
            else:
                problem = f"non-numeric value {cell!r}"
            raise LogFormatError(name, problem, lineno, c + 1, header[c])
    for j, c in enumerate(used):  # e.g. 1e999 parses but overflows to inf
        bad = np.flatnonzero(~np.isfinite(values[:, j]))
        if bad.size:
            lineno, cells = rows[bad[0]]
            raise LogFormatError(name, f"value {cells[c]!r} overflows a double (inf)",
                                 lineno, c + 1, header[c])
    if len(rows) < 2:
        raise LogFormatError(name, "only 1 data row: at least 2 samples are needed",
                             rows[0][0])

    t = values[:, 0]
    _check_time(name, t, rows, time_col, header, max_gap_s)
    unit = COLLECTIVE_COLUMNS[header[coll_col]]
    angle = _to_rad(values[:, 1], unit)
    deg = {"percent": percent_to_deg, "deg": np.asarray, "rad": np.degrees}[unit](values[:, 1])
    _check_range(name, deg, rows, coll_col, header, unit, range_margin_deg)
    return RawLog(
        path=name, t=t, angle=angle,
        airframe_z=values[:, 2].copy() if z_col is not None else None,
        collective_column=header[coll_col], time_column=header[time_col],
        comments=tuple(comments),
        ignored_columns=tuple(h for i, h in enumerate(header) if i not in used),
        sha256=hashlib.sha256(data).hexdigest())


def _parse_header(name: str, header: list[str], lineno: int) -> dict[str, int | None]:
    seen: dict[str, int] = {}
    for i, h in enumerate(header):
        if h == "":
            raise LogFormatError(name, "empty column name in the header", lineno, i + 1)
        if h in seen:
            raise LogFormatError(name, f"duplicate column {h!r} (also column {seen[h] + 1})",
                                 lineno, i + 1, h)
        seen[h] = i
    expected = ", ".join(COLLECTIVE_COLUMNS)
    for i, h in enumerate(header):
        if h.startswith("collective") and h not in COLLECTIVE_COLUMNS:
            raise LogFormatError(name, f"unknown collective column {h!r} (expected exactly one "
                                       f"of {expected})", lineno, i + 1, h)
        if h.startswith("airframe") and h != AIRFRAME_Z_COLUMN:
            raise LogFormatError(name, f"unknown airframe column {h!r} (the airframe vertical "
                                       f"displacement column is {AIRFRAME_Z_COLUMN!r}, in m)",
                                 lineno, i + 1, h)
    times = [i for i, h in enumerate(header) if h in TIME_COLUMNS]
    if not times:
        raise LogFormatError(name, "missing time column (expected one of "
                                   f"{', '.join(TIME_COLUMNS)})", lineno)
    if len(times) > 1:
        a, b = times[0], times[1]
        raise LogFormatError(name, f"two time columns, {header[a]!r} (column {a + 1}) and "
                                   f"{header[b]!r}: expected exactly one", lineno, b + 1,
                             header[b])
    colls = [i for i, h in enumerate(header) if h in COLLECTIVE_COLUMNS]
    if not colls:
        raise LogFormatError(name, f"missing collective column (expected one of {expected})",
                             lineno)
    if len(colls) > 1:
        a, b = colls[0], colls[1]
        raise LogFormatError(name, f"two collective columns, {header[a]!r} (column {a + 1}) and "
                                   f"{header[b]!r}: expected exactly one", lineno, b + 1,
                             header[b])
    return {"time": times[0], "collective": colls[0], "z": seen.get(AIRFRAME_Z_COLUMN)}


def _check_time(name, t, rows, c, header, max_gap_s) -> None:
    col = (c + 1, header[c])
    neg = np.flatnonzero(t < 0)
    big = np.flatnonzero(t > _MAX_STAMP_S)
    if neg.size:
        lineno, cells = rows[neg[0]]
        raise LogFormatError(name, f"negative time {cells[c]} s (times become message stamps "
                                   "and must be >= 0)", lineno, *col)
    if big.size:
        lineno, cells = rows[big[0]]
        raise LogFormatError(name, f"time {cells[c]} s exceeds the message stamp range "
                                   f"({_MAX_STAMP_S:.0f} s)", lineno, *col)
    dt = np.diff(t)
    bad = np.flatnonzero((dt <= 0) | (dt > max_gap_s))
    if not bad.size:
        return
    k = bad[0]
    (prev_line, prev), (lineno, cells) = rows[k], rows[k + 1]
    if dt[k] == 0:
        problem = f"duplicate time {cells[c]} s (same as line {prev_line})"
    elif dt[k] < 0:
        problem = (f"time not increasing: {cells[c]} s comes after {prev[c]} s "
                   f"(line {prev_line})")
    else:
        problem = (f"gap of {_fmt(dt[k])} s after {prev[c]} s (line {prev_line}) exceeds the "
                   f"limit of {_fmt(max_gap_s)} s (max_gap_s)")
    raise LogFormatError(name, problem, lineno, *col)


def _check_range(name, deg, rows, c, header, unit, margin) -> None:
    lo, hi = -margin, LEVER_TRAVEL_DEG + margin
    bad = np.flatnonzero((deg < lo) | (deg > hi))
    if not bad.size:
        return
    lineno, cells = rows[bad[0]]
    unit_text = {"percent": " % of travel around the reference", "deg": " deg",
                 "rad": " rad"}[unit]
    hint = {"percent": "wrong unit or scale (percent here is relative to the 50 % reference, "
                       "-50..+50)?",
            "deg": "wrong unit?", "rad": "wrong unit (degrees in a _rad column)?"}[unit]
    raise LogFormatError(
        name, f"collective {cells[c]}{unit_text} is {_fmt(deg[bad[0]])} deg above horizontal, "
              f"outside the lever travel 0..{LEVER_TRAVEL_DEG:g} deg (margin {_fmt(margin)} deg): "
              f"{hint}", lineno, c + 1, header[c])


# --------------------------------------------------------------------------- signal processing

def _check_rate(rate_hz: float, cutoff_hz: float, order: int) -> None:
    if not (isinstance(order, (int, np.integer)) and order >= 1):
        raise ParameterError(f"filter order must be a positive integer, got {order!r}")
    if not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise ParameterError(f"cut-off must be a positive frequency, got {cutoff_hz!r} Hz")
    if not (math.isfinite(rate_hz) and rate_hz > 2.0 * cutoff_hz):
        raise ParameterError(f"rate {rate_hz!r} Hz must be finite and above twice the "
                             f"{cutoff_hz:g} Hz cut-off")


def butterworth_sos(rate_hz: float, cutoff_hz: float = CUTOFF_HZ,
                    order: int = FILTER_ORDER) -> np.ndarray:
    """Digital Butterworth low-pass (bilinear transform, pre-warped) as second-order sections."""
    _check_rate(rate_hz, cutoff_hz, order)
    return signal.butter(order, cutoff_hz, btype="low", fs=rate_hz, output="sos")


def butterworth_gain(f_hz, rate_hz: float, cutoff_hz: float = CUTOFF_HZ,
                     order: int = FILTER_ORDER):
    """Analytic magnitude |H(f)| of :func:`butterworth_sos` (one causal pass):
    1 / sqrt(1 + (tan(pi f/fs) / tan(pi fc/fs))^(2 order)). Zero-phase filtering squares it."""
    w = np.tan(np.pi * np.asarray(f_hz, dtype=float) / rate_hz) / np.tan(np.pi * cutoff_hz
                                                                         / rate_hz)
    return 1.0 / np.sqrt(1.0 + w ** (2 * order))


def resample_uniform(t, x, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation of ``x(t)`` onto ``t0 + k/rate_hz`` up to the last sample."""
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
        self._zi: np.ndarray | None = None

    def _init(self, x0: float) -> None:
        self._zi = self._zi_unit * x0 if self.steady_start else np.zeros_like(self._zi_unit)

    def process(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.size == 0:
            return x.copy()
        if self._zi is None:
            self._init(float(x[0]))
        y, self._zi = signal.sosfilt(self.sos, x, zi=self._zi)
        return y

    def step(self, x: float) -> float:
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
        for f in (self._value, self._rate, self._acc):
            f.reset()
        self._prev = None

    def _diff(self, y: np.ndarray, prev: float | None) -> np.ndarray:
        d = np.empty_like(y)
        d[0] = 0.0 if prev is None else (y[0] - prev) * self.rate_hz
        d[1:] = (y[1:] - y[:-1]) * self.rate_hz
        return d

    def process(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
        v, r, a = self.process(np.array([x], dtype=float))
        return float(v[0]), float(r[0]), float(a[0])


def _zero_phase_chain(x, sos, rate_hz, padlen, filter_derivatives):
    dt = 1.0 / rate_hz

    def filt(y):
        return signal.sosfiltfilt(sos, y, padtype="odd", padlen=padlen)

    v = filt(x)
    r = np.gradient(v, dt, edge_order=2)
    if filter_derivatives:
        r = filt(r)
    a = np.gradient(r, dt, edge_order=2)
    if filter_derivatives:
        a = filt(a)
    return v, r, a


# --------------------------------------------------------------------------- the trace

@dataclass
class CollectiveTrace:
    """A pre-processed collective trace on a uniform grid (SI units).

    Attributes:
        t: sample times [s], (n,), uniform, = log time (header stamps of the messages).
        angle: lever angle above horizontal [rad] (0.30543 rad = 17.5 deg = the 50 % reference).
        rate: lever angular rate [rad/s].
        acceleration: lever angular acceleration [rad/s^2].
        airframe_z: filtered airframe vertical displacement [m, up], or None.
        airframe_acc: airframe vertical acceleration [m/s^2, up], or None.
        source: provenance and processing metadata, ``str -> str`` (usable as rosbag2
            ``custom_data`` / MCAP metadata as is); see :func:`import_log`.
    """

    t: np.ndarray
    angle: np.ndarray
    rate: np.ndarray
    acceleration: np.ndarray
    airframe_z: np.ndarray | None = None
    airframe_acc: np.ndarray | None = None
    source: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = np.shape(self.t)
        for name in ("angle", "rate", "acceleration", "airframe_z", "airframe_acc"):
            v = getattr(self, name)
            if v is not None and np.shape(v) != n:
                raise ValueError(f"CollectiveTrace.{name} has shape {np.shape(v)}, t has {n}")
        if (self.airframe_z is None) != (self.airframe_acc is None):
            raise ValueError("airframe_z and airframe_acc must be both given or both None")

    def __len__(self) -> int:
        return len(self.t)

    @property
    def stamps_ns(self) -> np.ndarray:
        """Sample times as integer nanoseconds (the header stamps)."""
        return np.rint(np.asarray(self.t) * 1e9).astype(np.int64)

    @property
    def rate_hz(self) -> float:
        return float(self.source["rate_hz"])


def preprocess(t, angle, rate_hz: float = DEFAULT_RATE_HZ, airframe_z=None, *,
               zero_phase: bool = True, cutoff_hz: float = CUTOFF_HZ,
               order: int = FILTER_ORDER, filter_derivatives: bool = False) -> CollectiveTrace:
    """Resample, filter and differentiate raw samples (steps 2-5 of the module docstring).

    ``t`` strictly increasing [s], ``angle`` [rad], ``airframe_z`` [m] or None. The returned
    trace's ``source`` holds the processing parameters only (``import_log`` adds provenance).
    """
    sos = butterworth_sos(rate_hz, cutoff_hz, order)
    t = np.asarray(t, dtype=float)
    tg, ag = resample_uniform(t, angle, rate_hz)
    n = len(tg)
    if n < 3:
        raise ParameterError(f"the samples span {_fmt(t[-1] - t[0])} s: fewer than 3 samples at "
                             f"{_fmt(rate_hz)} Hz, too short to differentiate")
    padlen = min(int(round(EDGE_PAD_S * rate_hz)), n - 1)
    if zero_phase:
        def chain(x):
            return _zero_phase_chain(x, sos, rate_hz, padlen, filter_derivatives)
        method = (f"zero-phase: scipy.signal.sosfiltfilt, odd padding of {padlen} samples "
                  f"({_fmt(padlen / rate_hz)} s) at each end")
    else:
        def chain(x):
            return CausalCollectiveFilter(rate_hz, cutoff_hz, order,
                                          filter_derivatives).process(x)
        method = "causal: scipy.signal.sosfilt, steady-state start"
    angle_f, rate, acc = chain(ag)
    z = z_acc = None
    if airframe_z is not None:
        _, zg = resample_uniform(t, airframe_z, rate_hz)
        z, _, z_acc = chain(zg)
    deriv = ("numpy.gradient (central differences, 2nd-order one-sided at the ends)"
             if zero_phase else "backward differences (first sample 0)")
    deriv += (", each derivative filtered with the same filter" if filter_derivatives
              else ", derivatives not filtered again")
    source = {
        "rate_hz": repr(float(rate_hz)),
        "resampling": "linear interpolation onto t0 + k/rate_hz",
        "filter": f"Butterworth low-pass, order {order}, cut-off {cutoff_hz:g} Hz, "
                  "second-order sections",
        "filter_cutoff_hz": repr(float(cutoff_hz)),
        "filter_order": str(order),
        "filter_method": method,
        "zero_phase": "true" if zero_phase else "false",
        "derivatives": deriv,
        "samples": str(n),
        "t_start_s": repr(float(tg[0])),
        "t_end_s": repr(float(tg[-1])),
        "angle_convention": "lever angle above horizontal [rad]; 50 % reference = 17.5 deg; "
                            f"total travel {LEVER_TRAVEL_DEG:g} deg",
    }
    return CollectiveTrace(t=tg, angle=angle_f, rate=rate, acceleration=acc, airframe_z=z,
                           airframe_acc=z_acc, source=source)


def import_log(csv_path, rate_hz: float = DEFAULT_RATE_HZ, *, zero_phase: bool = True,
               cutoff_hz: float = CUTOFF_HZ, order: int = FILTER_ORDER,
               max_gap_s: float = DEFAULT_MAX_GAP_S,
               range_margin_deg: float = DEFAULT_RANGE_MARGIN_DEG,
               filter_derivatives: bool = False) -> CollectiveTrace:
    """Read, validate and pre-process a collective log (CSV) into a :class:`CollectiveTrace`.

    Raises :class:`~arm_bringup.errors.LogFormatError` for a bad file and
    :class:`~arm_bringup.errors.ParameterError` for bad parameters (both checked before any
    processing). ``trace.source`` holds the processing keys of :func:`preprocess` plus
    ``source_path``, ``source_file``, ``source_sha256``, ``provenance`` (the file's comment
    lines, joined by newlines), ``collective_column``, ``time_column``, ``airframe_column``
    (``""`` if absent), ``ignored_columns`` (comma separated), ``raw_samples``,
    ``raw_t_start_s``, ``raw_t_end_s``, ``raw_median_step_s``, ``max_gap_s``,
    ``range_margin_deg`` and ``importer``.
    """
    butterworth_sos(rate_hz, cutoff_hz, order)  # parameter check before touching the file
    raw = read_log(csv_path, max_gap_s=max_gap_s, range_margin_deg=range_margin_deg)
    try:
        trace = preprocess(raw.t, raw.angle, rate_hz, raw.airframe_z, zero_phase=zero_phase,
                           cutoff_hz=cutoff_hz, order=order,
                           filter_derivatives=filter_derivatives)
    except ParameterError as exc:
        raise LogFormatError(raw.path, f"log too short: {exc}") from None
    meta = {
        "source_path": raw.path,
        "source_file": Path(raw.path).name,
        "source_sha256": raw.sha256,
        "provenance": "\n".join(raw.comments),
        "time_column": raw.time_column,
        "collective_column": raw.collective_column,
        "airframe_column": AIRFRAME_Z_COLUMN if raw.airframe_z is not None else "",
        "ignored_columns": ",".join(raw.ignored_columns),
        "raw_samples": str(len(raw.t)),
        "raw_t_start_s": repr(float(raw.t[0])),
        "raw_t_end_s": repr(float(raw.t[-1])),
        "raw_median_step_s": repr(float(np.median(np.diff(raw.t)))),
        "max_gap_s": repr(float(max_gap_s)),
        "range_margin_deg": repr(float(range_margin_deg)),
        "importer": "arm_bringup.logs.import_log",
    }
    trace.source = {**meta, **trace.source}
    return trace
