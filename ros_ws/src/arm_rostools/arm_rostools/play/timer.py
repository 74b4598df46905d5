"""Precise wall-clock waits for the play thread: sleep, then a short spin, never early.

A timed ``Event.wait`` on Linux oversleeps by the timer slack (50 us by default) plus the
scheduler's wake-up latency (hundreds of us on a loaded machine), so a player that only sleeps
publishes every 1 kHz message late by about that much. :class:`SpinTimer` sleeps until
``spin_ns`` before the due time and spin-waits the rest on the monotonic clock;
:func:`reduce_timer_slack` removes the slack. Measurements: ``docs/rostools/player.md``
("Timing") and ``bench/bench_player.py``. ROS-free.
"""

from __future__ import annotations

import sys
import threading
import time
from array import array
from collections.abc import Callable

__all__ = ["DEFAULT_SPIN_US", "SpinTimer", "reduce_timer_slack"]

#: Default spin-wait before a due time [us] (bench/bench_player.py: about the 99th percentile
#: of the oversleep of a timed wait on the shared 2-core development VM).
DEFAULT_SPIN_US = 300.0


def reduce_timer_slack() -> bool:
    """Set the calling thread's timer slack to 1 ns (Linux ``PR_SET_TIMERSLACK``; the default
    50 us is added to every timed sleep). Best effort: False where unsupported."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(29, 1, 0, 0, 0) == 0  # PR_SET_TIMERSLACK
    except (OSError, AttributeError):
        return False


class SpinTimer:
    """Wall-clock waits: ``Event.wait`` until ``spin_ns`` before the deadline, then a spin on
    the monotonic clock. Never returns before the deadline (unless woken).

    ``spin_ns=None`` adapts the spin to the machine: it is the 99th percentile of
    the observed oversleep of the last :attr:`WINDOW` timed waits plus :attr:`MARGIN_NS`,
    within [:attr:`MIN_SPIN_NS`, :attr:`MAX_SPIN_NS`], so that about 1 % of publishes are late
    by the wake-up latency tail and the CPU spent spinning stays as small as that allows.
    """

    WINDOW = 512
    MIN_SPIN_NS = 50_000
    MAX_SPIN_NS = 500_000
    MARGIN_NS = 30_000
    INITIAL_SPIN_NS = 300_000

    def __init__(self, spin_ns: int | None = None,
                 now_ns: Callable[[], int] = time.monotonic_ns) -> None:
        self.adaptive = spin_ns is None
        self.spin_ns = self.INITIAL_SPIN_NS if spin_ns is None else max(0, int(spin_ns))
        self.now = now_ns
        self._oversleep = array("q")
        self._next = 0
        self._samples = 0

    def prepare_thread(self) -> None:
        """Called from the waiting thread before its first wait."""
        reduce_timer_slack()

    def _learn(self, oversleep_ns: int) -> None:
        if len(self._oversleep) < self.WINDOW:
            self._oversleep.append(oversleep_ns)
        else:
            self._oversleep[self._next] = oversleep_ns
            self._next = (self._next + 1) % self.WINDOW
        self._samples += 1
        if self._samples % 64 == 0 or self._samples == 16:
            ordered = sorted(self._oversleep)
            q99 = ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]
            self.spin_ns = min(self.MAX_SPIN_NS, max(self.MIN_SPIN_NS, q99 + self.MARGIN_NS))

    def wait_until(self, deadline_ns: int | None, wake: threading.Event) -> bool:
        """Wait until ``deadline_ns`` (True) or until ``wake`` is set (False, at once).
        ``None`` waits for ``wake`` only."""
        if deadline_ns is None:
            wake.wait()
            return False
        now = self.now
        while True:
            if wake.is_set():
                return False
            t = now()
            remaining = deadline_ns - t
            if remaining <= 0:
                return True
            if remaining > self.spin_ns:
                target = deadline_ns - self.spin_ns
                if not wake.wait((target - t) * 1e-9) and self.adaptive:
                    self._learn(max(0, now() - target))
                continue
            while now() < deadline_ns:
                if wake.is_set():
                    return False
            return True
