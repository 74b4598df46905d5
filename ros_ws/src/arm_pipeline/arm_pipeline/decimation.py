r"""Sample-time decimation: which samples carry an output published below the input rate.

The markers and the periodic diagnostics are published at a few hertz of *sample* time,
picked by the samples' stamps and never by the wall clock, so a live run and a batch run of
the same input pick the same samples (and their bags hold the same bytes).
"""

from __future__ import annotations


class Decimator:
    r"""Picks the first sample, then the first sample at least one period after the last one
    picked.

    With stamps :math:`t_0 < t_1 < \dots` and period :math:`T`, sample :math:`k` is picked iff
    :math:`k = 0` or :math:`t_k \ge t_j + T`, :math:`j` the last sample picked. The period
    runs from the last picked sample, not from a fixed origin: at 1 kHz and T = 1/30 s every
    34th sample is picked (29.4 Hz), and a gap in the input delays the picks after it rather
    than bunching them. :math:`T \le 0` picks every sample.

    Args:
        period_ns: T [ns].
    """

    def __init__(self, period_ns: int) -> None:
        self.period_ns = int(period_ns)
        self._next_ns: int | None = None

    @classmethod
    def at_rate(cls, rate_hz: float) -> Decimator:
        """The decimator of ``rate_hz`` [Hz of sample time], T = 1/rate rounded to the
        nanosecond; a rate <= 0 picks every sample."""
        return cls(int(round(1e9 / rate_hz)) if rate_hz > 0 else 0)

    def take(self, stamp_ns: int) -> bool:
        """Whether the sample at ``stamp_ns`` [ns] is picked (call once per sample, in stamp
        order; a picked sample starts the next period)."""
        if self._next_ns is not None and stamp_ns < self._next_ns:
            return False
        self._next_ns = stamp_ns + self.period_ns
        return True


__all__ = ["Decimator"]
