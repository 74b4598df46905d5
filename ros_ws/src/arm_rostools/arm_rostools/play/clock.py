"""The playback clock: bag time driven by the steady clock, as rosbag2_cpp's
``TimeControllerClock``.

Rate, pause and jump all act on one clock so that every later due time follows from it: the
play loop (:mod:`.playback`) never accumulates sleeps, so a late message does not delay the
next ones (``docs/rostools/player.md``, "Timing"). ROS-free.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable

from ..errors import ParameterError

__all__ = ["NS_PER_S", "PlaybackClock", "check_rate"]

NS_PER_S = 1_000_000_000


def check_rate(rate: float) -> None:
    """Raise :class:`ParameterError` unless ``rate`` is a finite number > 0."""
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise ParameterError(f"rate must be a positive number, got {rate!r}")


class PlaybackClock:
    """Bag time driven by a steady clock: rosbag2_cpp's ``TimeControllerClock``.

    ``now() = ros_ref + (steady_now - steady_ref) * rate`` while running, ``ros_ref`` while
    paused. Every change (pause, resume, rate, jump) re-anchors the reference pair at the
    current instant, so the bag time is continuous except at a jump. Thread-safe.
    """

    def __init__(self, start_ns: int, rate: float = 1.0, paused: bool = False,
                 now_ns: Callable[[], int] = time.monotonic_ns) -> None:
        check_rate(rate)
        self._now = now_ns
        self._lock = threading.Lock()
        self._rate = float(rate)
        self._paused = bool(paused)
        self._steady_ref = now_ns()
        self._ros_ref = int(start_ns)

    def _ros_at(self, steady: int) -> int:
        if self._paused:
            return self._ros_ref
        return self._ros_ref + round((steady - self._steady_ref) * self._rate)

    def _reanchor(self) -> None:
        steady = self._now()
        self._ros_ref = self._ros_at(steady)
        self._steady_ref = steady

    def now(self) -> int:
        """Current bag time [ns]."""
        with self._lock:
            return self._ros_at(self._now())

    def steady_time_of(self, ros_ns: int) -> int | None:
        """Steady-clock instant [ns] at which the bag time reaches ``ros_ns``; None if paused."""
        with self._lock:
            if self._paused:
                return None
            return self._steady_ref + math.ceil((int(ros_ns) - self._ros_ref) / self._rate)

    @property
    def rate(self) -> float:
        return self._rate

    def set_rate(self, rate: float) -> None:
        check_rate(rate)
        with self._lock:
            self._reanchor()
            self._rate = float(rate)

    def is_paused(self) -> bool:
        return self._paused

    def pause(self) -> None:
        with self._lock:
            if not self._paused:
                self._reanchor()
                self._paused = True

    def resume(self) -> None:
        with self._lock:
            if self._paused:
                self._steady_ref = self._now()
                self._paused = False

    def jump(self, ros_ns: int) -> None:
        with self._lock:
            self._steady_ref = self._now()
            self._ros_ref = int(ros_ns)
