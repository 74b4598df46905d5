"""What ``topic hz`` computes: receive-rate statistics with ros2's windowing and pacing.

Mean, min, max and population standard deviation of the intervals between the receive
times of the last ``window`` messages; rate = 1 / mean interval; a report at most once per
second of message time (ros2cli Jazzy's ``ROSTopicHz``).
"""

from __future__ import annotations

import dataclasses
import math

from ..errors import InspectError

DEFAULT_WINDOW_SIZE = 10000


@dataclasses.dataclass
class HzReport:
    """One ``topic hz`` report: rate (Hz), min/max/std dev of the intervals (s), window."""

    rate: float
    min_delta: float
    max_delta: float
    std_dev: float
    window: int

    def format(self) -> str:
        return (f"average rate: {self.rate:.3f}\n\tmin: {self.min_delta:.3f}s max: "
                f"{self.max_delta:.3f}s std dev: {self.std_dev:.5f}s window: {self.window}")


class HzStats:
    """Receive-time statistics of one topic, with ros2's windowing and report pacing: a report
    at most once per second of message time, the first one second after the first interval."""

    def __init__(self, window: int = DEFAULT_WINDOW_SIZE) -> None:
        if window <= 0:
            raise InspectError(f"window must be a positive number of messages, got {window}")
        self.window = int(window)
        self.times: list[int] = []
        self._t0 = -1
        self._tn = 0
        self._last_printed = 0

    def add(self, t_ns: int) -> None:
        """A message received at ``t_ns`` (nanoseconds, monotonic)."""
        if self._t0 < 0 or self._t0 > t_ns:
            self._t0 = t_ns
            self._tn = t_ns
            self.times = []
            return
        self.times.append(t_ns - self._tn)
        self._tn = t_ns
        if len(self.times) > self.window:
            self.times.pop(0)

    def stats(self) -> HzReport | None:
        """Statistics of the current window (None before the second message)."""
        n = len(self.times)
        if not n:
            return None
        mean = sum(self.times) / n
        rate = 1.0 / mean if mean > 0 else 0.0
        std = math.sqrt(sum((x - mean) ** 2 for x in self.times) / n)
        return HzReport(rate * 1e9, min(self.times) * 1e-9, max(self.times) * 1e-9,
                        std * 1e-9, n)

    def report(self) -> HzReport | None:
        """A report when one is due (ros2's pacing), else None."""
        if not self.times:
            return None
        if self._last_printed == 0:
            self._last_printed = self._tn
            return None
        if self._tn < self._last_printed + 1_000_000_000:
            return None
        self._last_printed = self._tn
        return self.stats()
