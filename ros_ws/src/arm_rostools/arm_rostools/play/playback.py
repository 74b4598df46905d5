"""The play loop of ``ros2 bag play`` over an in-memory message list, ROS-free.

:class:`Playback` turns the messages of a :class:`~.source.PlaySource` into a wall-clock
schedule on a :class:`~.clock.PlaybackClock` (rate, start offset, delay, pause/resume, step,
loop) and calls ``publish`` for each one from the thread running :meth:`Playback.run`; the
node (:mod:`.node`) supplies the rclpy publishers and the services that call its control
methods. Keeping it free of rclpy lets the tests drive it on fake time, message by message.
Every scheduled publish records its lateness (:class:`JitterStats`) and hands it to a
:class:`~.lag.LagMonitor` (the warning when publishing falls behind the clock). The behaviour,
as rosbag2 Jazzy's player, is specified in ``docs/rostools/player.md``.
"""

from __future__ import annotations

import bisect
import math
import threading
from array import array
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import ParameterError
from .clock import NS_PER_S, PlaybackClock, check_rate
from .lag import DEFAULT_LAG_WARNING_S, LagMonitor
from .source import PlayMessage
from .timer import SpinTimer

__all__ = ["JitterStats", "PlayOptions", "Playback", "StepRequest", "jitter_stats"]


@dataclass
class PlayOptions:
    """Playback options, named and defaulted as rosbag2's ``PlayOptions``."""

    rate: float = 1.0
    loop: bool = False
    start_offset_s: float = 0.0
    delay_s: float = 0.0
    start_paused: bool = False

    def validate(self) -> None:
        check_rate(self.rate)
        for name in ("start_offset_s", "delay_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"{name[:-2]} must be a non-negative number of seconds, "
                                     f"got {value!r}")


@dataclass(frozen=True)
class JitterStats:
    """Lateness of scheduled publishes (actual - scheduled) [us]."""

    count: int
    p50_us: float
    p99_us: float
    max_us: float
    mean_us: float

    def __str__(self) -> str:
        if not self.count:
            return "no scheduled publishes"
        return (f"p50 {self.p50_us:.1f} us, p99 {self.p99_us:.1f} us, max {self.max_us:.1f} us "
                f"over {self.count} messages")


def jitter_stats(lateness_ns: Iterable[int]) -> JitterStats:
    """Percentiles (nearest rank) of lateness samples given in ns."""
    values = sorted(lateness_ns)
    n = len(values)
    if not n:
        return JitterStats(0, math.nan, math.nan, math.nan, math.nan)

    def pct(q: float) -> float:
        return values[min(n - 1, max(0, math.ceil(q * n) - 1))] / 1e3
    return JitterStats(n, pct(0.50), pct(0.99), values[-1] / 1e3, sum(values) / n / 1e3)


class StepRequest:
    """A pending ``play_next``: :meth:`wait` returns whether a message was published."""

    def __init__(self) -> None:
        self._done = threading.Event()
        self.published: PlayMessage | None = None

    def _finish(self, message: PlayMessage | None) -> None:
        self.published = message
        self._done.set()

    @property
    def done(self) -> bool:
        return self._done.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        self._done.wait(timeout)
        return self.published is not None


