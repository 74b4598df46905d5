"""The player's status line: bag time, progress, rate, pause and lag, one line redrawn in place
on a terminal (``ros2 bag play``'s progress line, rosbag's ``[RUNNING]  Bag Time ...``).
ROS-free.

:func:`render_status` formats a :class:`PlayerStatus` (what the node reports); a
:class:`StatusLine` redraws it on a terminal at most ``hz`` times a second. Not on a terminal
(piped, a log file, inside ``arm run``) nothing is drawn: a line per redraw would fill the log,
and what matters there (lag warnings, the summary) is logged anyway.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TextIO

from .clock import NS_PER_S
from .defaults import DEFAULT_STATUS_HZ

__all__ = ["DEFAULT_STATUS_HZ", "PHASES", "PlayerStatus", "StatusLine", "render_status"]

#: The phases a status line shows, in the order a playback goes through them.
PHASES = ("WAITING",    # for subscribers (wait_for_subscribers)
          "DELAYED",    # the delay before a loop
          "RUNNING",
          "PAUSED",
          "ENDING",     # played; waiting for the subscribers' acknowledgements
          "DONE",
          "STOPPED")    # ended by ~/stop, SIGINT or SIGTERM


@dataclass(frozen=True)
class PlayerStatus:
    """What the status line shows; times in ns of bag (log) time unless named otherwise."""

    phase: str
    #: the bag clock: where playback is (or should be, when it lags)
    bag_time_ns: int
    #: the bag's start (its earliest message) and its length (last message - start)
    start_ns: int
    duration_ns: int
    rate: float
    #: how far publishing is behind the bag clock [ns of wall time]
    lag_ns: int = 0


def render_status(status: PlayerStatus) -> str:
    """``[RUNNING]  Bag Time 1700000012.345  Duration 12.35/60.00  Rate 5  Lag 0.00 s``
    (Bag Time: the bag clock [s]; Duration: bag seconds from the start / total; Lag: wall
    seconds behind the clock)."""
    duration = max(0, status.duration_ns)
    elapsed = min(max(status.bag_time_ns - status.start_ns, 0), duration)
    return (f"[{status.phase}]  Bag Time {status.bag_time_ns / NS_PER_S:.3f}  "
            f"Duration {elapsed / NS_PER_S:.2f}/{duration / NS_PER_S:.2f}  "
            f"Rate {status.rate:.3g}  Lag {max(0, status.lag_ns) / NS_PER_S:.2f} s")


def _is_terminal(stream: TextIO) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError, OSError):
        return False


class StatusLine:
    """A status line redrawn in place (``\\r``, erase to the end of the line) on ``out``.

    ``status()`` returns the current :class:`PlayerStatus`. :meth:`tick` redraws at most
    ``hz`` times a second, :meth:`draw` at once (after a key). :meth:`cleared` wraps other
    output to the same terminal (a log line): the line is erased first and redrawn at the
    next tick. :meth:`close` draws the last state and ends the line. :attr:`enabled` is false
    when ``out`` is not a terminal or ``hz`` is 0: then every method does nothing.
    ``now`` is the steady clock [s]; tests pass ``tty=True`` and a fake clock.
    """

    def __init__(self, out: TextIO, status: Callable[[], PlayerStatus],
                 hz: float = DEFAULT_STATUS_HZ, *, tty: bool | None = None,
                 now: Callable[[], float] = time.monotonic) -> None:
        self.out = out
        self._status = status
        self.enabled = (_is_terminal(out) if tty is None else tty) and hz > 0
        self.period_s = 1.0 / hz if hz > 0 else float("inf")
        self._now = now
        self._last: float | None = None
        self._shown = False
        self._lock = threading.RLock()  # cleared() may wrap a draw()

    def _width(self) -> int:
        try:
            columns = os.get_terminal_size(self.out.fileno()).columns
        except (AttributeError, ValueError, OSError):
            columns = 0
        return columns or 80  # a terminal that reports no size (a new pty): 80

    def _write(self, text: str) -> None:
        try:
            self.out.write(text)
            self.out.flush()
        except (OSError, ValueError):  # the terminal went away: stop drawing
            self.enabled = False

    def draw(self) -> None:
        """Redraw now."""
        if not self.enabled:
            return
        # the last column stays free: writing it makes some terminals wrap, and the next \r
        # would then redraw on a new line
        line = render_status(self._status())[:max(1, self._width() - 1)]
        with self._lock:
            self._last = self._now()
            self._write("\r" + line + "\x1b[K")
            self._shown = True

    def tick(self) -> None:
        """Redraw if the last redraw is at least one period old."""
        if self.enabled and (self._last is None or self._now() - self._last >= self.period_s):
            self.draw()

    @contextmanager
    def cleared(self) -> Iterator[None]:
        """Erase the line while the body writes to the terminal (a log line)."""
        with self._lock:
            if self.enabled and self._shown:
                self._write("\r\x1b[K")
                self._shown = False
                self._last = None  # redraw at the next tick
            yield

    def close(self) -> None:
        """Draw the final state and end the line, so that what follows starts below it."""
        if not self.enabled:
            return
        self.draw()
        with self._lock:
            self._write("\n")
            self._shown = False
        self.enabled = False
