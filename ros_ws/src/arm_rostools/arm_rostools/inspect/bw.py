"""What ``topic bw`` computes: the received bandwidth of a topic, as ros2cli (Jazzy)'s
``ROSTopicBandwidth`` does.

Over the last ``window`` messages: bytes per second = their total serialized size / (now - the
first one's receive time), and the mean, min and max message size; printed in B, KB or MB
(powers of 1000) by the size of the rate.
"""

from __future__ import annotations

import dataclasses

from ..errors import InspectError

#: ros2 topic bw's window (messages).
DEFAULT_BW_WINDOW = 100


@dataclasses.dataclass
class BwReport:
    """One ``topic bw`` report: rate [bytes/s], messages in the window, mean, min and max
    serialized size [bytes]."""

    bytes_per_s: float
    count: int
    mean: float
    min_size: int
    max_size: int

    def format(self) -> str:
        if self.bytes_per_s < 1000:
            unit, scale, digits = "B", 1.0, 0
        elif self.bytes_per_s < 1_000_000:
            unit, scale, digits = "KB", 1000.0, 2
        else:
            unit, scale, digits = "MB", 1_000_000.0, 2

        def text(value: float) -> str:
            return f"{value / scale:.{digits}f} {unit}"

        return (f"{text(self.bytes_per_s)}/s from {self.count} messages\n\tMessage size mean: "
                f"{text(self.mean)} min: {text(self.min_size)} max: {text(self.max_size)}")


class BwStats:
    """Receive times [ns, monotonic] and sizes [bytes] of the last ``window`` messages."""

    def __init__(self, window: int = DEFAULT_BW_WINDOW) -> None:
        if window <= 0:
            raise InspectError(f"window must be a positive number of messages, got {window}")
        self.window = int(window)
        self.times: list[int] = []
        self.sizes: list[int] = []

    def add(self, t_ns: int, size: int) -> None:
        self.times.append(int(t_ns))
        self.sizes.append(int(size))
        if len(self.times) > self.window:
            self.times.pop(0)
            self.sizes.pop(0)

    def report(self, now_ns: int) -> BwReport | None:
        """The report at ``now_ns`` (None before two messages, or if the clock went back)."""
        if len(self.times) < 2 or now_ns <= self.times[0]:
            return None
        total = sum(self.sizes)
        n = len(self.sizes)
        return BwReport(total / ((now_ns - self.times[0]) * 1e-9), n, total / n,
                        min(self.sizes), max(self.sizes))
