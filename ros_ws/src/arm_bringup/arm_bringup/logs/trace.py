"""The pre-processed collective trace: a log read, resampled, filtered and differentiated.

The one object the pipeline's inputs are built from (:mod:`arm_bringup.inputs` turns it into
``/inceptor/collective`` messages), so it carries, besides the signals in SI units, every
processing parameter and the file's provenance as ``str -> str`` metadata that goes into each
bag as is. ROS-free (numpy only). The pre-processing steps, in order, and what they do:
``docs/log_format.md`` ("Pre-processing (thesis 4.3.1)").
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..errors import LogFormatError, ParameterError
from .filters import (
    CUTOFF_HZ,
    DEFAULT_RATE_HZ,
    EDGE_PAD_S,
    FILTER_ORDER,
    CausalCollectiveFilter,
    butterworth_sos,
    resample_uniform,
    zero_phase_chain,
)
from .formats import read_log
from .validation import DEFAULT_MAX_GAP_S, DEFAULT_RANGE_MARGIN_DEG, LEVER_TRAVEL_DEG

__all__ = ["CollectiveTrace", "import_log", "preprocess"]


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
        """The uniform sampling rate of the trace [Hz] (from ``source``)."""
        return float(self.source["rate_hz"])


def preprocess(t: ArrayLike, angle: ArrayLike, rate_hz: float = DEFAULT_RATE_HZ,
               airframe_z: ArrayLike | None = None, *,
               zero_phase: bool = True, cutoff_hz: float = CUTOFF_HZ,
               order: int = FILTER_ORDER, filter_derivatives: bool = False) -> CollectiveTrace:
    """Resample, filter and differentiate raw samples (steps 2-5 of ``docs/log_format.md``).

    ``t`` strictly increasing [s], ``angle`` [rad], ``airframe_z`` [m] or None, ``rate_hz``
    the output grid's rate and ``cutoff_hz`` the low-pass cut-off [Hz]. The returned
    trace's ``source`` holds the processing parameters only (``import_log`` adds provenance).
    """
    sos = butterworth_sos(rate_hz, cutoff_hz, order)
    t = np.asarray(t, dtype=float)
    tg, ag = resample_uniform(t, angle, rate_hz)
    n = len(tg)
    if n < 3:
        raise ParameterError(f"the samples span {t[-1] - t[0]:.6g} s: fewer than 3 samples at "
                             f"{rate_hz:.6g} Hz, too short to differentiate")
    padlen = min(int(round(EDGE_PAD_S * rate_hz)), n - 1)
    if zero_phase:
        def chain(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return zero_phase_chain(x, sos, rate_hz, padlen, filter_derivatives)
        method = (f"zero-phase: scipy.signal.sosfiltfilt, odd padding of {padlen} samples "
                  f"({padlen / rate_hz:.6g} s) at each end")
    else:
        def chain(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


def import_log(csv_path: str | Path, rate_hz: float = DEFAULT_RATE_HZ, *, zero_phase: bool = True,
               cutoff_hz: float = CUTOFF_HZ, order: int = FILTER_ORDER,
               max_gap_s: float = DEFAULT_MAX_GAP_S,
               range_margin_deg: float = DEFAULT_RANGE_MARGIN_DEG,
               filter_derivatives: bool = False,
               columns: Mapping[str, str] | None = None) -> CollectiveTrace:
    """Read, validate and pre-process a collective log (CSV or MATLAB ``.mat``, by suffix)
    into a :class:`CollectiveTrace`.

    ``rate_hz`` [Hz] is the output grid, ``cutoff_hz`` [Hz] and ``order`` the low-pass,
    ``max_gap_s`` [s] and ``range_margin_deg`` [deg] the limits of :func:`read_log`,
    ``columns`` a column mapping ``{field: name in the file}`` (e.g.
    ``{"collective_percent": "COLL_POS"}``; :mod:`arm_bringup.logs.columns`). Every format
    goes through the same checks on the numbers and the same pre-processing.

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
    raw = read_log(csv_path, max_gap_s=max_gap_s, range_margin_deg=range_margin_deg,
                   columns=columns)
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
        "source_format": raw.source_format,
        "time_column": raw.time_column,
        "collective_column": raw.collective_column,
        "collective_field": raw.collective_field,
        "airframe_column": raw.airframe_column,
        "column_mapping": raw.column_mapping,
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
