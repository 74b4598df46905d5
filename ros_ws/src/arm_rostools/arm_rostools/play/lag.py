"""How far publishing falls behind the playback clock, with a rate-limited warning. ROS-free.

The schedule is absolute (``docs/rostools/player.md``, "Timing"): a message published late
does not move the later ones, so when the subscribers or the machine cannot keep up with the
rate, the player publishes as fast as it can and its lag behind the bag clock grows. The only
sign used to be the jitter summary at the end; :class:`LagMonitor` warns while it happens
(one line, at most every :data:`LAG_WARNING_INTERVAL_S`), says by how much, suggests a rate
the playback did keep up with, and summarises the largest lag at the end.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from ..errors import ParameterError
from .clock import NS_PER_S, PlaybackClock
from .defaults import DEFAULT_LAG_WARNING_S

__all__ = ["DEFAULT_LAG_WARNING_S", "LAG_WARNING_INTERVAL_S", "LagMonitor"]

#: At most one lag warning per this much wall time [s].
LAG_WARNING_INTERVAL_S = 5.0


def _round_down(value: float, digits: int = 2) -> float:
    """``value`` > 0 rounded down to ``digits`` significant digits (a rate to suggest)."""
    scale = 10.0 ** (math.floor(math.log10(value)) - digits + 1)
    return math.floor(value / scale + 1e-9) * scale


def _duration(ns: int) -> str:
    s = ns / NS_PER_S
    return f"{s * 1e3:.1f} ms" if s < 1.0 else f"{s:.3f} s"


class LagMonitor:
    """Lag of every scheduled publish behind the bag clock ``clock`` (the play thread calls
    :meth:`observe`); a warning through ``warn(line)`` when it exceeds ``threshold_s`` [s]
    (0: never), at most every ``interval_s`` [s] of the timer's steady clock.

    While the lag stays above the threshold (an episode) the player publishes as fast as the
    subscribers let it, so the bag time it publishes per bag time of the clock, times the
    rate, is the rate they keep up with (pauses stop both). A rate clearly lower than the
    playback rate is suggested; a higher one means it is catching up (a stall, not a rate too
    high).
    """

    def __init__(self, clock: PlaybackClock, threshold_s: float = DEFAULT_LAG_WARNING_S,
                 warn: Callable[[str], Any] | None = None,
                 interval_s: float = LAG_WARNING_INTERVAL_S) -> None:
        if not (isinstance(threshold_s, (int, float)) and math.isfinite(threshold_s)
                and threshold_s >= 0):
            raise ParameterError(f"lag_warning_threshold must be a non-negative number of "
                                 f"seconds, got {threshold_s!r}")
        self._clock = clock
        self.threshold_s = float(threshold_s)
        self.threshold_ns = round(threshold_s * NS_PER_S)
        self.interval_ns = round(interval_s * NS_PER_S)
        self._warn = warn
        self.max_lag_ns = 0
        #: messages published more than the threshold late, and the warnings given
        self.late_messages = 0
        self.warnings = 0
        #: the rate the subscribers kept up with in the episode of the largest lag
        self.kept_up_rate: float | None = None
        self._last_warning_ns: int | None = None
        #: (bag clock, log time) [ns] at the start of the current episode
        self._anchor: tuple[int, int] | None = None
        self._episode_max_ns = 0

    def observe(self, now_ns: int, lag_ns: int, log_time_ns: int) -> None:
        """A scheduled publish at steady time ``now_ns`` [ns], ``lag_ns`` [ns] after it was
        due, of the message logged at ``log_time_ns`` [ns]."""
        if lag_ns > self.max_lag_ns:
            self.max_lag_ns = lag_ns
        if self.threshold_ns <= 0 or lag_ns <= self.threshold_ns:
            self._anchor = None
            return
        self.late_messages += 1
        clock_ns = self._clock.now()
        kept_up = None
        if self._anchor is None:
            self._anchor = (clock_ns, log_time_ns)
            self._episode_max_ns = 0
        else:
            scheduled = clock_ns - self._anchor[0]
            played = log_time_ns - self._anchor[1]
            if scheduled > 0 and played > 0:
                kept_up = self._clock.rate * played / scheduled
        self._episode_max_ns = max(self._episode_max_ns, lag_ns)
        if kept_up is not None and self._episode_max_ns >= self.max_lag_ns:
            self.kept_up_rate = kept_up
        if (self._last_warning_ns is not None
                and now_ns - self._last_warning_ns < self.interval_ns):
            return
        self._last_warning_ns = now_ns
        self.warnings += 1
        if self._warn is not None:
            self._warn(self.warning(lag_ns, kept_up))

    def advice(self, kept_up: float | None) -> str:
        """What to do about a lag, given the rate the subscribers keep up with (None: not
        measured yet)."""
        if kept_up is None:
            return "if it does not catch up, try a lower rate"
        if kept_up >= 0.9 * self._clock.rate:
            return "it is catching up: a stall rather than a rate too high"
        suggested = _round_down(kept_up)
        return f"they keep up with about rate {suggested:g}: try a lower rate, e.g. {suggested:g}"

    def warning(self, lag_ns: int, kept_up: float | None) -> str:
        """The warning line for a lag of ``lag_ns`` [ns of wall time]."""
        rate = self._clock.rate
        return (f"playback is {lag_ns / NS_PER_S:.2f} s behind its clock at rate {rate:.3g} "
                f"({lag_ns * rate / NS_PER_S:.2f} s of bag time; warning threshold "
                f"{self.threshold_s:g} s): the subscribers or the machine cannot keep up; "
                + self.advice(kept_up))

    def summary(self) -> str:
        """One line for the player's exit summary."""
        text = f"lag behind the clock: max {_duration(self.max_lag_ns)}"
        if self.threshold_ns <= 0:
            return text + " (warnings off)"
        if not self.late_messages:
            return text + f" (warning threshold {self.threshold_s:g} s)"
        return (text + f"; {self.late_messages} messages more than {self.threshold_s:g} s "
                f"late ({self.warnings} warnings); " + self.advice(self.kept_up_rate))
