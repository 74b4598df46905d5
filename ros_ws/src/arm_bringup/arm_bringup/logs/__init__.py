"""Collective-lever logs: the CSV and MATLAB formats, the thesis' filters and the trace.

One module per job, so that the formats, the signal processing and the trace can each be read
and tested alone: :mod:`.columns` (the column names and the user's column mapping, for every
format), :mod:`.validation` (the checks on the numbers every format shares, :class:`RawLog`),
:mod:`.csv_format` and :mod:`.mat_format` (reading a CSV / a ``.mat`` v4-v7.3 file),
:mod:`.formats` (which reader a file gets), :mod:`.filters`
(resampling, zero-phase and causal low-pass), :mod:`.trace` (:class:`CollectiveTrace`,
:func:`preprocess`, :func:`import_log`); :mod:`.sample` writes the shipped synthetic log and is
not imported here (it is also a script: ``python -m arm_bringup.logs.sample``). ROS-free. The
behaviour (format, validation order, pre-processing, filtering at the edges) is specified in
``docs/log_format.md``.
"""

from __future__ import annotations

import importlib
from typing import Any

from .columns import (
    AIRFRAME_Z_COLUMN,
    COLLECTIVE_COLUMNS,
    FIELDS,
    TIME_COLUMNS,
    check_columns,
    parse_column_spec,
)

#: The other modules' names, imported on first use (module ``__getattr__``): the readers and
#: filters import numpy and scipy, which a command line that only names the columns (``arm
#: process --help``) must not pay for.
_LAZY = {
    **dict.fromkeys(("LOG_SUFFIXES", "is_log_file", "read_log"), "formats"),
    **dict.fromkeys(("DEFAULT_MAX_GAP_S", "DEFAULT_RANGE_MARGIN_DEG", "LEVER_TRAVEL_DEG",
                     "REFERENCE_DEG", "RawLog", "deg_to_percent", "percent_to_deg"),
                    "validation"),
    **dict.fromkeys(("CUTOFF_HZ", "DEFAULT_RATE_HZ", "EDGE_PAD_S", "FILTER_ORDER",
                     "CausalCollectiveFilter", "CausalLowPass", "butterworth_gain",
                     "butterworth_sos", "resample_uniform"), "filters"),
    **dict.fromkeys(("CollectiveTrace", "import_log", "preprocess"), "trace"),
}

__all__ = [
    "AIRFRAME_Z_COLUMN", "COLLECTIVE_COLUMNS", "CUTOFF_HZ", "DEFAULT_MAX_GAP_S",
    "DEFAULT_RANGE_MARGIN_DEG", "DEFAULT_RATE_HZ", "EDGE_PAD_S", "FIELDS", "FILTER_ORDER",
    "LEVER_TRAVEL_DEG", "LOG_SUFFIXES", "REFERENCE_DEG", "TIME_COLUMNS",
    "CausalCollectiveFilter", "CausalLowPass", "CollectiveTrace", "RawLog",
    "butterworth_gain", "butterworth_sos", "check_columns", "deg_to_percent", "import_log",
    "is_log_file", "parse_column_spec", "percent_to_deg", "preprocess", "read_log",
    "resample_uniform",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
