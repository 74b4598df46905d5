"""The collective-log CSV format: reading, strict validation and the lever's unit conversions.

Kept apart from the filtering so that the format (what a file may contain, and which error a bad
file gets) can be read and changed without the signal processing, and so that a file is fully
validated before any processing starts: a failed read leaves no output. ROS-free (numpy only).
What is accepted, the error line's shape and the order of the checks: ``docs/log_format.md``
("Format", "Errors").
"""

from __future__ import annotations

import csv
import hashlib
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..errors import LogFormatError, ParameterError

__all__ = [
    "AIRFRAME_Z_COLUMN", "COLLECTIVE_COLUMNS", "DEFAULT_MAX_GAP_S", "DEFAULT_RANGE_MARGIN_DEG",
    "LEVER_TRAVEL_DEG", "REFERENCE_DEG", "TIME_COLUMNS",
    "RawLog", "deg_to_percent", "percent_to_deg", "read_log",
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

#: Largest allowed time step [s]: half a period of the 5 Hz cut-off, so interpolation never
#: bridges a gap that could hide lever motion the filter would pass (``math.inf``: no limit).
DEFAULT_MAX_GAP_S = 0.1
#: How far outside the lever travel 0..35 deg a sample may lie [deg] before it is a unit slip.
DEFAULT_RANGE_MARGIN_DEG = 2.0
#: builtin_interfaces/Time has an int32 seconds field.
_MAX_STAMP_S = float(2**31 - 1)

_NUMBER = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)


# --------------------------------------------------------------------------- unit conversion

def percent_to_deg(percent: ArrayLike) -> np.ndarray:
    """Percent of the lever travel around the 50 % reference -> degrees above horizontal.

    The Liverpool logs' convention (thesis Fig. 38): -50 % is the bottom stop (0 deg), +50 % the
    top stop (35 deg); not the absolute 0..100 % scale.
    """
    return REFERENCE_DEG + np.asarray(percent, dtype=float) / 100.0 * LEVER_TRAVEL_DEG


def deg_to_percent(deg: ArrayLike) -> np.ndarray:
    """Degrees above horizontal -> percent of the lever travel around the 50 % reference."""
    return (np.asarray(deg, dtype=float) - REFERENCE_DEG) / LEVER_TRAVEL_DEG * 100.0


def _to_rad(values: np.ndarray, unit: str) -> np.ndarray:
    """A collective column in ``unit`` (a value of :data:`COLLECTIVE_COLUMNS`) -> rad."""
    if unit == "percent":
        return np.radians(percent_to_deg(values))
    if unit == "deg":
        return np.radians(values)
    return np.asarray(values, dtype=float)


# --------------------------------------------------------------------------- reading

@dataclass(frozen=True)
class RawLog:
    """A parsed and validated log, before pre-processing.

    ``t`` [s] as recorded (strictly increasing, not resampled), ``angle`` the lever angle above
    horizontal [rad], ``airframe_z`` [m, up] or None; the column names as found (lower case),
    the comment lines without their ``#``, and the SHA-256 of the file's bytes (provenance).
    """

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
    """A number in an error message: 6 significant digits."""
    return f"{x:.6g}"


def read_log(path: str | Path, *, max_gap_s: float = DEFAULT_MAX_GAP_S,
             range_margin_deg: float = DEFAULT_RANGE_MARGIN_DEG) -> RawLog:
    """Parse and validate a collective log (format and check order: ``docs/log_format.md``).

    ``max_gap_s`` [s] is the largest time step allowed, ``range_margin_deg`` [deg] how far
    outside the lever travel a sample may lie. Raises :class:`ParameterError` for bad limits
    and :class:`LogFormatError` (one line, the first problem found) for a bad file.
    """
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
    """Indices of the time, collective and airframe columns (``z``: None if absent)."""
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


def _check_time(name: str, t: np.ndarray, rows: list[tuple[int, list[str]]], c: int,
                header: list[str], max_gap_s: float) -> None:
    """Times [s] must be >= 0, fit a message stamp, increase, and step by at most max_gap_s."""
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


def _check_range(name: str, deg: np.ndarray, rows: list[tuple[int, list[str]]], c: int,
                 header: list[str], unit: str, margin: float) -> None:
    """The lever angle [deg] must lie within 0..35 deg +- margin [deg] (catches unit slips)."""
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

