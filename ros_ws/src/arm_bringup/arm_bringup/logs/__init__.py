"""Collective-lever logs: the CSV format, the thesis' filters and the pre-processed trace.

One module per job, so that the format, the signal processing and the trace can each be read
and tested alone: :mod:`.csv_format` (reading and strict validation), :mod:`.filters`
(resampling, zero-phase and causal low-pass), :mod:`.trace` (:class:`CollectiveTrace`,
:func:`preprocess`, :func:`import_log`); :mod:`.sample` writes the shipped synthetic log and is
not imported here (it is also a script: ``python -m arm_bringup.logs.sample``). ROS-free. The
behaviour (format, validation order, pre-processing, filtering at the edges) is specified in
``docs/log_format.md``.
"""

from __future__ import annotations

from .csv_format import (AIRFRAME_Z_COLUMN, COLLECTIVE_COLUMNS, DEFAULT_MAX_GAP_S,
                         DEFAULT_RANGE_MARGIN_DEG, LEVER_TRAVEL_DEG, REFERENCE_DEG, TIME_COLUMNS,
                         RawLog, deg_to_percent, percent_to_deg, read_log)
from .filters import (CUTOFF_HZ, DEFAULT_RATE_HZ, EDGE_PAD_S, FILTER_ORDER,
                      CausalCollectiveFilter, CausalLowPass, butterworth_gain, butterworth_sos,
                      resample_uniform)
from .trace import CollectiveTrace, import_log, preprocess

__all__ = [
    "AIRFRAME_Z_COLUMN", "COLLECTIVE_COLUMNS", "CUTOFF_HZ", "DEFAULT_MAX_GAP_S",
    "DEFAULT_RANGE_MARGIN_DEG", "DEFAULT_RATE_HZ", "EDGE_PAD_S", "FILTER_ORDER",
    "LEVER_TRAVEL_DEG", "REFERENCE_DEG", "TIME_COLUMNS",
    "CausalCollectiveFilter", "CausalLowPass", "CollectiveTrace", "RawLog",
    "butterworth_gain", "butterworth_sos", "deg_to_percent", "import_log", "percent_to_deg",
    "preprocess", "read_log", "resample_uniform",
]
