"""The collective-log CSV format: reading the text and its strict, line-located validation.

Kept apart from the filtering so that the format (what a file may contain, and which error a bad
file gets) can be read and changed without the signal processing, and so that a file is fully
validated before any processing starts: a failed read leaves no output. This module turns the
text into numbers (cell syntax, row lengths); the names (:mod:`.columns`, with the column
mapping) and the checks on the numbers (:mod:`.validation`: time axis, lever range, units) are
shared with the ``.mat`` reader. The column vocabulary and unit conversions are re-exported here
for existing callers. ROS-free (numpy only). What is accepted, the error line's shape and the
order of the checks: ``docs/log_format.md`` ("Format", "Errors").
"""

from __future__ import annotations

import csv
import hashlib
import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..errors import LogFormatError, ParameterError
from .columns import (
    AIRFRAME_Z_COLUMN,
    COLLECTIVE_COLUMNS,
    TIME_COLUMNS,
    check_columns,
    resolve_columns,
)
from .validation import (
    DEFAULT_MAX_GAP_S,
    DEFAULT_RANGE_MARGIN_DEG,
    LEVER_TRAVEL_DEG,
    REFERENCE_DEG,
    RawLog,
    SampleSite,
    build_raw_log,
    check_limits,
    deg_to_percent,
    percent_to_deg,
    read_file_bytes,
)

__all__ = [
    "AIRFRAME_Z_COLUMN", "COLLECTIVE_COLUMNS", "DEFAULT_MAX_GAP_S", "DEFAULT_RANGE_MARGIN_DEG",
    "LEVER_TRAVEL_DEG", "REFERENCE_DEG", "TIME_COLUMNS",
    "RawLog", "deg_to_percent", "percent_to_deg", "read_log",
]

_NUMBER = re.compile(r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?")
_NONFINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)


class _CsvSite(SampleSite):
    """Errors located by physical line and 1-based column (index and header name)."""

    noun = "column"

    def __init__(self, path: str, header: list[str], header_line: int,
                 rows: list[tuple[int, list[str]]]) -> None:
        super().__init__(path)
        self.header, self.header_line, self.rows = header, header_line, rows

    def error(self, problem: str, index: int | None = None) -> LogFormatError:
        if index is None:
            return LogFormatError(self.path, problem, self.header_line)
        return LogFormatError(self.path, problem, self.header_line, index + 1,
                              self.header[index])

    def place(self, index: int) -> str:
        return f" (column {index + 1})"

    def names_hint(self) -> str:
        return "; the header has " + ", ".join(self.header)

    def sample_error(self, problem: str, c: int, k: int) -> LogFormatError:
        return LogFormatError(self.path, problem, self.rows[k][0], c + 1, self.header[c])

    def ref(self, k: int) -> str:
        return f"line {self.rows[k][0]}"

    def text(self, c: int, k: int) -> str:
        return self.rows[k][1][c]


def read_log(path: str | Path, *, max_gap_s: float = DEFAULT_MAX_GAP_S,
             range_margin_deg: float = DEFAULT_RANGE_MARGIN_DEG,
             columns: Mapping[str, str] | None = None) -> RawLog:
    """Parse and validate a collective log (CSV; format and check order: ``docs/log_format.md``).

    ``max_gap_s`` [s] is the largest time step allowed, ``range_margin_deg`` [deg] how far
    outside the lever travel a sample may lie, ``columns`` a column mapping ``{field: header}``
    (:func:`~arm_bringup.logs.columns.check_columns`) for headers that differ from the standard
    names. Raises :class:`ParameterError` for bad limits and :class:`LogFormatError` (one line,
    the first problem found, naming the file) for a bad file or a mapping that does not fit it.
    """
    check_limits(max_gap_s, range_margin_deg)
    name = str(path)
    try:
        mapping = check_columns(columns)
    except ParameterError as exc:
        raise LogFormatError(name, str(exc)) from None
    data = read_file_bytes(path, "a CSV log")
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

    site = _CsvSite(name, header, header_line, rows)
    _check_header_names(site, header)
    choice = resolve_columns(header, site, mapping)
    used = choice.used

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
            raise site.sample_error(f"value {site.text(c, bad[0])!r} overflows a double (inf)",
                                    c, bad[0])
    if len(rows) < 2:
        raise LogFormatError(name, "only 1 data row: at least 2 samples are needed",
                             rows[0][0])
    return build_raw_log(site, header, choice, [values[:, j].copy() for j in range(len(used))],
                         max_gap_s=max_gap_s, range_margin_deg=range_margin_deg,
                         comments=tuple(comments), sha256=hashlib.sha256(data).hexdigest(),
                         source_format="csv")


def _check_header_names(site: _CsvSite, header: list[str]) -> None:
    """No empty and no duplicate names in a CSV header (any column, used or not)."""
    seen: dict[str, int] = {}
    for i, h in enumerate(header):
        if h == "":
            raise LogFormatError(site.path, "empty column name in the header", site.header_line,
                                 i + 1)
        if h in seen:
            raise site.error(f"duplicate column {h!r} (also column {seen[h] + 1})", i)
        seen[h] = i