class Playback:
    """The play loop of ``ros2 bag play`` over an in-memory message list.

    ``messages`` must be in log-time order (:func:`~.source.load_source` sorts them).
    ``publish(message)`` is called from the thread running :meth:`run`;
    ``on_clock(bag_time_ns)``, if given, just before each publish
    (``clock_publish_on_topic_publish``). Control methods (pause, resume, toggle_paused,
    set_rate, play_next/request_step, stop) are thread-safe. ``timer`` supplies
    ``now()`` and ``wait_until(deadline, event)``; tests pass a fake one.
    ``on_lag_warning(line)`` is called from the play thread when a publish is more than
    ``lag_warning_s`` [s] behind the clock (rate-limited; :attr:`lag` has the statistics).
    """

    def __init__(self, messages: Sequence[PlayMessage], options: PlayOptions | None = None,
                 publish: Callable[[PlayMessage], Any] = lambda m: None, *,
                 start_time_ns: int | None = None, timer: Any = None,
                 on_clock: Callable[[int], Any] | None = None,
                 lag_warning_s: float = DEFAULT_LAG_WARNING_S,
                 on_lag_warning: Callable[[str], Any] | None = None) -> None:
        self.options = options or PlayOptions()
        self.options.validate()
        self._messages = list(messages)
        self._times = [m.log_time_ns for m in self._messages]
        if any(b < a for a, b in zip(self._times, self._times[1:])):
            raise ValueError("messages are not in log-time order")
        base = start_time_ns if start_time_ns is not None else (self._times[0] if self._times
                                                                else 0)
        self.bag_start_ns = int(base)
        self.end_time_ns = max(self.bag_start_ns, self._times[-1] if self._times else 0)
        self.starting_time_ns = int(base) + round(self.options.start_offset_s * NS_PER_S)
        self._first = bisect.bisect_left(self._times, self.starting_time_ns)
        self._publish = publish
        self._on_clock = on_clock
        self.timer = timer or SpinTimer()
        self.clock = PlaybackClock(self.starting_time_ns, self.options.rate,
                                   self.options.start_paused, now_ns=self.timer.now)
        self._lock = threading.Lock()
        self._wake = threading.Event()      # any state change: pause, resume, rate, step, stop
        self._stop = threading.Event()
        self._steps: list[StepRequest] = []
        self.published: Counter[str] = Counter()
        self.lateness_ns = array("q")
        self.lag = LagMonitor(self.clock, lag_warning_s, on_lag_warning)
        self.loops_started = 0
        #: the due time [steady ns] of the message the play thread waits for or publishes
        #: (None while paused or between messages), for :meth:`lag_ns` from other threads
        self._pending_due: int | None = None
        self.last_log_time_ns: int | None = None
        self.delaying = False
        self.started = threading.Event()
        self.finished = threading.Event()

    # ---- control (any thread)
    def pause(self) -> None:
        self.clock.pause()
        self._wake.set()

    def resume(self) -> None:
        self.clock.resume()
        self._wake.set()

    def toggle_paused(self) -> bool:
        """Toggle; returns the new paused state."""
        with self._lock:
            if self.clock.is_paused():
                self.clock.resume()
            else:
                self.clock.pause()
            self._wake.set()
            return self.clock.is_paused()

    def is_paused(self) -> bool:
        return self.clock.is_paused()

    def set_rate(self, rate: float) -> None:
        self.clock.set_rate(rate)
        self._wake.set()

    def request_step(self) -> StepRequest:
        """Ask the play thread to publish the next message now (only while paused)."""
        request = StepRequest()
        if not self.clock.is_paused() or self.finished.is_set():
            request._finish(None)
            return request
        with self._lock:
            self._steps.append(request)
        self._wake.set()
        return request

    def play_next(self, timeout: float | None = 5.0) -> bool:
        """rosbag2's PlayNext: publish the next message if paused; True if one was published."""
        return self.request_step().wait(timeout)

    def stop(self) -> None:
        self._stop.set()
        self._wake.set()

    @property
    def stopped(self) -> bool:
        return self._stop.is_set()

    def wait_for_stop(self, timeout: float | None) -> bool:
        """Block until :meth:`stop` or ``timeout`` [s]; True if stopped (for waits of the node
        that a stop must end at once, e.g. the subscriber wait)."""
        return self._stop.wait(timeout)

    def jitter(self) -> JitterStats:
        return jitter_stats(self.lateness_ns)

    def lag_ns(self) -> int:
        """How far publishing is behind the clock now [ns of wall time]: 0 while on time or
        paused, else since when the pending message was due (it grows while a publish
        blocks, which the per-publish lateness only shows once it returns)."""
        due = self._pending_due
        return max(0, self.timer.now() - due) if due is not None else 0

    # ---- the loop (one thread)
    def _take_step(self) -> StepRequest | None:
        with self._lock:
            return self._steps.pop(0) if self._steps else None

    def _fail_steps(self) -> None:
        while (step := self._take_step()) is not None:
            step._finish(None)

    def _wait_for(self, message: PlayMessage) -> tuple[str, int, StepRequest | None]:
        """Wait until ``message`` is due, a step asks for it, or stop."""
        while True:
            self._wake.clear()  # before reading the state: a change after this wakes us
            if self._stop.is_set():
                return "stop", 0, None
            step = self._take_step()
            if step is not None:
                if self.clock.is_paused():
                    return "step", 0, step
                step._finish(None)  # resumed meanwhile: rosbag2 refuses play_next when playing
                continue
            due = self.clock.steady_time_of(message.log_time_ns)
            self._pending_due = due
            if self.timer.wait_until(due, self._wake):
                return "due", due, None

    def _emit(self, message: PlayMessage) -> None:
        if self._on_clock is not None:
            self._on_clock(message.log_time_ns)
        self._publish(message)
        self._pending_due = None
        self.published[message.topic] += 1
        self.last_log_time_ns = message.log_time_ns

    def run(self) -> None:
        """Play until the end (or forever with ``loop``) or :meth:`stop`. Blocks."""
        delay_ns = round(self.options.delay_s * NS_PER_S)
        prepare = getattr(self.timer, "prepare_thread", None)
        if prepare is not None:
            prepare()
        self.started.set()
        try:
            while not self._stop.is_set():
                if delay_ns > 0:
                    self.delaying = True
                    self.timer.wait_until(self.timer.now() + delay_ns, self._stop)
                    self.delaying = False
                    if self._stop.is_set():
                        break
                self.clock.jump(self.starting_time_ns)
                self.loops_started += 1
                for i in range(self._first, len(self._messages)):
                    message = self._messages[i]
                    how, due, step = self._wait_for(message)
                    if how == "stop":
                        self._pending_due = None
                        break
                    if how == "due":
                        now = self.timer.now()
                        self.lateness_ns.append(now - due)
                        self.lag.observe(now, now - due, message.log_time_ns)
                        self._emit(message)
                    else:
                        self._emit(message)
                        self.clock.jump(message.log_time_ns)
                        step._finish(message)
                # At the end: while paused, do not return (rosbag2); steps find nothing.
                while not self._stop.is_set() and self.clock.is_paused():
                    self._wake.clear()
                    self._fail_steps()
                    if self._stop.is_set() or not self.clock.is_paused():
                        break
                    self.timer.wait_until(None, self._wake)
                self._fail_steps()
                if not self.options.loop:
                    break
        finally:
            self._pending_due = None
            self.delaying = False
            self.finished.set()
            self._fail_steps()
