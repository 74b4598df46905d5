"""Trace player: ``ros2 bag play`` (Jazzy) for our bags and for collective-lever CSV logs.

Two layers, as everywhere in the project:

- a ROS-free core: :class:`PlaybackClock` (rosbag2_cpp's ``TimeControllerClock``: bag time
  driven by the steady clock, with rate, pause and jump), :class:`Playback` (the play loop:
  a message list -> a wall-clock schedule, honouring rate, start offset, delay, pause/resume,
  step, loop), :class:`SpinTimer` (sleep, then a short spin-wait, never early), QoS adaptation
  (:func:`adapt_qos`) and input loading (:func:`load_source`: a bag directory, a bare ``.mcap``
  or a ``.csv`` log imported on the fly);
- :class:`TracePlayer`, an rclpy node that publishes the recorded serialized bytes, unchanged,
  from a dedicated thread, and :func:`main` (``python -m arm_rostools.player --ros-args -p
  bag:=BAG``; ``arm play`` in :mod:`arm_rostools.cli.play` runs the same node).

Behaviour (as ``ros2 bag play``, Jazzy)
---------------------------------------
- Messages are published in log-time (receive-time) order. Message *k* is due when the bag time
  of the playback clock reaches its log time; the clock starts at the bag's start time (the
  earliest message of the whole bag, also with a topic filter) plus ``start_offset`` and runs at
  ``rate`` times the steady clock. The schedule is absolute: a late message does not delay the
  following ones (no drift), a hiccup is followed by a catch-up burst, nothing is skipped.
- ``start_offset`` [s]: messages logged before start + offset are not played; the next one is
  due ``(t - start - offset) / rate`` after the start.
- ``delay`` [s]: a plain sleep before playing, before each loop iteration (as rosbag2).
- ``loop``: at the end, jump back to start + offset and play again, until stopped.
- ``start_paused``; pause freezes the bag clock, resume continues from where it froze, so every
  later message is shifted by the paused wall time. ``play_next`` (only while paused) publishes
  the next message at once and moves the bag clock to its log time. While paused at the end of
  the bag the player does not finish (as rosbag2): it waits for resume or stop.
- ``/clock`` (rosgraph_msgs/Clock, QoS as rclcpp's ``ClockQoS``: keep-last 1, best effort):
  ``clock_publish_frequency`` > 0 publishes the bag clock at that rate (``--clock [HZ]``, 40 Hz
  when given without a value, like rosbag2), also while paused; ``clock_publish_on_topic_publish``
  publishes the message's log time just before every played message (rosbag2's
  ``--clock-topics-all``), which is what a sim-time recorder needs to log each sample at its
  sample time. /clock starts when playback starts (after the subscriber wait), so it never
  jumps backwards at the start (rosbag2 starts its clock at construction).
- ``topics``: play only these; a topic that is not in the input is an error (rosbag2 only warns).
- ``wait_for_subscribers`` N (default 0 = off; not in rosbag2): before playing, wait until every
  played topic has at least N matched subscriptions, for at most
  ``wait_for_subscribers_timeout`` s (then exit code 1, nothing published), so that a recorder
  started at the same time misses nothing.
- At the end the player waits until every reliable publisher's data is acknowledged
  (``Publisher.wait_for_all_acked``, at most ``wait_acked_timeout`` s; rosbag2's
  ``--wait-for-all-acked``, here always on), prints what it published per topic and the
  publish-time jitter, and exits 0. SIGINT/SIGTERM stop playback cleanly (same summary, exit 0).

QoS: from the recorded ``offered_qos_profiles`` as rosbag2's ``adapt_offer_to_recorded_offers``
(the recorded profile when all publishers offered effectively the same one, else rclcpp's
default reliable/volatile), with one deliberate difference: rosbag2 then resets the history to
keep-last 10, we keep the recorded history and depth (at least 10), because a replayed 1 kHz
topic with depth 10 loses samples whenever a subscriber stalls for 10 ms, and the pipeline's
recorded QoS already is "reliable, large depth". Overrides: ``qos_reliable`` (force reliable),
``qos_depth`` N > 0 (keep-last N), ``qos_keep_all``. A CSV log played directly is offered what
``arm import-log`` records for it (:data:`arm_bringup.process.PIPELINE_QOS`: reliable, volatile,
keep-last 100000), so playing a log and playing its imported bag are the same.

Timing: the publishing thread sets its timer slack to 1 ns, waits with ``Event.wait`` until
``spin_threshold_us`` (default 300 us; 0 = adapt it to the measured oversleep) before the due
time, then spin-waits on the monotonic clock (never early). :func:`run_player` lowers the
interpreter's GIL switch interval (:data:`SWITCH_INTERVAL_S`) so the executor thread cannot hold
the publishing thread off for CPython's default 5 ms, and spins the executor with a long
timeout (few wake-ups competing for the GIL). Every scheduled publish records its lateness
(publish call - scheduled time); :meth:`Playback.jitter` summarises it and the exit summary
prints it (steps are not scheduled and not counted). ``bench/bench_player.py`` measured at
1 kHz on the shared 2-core development VM (load about 1): p50 about 1 us, p99 110-280 us, at
about 30 % of a core, against p50 about 100 us, p99 320-400 us for a sleep-until-due loop in
the same run (ratios about 90-100x and 1.4-3x); the tail follows the machine's load.

Throughput and loss: unthrottled (any rate high enough that every message is already due) the
player publishes 30-50k messages/s to our recorder (about 100k/s with no subscriber). Whether a
fast replay is lossless depends on the offered history, not on the rate as such: with the recorded
keep-last 1000 a reliable writer can overwrite a sample the subscriber never received once it is
more than 1000 samples ahead of the acknowledgements; measured with our recorder on 1 kHz
collective bags, rate 10 was lossless in every trial, rates 20-50 lost single messages in some
trials, unthrottled replay up to a few percent. With ``qos_keep_all`` the writer keeps every
unacknowledged sample and ``publish`` blocks (Fast DDS: 100 ms, then an error the player retries,
counting the retries), i.e. flow control: lossless at any rate. Bags written by ``arm import-log``
record keep-last 100000 (the pipeline QoS), which holds a whole 60 s trace, so they replay
losslessly unthrottled with the defaults. The fastest lossless rate is therefore unthrottled (rate
1000 in ``tests/test_player.py``: 10 001 messages in about 0.2 s; the 60 s sample in 1.3-2.1 s,
30-45x real time).

Services (std_srvs only: the project builds no interface packages) and rosbag2_interfaces
------------------------------------------------------------------------------------------
======================  =========================  ==============================================
ours (``~/`` = node)    type                       rosbag2_interfaces (``/rosbag2_player/...``)
======================  =========================  ==============================================
``~/pause``             std_srvs/Trigger           Pause (``success`` always true, as rosbag2)
``~/resume``            std_srvs/Trigger           Resume
``~/toggle_paused``     std_srvs/Trigger           TogglePaused (``message``: the new state)
``~/is_paused``         std_srvs/Trigger           IsPaused: ``success`` = ``paused``;
                                                   ``message`` = "paused" or "playing"
``~/play_next``         std_srvs/Trigger           PlayNext: ``success`` = a message was
                                                   published (false when not paused or at the
                                                   end), ``message`` = its topic and log time
``~/stop``              std_srvs/Trigger           Stop (ends playback, also a loop)
parameter ``rate``      rcl_interfaces/SetParame-  SetRate / GetRate: no std_srvs type carries a
                        ters / GetParameters       float, so the rate is the node's dynamic
                                                   parameter ``rate`` (``~/set_parameters``,
                                                   rejected unless > 0; applied at once from
                                                   the current bag time, like SetRate)
(none)                                             Burst (``uint64 num_messages``), Seek
                                                   (``builtin_interfaces/Time``) and Play (with
                                                   options): no std type carries their
                                                   arguments; not provided
======================  =========================  ==============================================

Limits: the played messages are held in memory (rosbag2 streams with a read-ahead queue);
fine for our traces (a 60 s, 1 kHz collective bag is about 10 MB).
"""

from __future__ import annotations

import bisect
import importlib
import math
import signal
import sys
import threading
import time
from array import array
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

from rclpy.node import Node

from .bags import BagReader
from .bags import qos as bag_qos
from .bags.errors import BagError, BagMissingError, UnknownTopicError
from .errors import ParameterError, RosToolsError

__all__ = [
    "DEFAULT_CLOCK_HZ", "DEFAULT_NODE_NAME", "SWITCH_INTERVAL_S",
    "JitterStats", "PlayMessage", "PlayOptions", "PlaySource", "Playback", "PlaybackClock",
    "PlayerError", "SpinTimer", "StepRequest", "TopicInfo", "TracePlayer", "adapt_qos",
    "load_source", "main", "run_player",
]

NS_PER_S = 1_000_000_000
DEFAULT_NODE_NAME = "trace_player"
#: ``--clock`` without a value (rosbag2's default).
DEFAULT_CLOCK_HZ = 40.0
#: Default spin-wait before a due time [us] (bench/bench_player.py: about the 99th percentile
#: of the oversleep of a timed wait on the shared 2-core development VM).
DEFAULT_SPIN_US = 300.0
#: GIL switch interval of the player process [s] (CPython's default is 5 ms).
SWITCH_INTERVAL_S = 0.0001
#: How long a blocked publish (keep-all history full) is retried before playback fails [s].
PUBLISH_RETRY_LIMIT_S = 30.0
#: rosbag2_cpp's default history depth (rmw_qos_profile_default).
ROSBAG2_DEFAULT_DEPTH = 10


class PlayerError(RosToolsError):
    """Bad input for the player (unknown type, bad option); ``str`` is one line."""


class SubscriberWaitTimeout(PlayerError):
    """``wait_for_subscribers`` was not satisfied in time (a runtime failure: exit code 1)."""


# --------------------------------------------------------------------------- input

@dataclass(frozen=True)
class PlayMessage:
    """One message to play: topic, serialized CDR bytes, log (receive) time [ns]."""

    topic: str
    data: bytes
    log_time_ns: int


@dataclass(frozen=True)
class TopicInfo:
    """A played topic: name, type ``pkg/msg/Type``, offered QoS profiles (v9 dicts)."""

    name: str
    type: str
    offered_qos_profiles: tuple = ()
    message_count: int = 0


@dataclass
class PlaySource:
    """What :func:`load_source` read: the played topics, their messages in log-time order, and
    the start time of the whole input (rosbag2's ``starting_time``)."""

    path: str
    topics: list[TopicInfo]
    messages: list[PlayMessage]
    start_time_ns: int
    all_topics: list[str] = field(default_factory=list)


#: Entry-point group of loaders for inputs that are not bags, by file suffix (``csv = pkg.mod:fn``).
#: A loader is called ``fn(path, shown, wanted_topics, import_rate_hz) -> PlaySource`` and raises
#: an :class:`~arm_rostools.errors.InputFormatError` for a malformed file.
SOURCE_LOADERS_GROUP = "arm_rostools.play_sources"


def source_loader(suffix: str) -> Callable[..., "PlaySource"] | None:
    """The registered loader for files ending in ``.suffix`` (None: none installed)."""
    import importlib.metadata

    for ep in importlib.metadata.entry_points(group=SOURCE_LOADERS_GROUP):
        if ep.name == suffix.lower():
            return ep.load()
    return None


def load_source(path, topics: Sequence[str] | None = None,
                import_rate_hz: float = 1000.0) -> PlaySource:
    """Read what to play from a bag directory, a bare ``.mcap``, or a file a registered loader
    reads (:data:`SOURCE_LOADERS_GROUP`; arm_bringup registers collective-lever ``.csv`` logs).

    ``topics`` (None or empty: all) are checked against the input: an unknown topic raises
    :class:`arm_rostools.bags.errors.UnknownTopicError`. A missing or corrupt bag raises the
    bag library's :class:`BagError`; a malformed file of a loader an
    :class:`~arm_rostools.errors.InputFormatError`.
    """
    p = Path(path)
    if not p.exists():
        raise BagMissingError(path, "no such file or directory")
    wanted = list(dict.fromkeys(topics or []))
    if p.is_file() and p.suffix.lower() != ".mcap":
        loader = source_loader(p.suffix.lstrip("."))
        if loader is not None:
            return loader(p, str(path), wanted, import_rate_hz)
    return _load_bag(str(path), wanted)


def check_topics(path: str, wanted: list[str], known: list[str]) -> None:
    """Raise :class:`UnknownTopicError` for a wanted topic that is not among ``known``."""
    for topic in wanted:
        if topic not in known:
            raise UnknownTopicError(path, topic, sorted(known))


def _load_bag(path: str, wanted: list[str]) -> PlaySource:
    with BagReader(path) as reader:
        infos = {t.name: t for t in reader.topics}
        check_topics(path, wanted, list(infos))
        selected = wanted or list(infos)
        messages = [PlayMessage(m.topic, bytes(m.data), int(m.log_time_ns))
                    for m in reader.messages(topics=selected)]
        start = reader.start_ns  # the whole bag's start (rosbag2's starting_time)
    topics = [TopicInfo(name, infos[name].type,
                        tuple(bag_qos.parse_profiles(infos[name].offered_qos_profiles or [])),
                        int(infos[name].count)) for name in selected]
    messages.sort(key=lambda m: m.log_time_ns)  # stable: equal times keep the file order
    if start is None:
        start = messages[0].log_time_ns if messages else 0
    return PlaySource(path, topics, messages, int(start), list(infos))


# --------------------------------------------------------------------------- QoS

def adapt_qos(profiles: Sequence[dict], *, reliable: bool = False, depth: int = 0,
              keep_all: bool = False) -> dict:
    """The profile to offer for a topic recorded with ``profiles`` (v9 dicts).

    rosbag2's ``adapt_offer_to_recorded_offers`` (see the module docstring for the one
    difference: the recorded history/depth are kept, depth at least 10), then the overrides.
    Returns a v9 profile dict.
    """
    default = bag_qos.make_profile(depth=ROSBAG2_DEFAULT_DEPTH)
    keys = ("reliability", "durability", "deadline", "liveliness", "liveliness_lease_duration")
    if profiles and all(all(p[k] == profiles[0][k] for k in keys) for p in profiles):
        out = dict(profiles[0])
        if out["history"] != "keep_all":
            out["history"] = "keep_last"
            out["depth"] = max(int(out["depth"]), ROSBAG2_DEFAULT_DEPTH)
    else:
        out = default
    if reliable:
        out["reliability"] = "reliable"
    if keep_all:
        out["history"] = "keep_all"
    elif depth > 0:
        out["history"] = "keep_last"
        out["depth"] = int(depth)
    return out


# --------------------------------------------------------------------------- clock and timer

class PlaybackClock:
    """Bag time driven by a steady clock: rosbag2_cpp's ``TimeControllerClock``.

    ``now() = ros_ref + (steady_now - steady_ref) * rate`` while running, ``ros_ref`` while
    paused. Every change (pause, resume, rate, jump) re-anchors the reference pair at the
    current instant, so the bag time is continuous except at a jump. Thread-safe.
    """

    def __init__(self, start_ns: int, rate: float = 1.0, paused: bool = False,
                 now_ns: Callable[[], int] = time.monotonic_ns) -> None:
        _check_rate(rate)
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
        _check_rate(rate)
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


def _check_rate(rate: float) -> None:
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise ParameterError(f"rate must be a positive number, got {rate!r}")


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


# --------------------------------------------------------------------------- the play loop

@dataclass
class PlayOptions:
    """Playback options, named and defaulted as rosbag2's ``PlayOptions``."""

    rate: float = 1.0
    loop: bool = False
    start_offset_s: float = 0.0
    delay_s: float = 0.0
    start_paused: bool = False

    def validate(self) -> None:
        _check_rate(self.rate)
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

    ``messages`` must be in log-time order (:func:`load_source` sorts them). ``publish(message)``
    is called from the thread running :meth:`run`; ``on_clock(bag_time_ns)``, if given, just
    before each publish (``clock_publish_on_topic_publish``). Control methods (pause, resume,
    toggle_paused, set_rate, play_next/request_step, stop) are thread-safe. ``timer`` supplies
    ``now()`` and ``wait_until(deadline, event)``; tests pass a fake one.
    """

    def __init__(self, messages: Sequence[PlayMessage], options: PlayOptions | None = None,
                 publish: Callable[[PlayMessage], Any] = lambda m: None, *,
                 start_time_ns: int | None = None, timer: Any = None,
                 on_clock: Callable[[int], Any] | None = None) -> None:
        self.options = options or PlayOptions()
        self.options.validate()
        self._messages = list(messages)
        self._times = [m.log_time_ns for m in self._messages]
        if any(b < a for a, b in zip(self._times, self._times[1:])):
            raise ValueError("messages are not in log-time order")
        base = start_time_ns if start_time_ns is not None else (self._times[0] if self._times
                                                                else 0)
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
        self.loops_started = 0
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

    def jitter(self) -> JitterStats:
        return jitter_stats(self.lateness_ns)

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
            if self.timer.wait_until(due, self._wake):
                return "due", due, None

    def _emit(self, message: PlayMessage) -> None:
        if self._on_clock is not None:
            self._on_clock(message.log_time_ns)
        self._publish(message)
        self.published[message.topic] += 1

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
                    self.timer.wait_until(self.timer.now() + delay_ns, self._stop)
                    if self._stop.is_set():
                        break
                self.clock.jump(self.starting_time_ns)
                self.loops_started += 1
                for i in range(self._first, len(self._messages)):
                    message = self._messages[i]
                    how, due, step = self._wait_for(message)
                    if how == "stop":
                        break
                    if how == "due":
                        self.lateness_ns.append(self.timer.now() - due)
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
            self.finished.set()
            self._fail_steps()


# --------------------------------------------------------------------------- the node

def _coerce(name: str, value: Any, default: Any) -> Any:
    """A parameter value as the type of its default (``-p rate:=2`` is a float rate)."""
    try:
        if value is None:
            return default
        if isinstance(default, bool):
            if isinstance(value, bool):
                return value
        elif isinstance(default, int):
            if isinstance(value, int) and not isinstance(value, bool):
                return value
        elif isinstance(default, float):
            if isinstance(value, (int, float)) and not isinstance(value, bool):
                return float(value)
        elif isinstance(default, str):
            if isinstance(value, str):
                return value
        elif isinstance(default, list):
            if isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value):
                return list(value)
            if isinstance(value, str):  # a single topic
                return [value]
    except (TypeError, ValueError):
        pass
    raise ParameterError(f"parameter '{name}': {value!r} is not a {type(default).__name__}")


def _message_class(type_name: str, topic: str):
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise PlayerError(f"{topic}: malformed message type '{type_name}'")
    try:
        module = importlib.import_module(f"{parts[0]}.{parts[1]}")
        return getattr(module, parts[2])
    except (ImportError, AttributeError):
        raise PlayerError(f"{topic}: message type '{type_name}' is not installed") from None


def _rclpy_qos(profile: dict):
    from rclpy.duration import Duration
    from rclpy.qos import (DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile,
                           ReliabilityPolicy)
    enums = {"system_default": "SYSTEM_DEFAULT", "keep_last": "KEEP_LAST",
             "keep_all": "KEEP_ALL", "reliable": "RELIABLE", "best_effort": "BEST_EFFORT",
             "transient_local": "TRANSIENT_LOCAL", "volatile": "VOLATILE",
             "best_available": "BEST_AVAILABLE", "automatic": "AUTOMATIC",
             "manual_by_topic": "MANUAL_BY_TOPIC"}

    def enum(cls, value, fallback):
        name = enums.get(str(value))
        return getattr(cls, name, fallback) if name else fallback

    kwargs: dict[str, Any] = {
        "history": enum(HistoryPolicy, profile["history"], HistoryPolicy.KEEP_LAST),
        "depth": max(1, int(profile["depth"])),
        "reliability": enum(ReliabilityPolicy, profile["reliability"],
                            ReliabilityPolicy.RELIABLE),
        "durability": enum(DurabilityPolicy, profile["durability"], DurabilityPolicy.VOLATILE),
        "liveliness": enum(LivelinessPolicy, profile["liveliness"],
                           LivelinessPolicy.SYSTEM_DEFAULT),
    }
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        t = profile[key]
        ns = int(t["sec"]) * NS_PER_S + int(t["nsec"])
        if 0 < ns < 2**62 and int(t["sec"]) < 2**31 - 1:  # finite: else "unspecified"
            kwargs[key] = Duration(nanoseconds=ns)
    return QoSProfile(**kwargs)


def _trigger_callback(handler: Callable[[], tuple[bool, str]]):
    def callback(request, response):
        response.success, response.message = handler()
        return response
    return callback


def _clock_qos():
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


class TracePlayer(Node):
    """rclpy node playing a bag or CSV log (parameters: see :data:`PARAMETERS`).

    Construction reads the parameters and the input (errors: ``BagError``, ``LogFormatError``,
    :class:`PlayerError`, ``ParameterError``: all one line), creates publishers and services;
    :meth:`start` starts the play thread (subscriber wait, playback, ack wait); :attr:`done` is
    set when it has finished. ``source=`` passes an already loaded :class:`PlaySource`.
    """

    #: name -> (default, description)
    PARAMETERS: dict[str, tuple[Any, str]] = {
        "bag": ("", "bag directory, bare .mcap or .csv collective log"),
        "rate": (1.0, "playback rate (> 0); dynamic: setting it is rosbag2's SetRate"),
        "loop": (False, "play again from the start at the end, until stopped"),
        "clock_publish_frequency": (0.0, "publish /clock at this rate [Hz]; 0 = off"),
        "clock_publish_on_topic_publish": (False, "publish /clock before every message"),
        "start_offset": (0.0, "skip this many seconds from the bag start"),
        "delay": (0.0, "sleep this many seconds before playing (each loop)"),
        "topics": ([], "topics to play (empty: all)"),
        "start_paused": (False, "start paused"),
        "wait_for_subscribers": (0, "wait until each played topic has N matched subscriptions"),
        "wait_for_subscribers_timeout": (30.0, "give up waiting for subscribers after [s]"),
        "wait_acked_timeout": (10.0, "wait at most this long for acknowledgements at the end"),
        "qos_reliable": (False, "offer reliable QoS whatever was recorded"),
        "qos_depth": (0, "offer keep-last with this depth (0: as recorded)"),
        "qos_keep_all": (False, "offer keep-all history"),
        "import_rate_hz": (1000.0, "resampling rate of a CSV log played directly [Hz]"),
        "spin_threshold_us": (DEFAULT_SPIN_US, "spin-wait this long before a due time [us]; "
                                               "0: adapt to the measured wake-up latency"),
        "play_next_timeout": (5.0, "how long ~/play_next waits for the play thread [s]"),
    }

    def __init__(self, node_name: str = DEFAULT_NODE_NAME, *, source: PlaySource | None = None,
                 **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
        from rosgraph_msgs.msg import Clock
        from std_srvs.srv import Trigger
        from rclpy.impl.implementation_singleton import rclpy_implementation
        self._RCLError = rclpy_implementation.RCLError
        self.publish_retries = 0
        self._SetParametersResult = SetParametersResult
        self._Clock = Clock
        p = {}
        for name, (default, text) in self.PARAMETERS.items():
            value = self.declare_parameter(
                name, default, ParameterDescriptor(description=text, dynamic_typing=True)).value
            p[name] = _coerce(name, value, default)
        topics = [t for t in (p["topics"] or []) if t]
        self.options = PlayOptions(rate=float(p["rate"]), loop=bool(p["loop"]),
                                   start_offset_s=float(p["start_offset"]),
                                   delay_s=float(p["delay"]),
                                   start_paused=bool(p["start_paused"]))
        self.options.validate()
        self.clock_hz = float(p["clock_publish_frequency"])
        if not (math.isfinite(self.clock_hz) and self.clock_hz >= 0):
            raise ParameterError(f"clock_publish_frequency must be >= 0 Hz, got {self.clock_hz}")
        self.clock_on_messages = bool(p["clock_publish_on_topic_publish"])
        self.wait_for_subscribers = int(p["wait_for_subscribers"])
        self.wait_for_subscribers_timeout = float(p["wait_for_subscribers_timeout"])
        self.wait_acked_timeout = float(p["wait_acked_timeout"])
        self.play_next_timeout = float(p["play_next_timeout"])
        if self.wait_for_subscribers < 0:
            raise ParameterError("wait_for_subscribers must be >= 0")
        if int(p["qos_depth"]) < 0:
            raise ParameterError("qos_depth must be >= 0")
        spin_us = float(p["spin_threshold_us"])
        if not (math.isfinite(spin_us) and spin_us >= 0):
            raise ParameterError("spin_threshold_us must be >= 0")

        if source is None:
            if not p["bag"]:
                raise ParameterError("parameter 'bag' (the bag or CSV to play) is not set")
            source = load_source(p["bag"], topics, float(p["import_rate_hz"]))
        elif topics:
            check_topics(source.path, topics, [t.name for t in source.topics])
            source = PlaySource(source.path, [t for t in source.topics if t.name in topics],
                                [m for m in source.messages if m.topic in topics],
                                source.start_time_ns, source.all_topics)
        self.source = source

        self._topic_pubs: dict[str, Any] = {}
        self.offered_qos: dict[str, dict] = {}
        for info in source.topics:
            msg_class = _message_class(info.type, info.name)
            profile = adapt_qos(list(info.offered_qos_profiles), reliable=bool(p["qos_reliable"]),
                                depth=int(p["qos_depth"]), keep_all=bool(p["qos_keep_all"]))
            self.offered_qos[info.name] = profile
            self._topic_pubs[info.name] = self.create_publisher(msg_class, info.name,
                                                                _rclpy_qos(profile))
        self._clock_pub = None
        self.clock_published = 0
        if self.clock_hz > 0 or self.clock_on_messages:
            self._clock_pub = self.create_publisher(Clock, "/clock", _clock_qos())

        self.playback = Playback(source.messages, self.options, self._publish,
                                 start_time_ns=source.start_time_ns,
                                 timer=SpinTimer(int(spin_us * 1000) if spin_us > 0 else None),
                                 on_clock=self._publish_clock if self.clock_on_messages else None)
        if self.clock_hz > 0:
            from rclpy.clock import Clock as RclClock, ClockType
            self.create_timer(1.0 / self.clock_hz, self._clock_tick,
                              clock=RclClock(clock_type=ClockType.STEADY_TIME))

        for name, handler in (("pause", self._srv_pause), ("resume", self._srv_resume),
                              ("toggle_paused", self._srv_toggle_paused),
                              ("is_paused", self._srv_is_paused),
                              ("play_next", self._play_next), ("stop", self._srv_stop)):
            self.create_service(Trigger, f"~/{name}", _trigger_callback(handler))
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.done = threading.Event()
        self._done_guard = self.create_guard_condition(lambda: None)
        self.exit_code = 0
        self.error: str | None = None
        self.acked = True
        self.play_wall_s = 0.0
        self._thread: threading.Thread | None = None

    # ---- publishing (play thread)
    def _publish(self, message: PlayMessage) -> None:
        try:
            self._topic_pubs[message.topic].publish(message.data)
        except self._RCLError:
            self._publish_blocked(message)

    def _publish_blocked(self, message: PlayMessage) -> None:
        """A keep-all reliable writer whose history is full blocks in ``publish`` for the
        middleware's max blocking time (Fast DDS: 100 ms) and then fails without taking the
        sample: retry (flow control, nothing lost) until it is taken, stop, or
        :data:`PUBLISH_RETRY_LIMIT_S`."""
        deadline = time.monotonic() + PUBLISH_RETRY_LIMIT_S
        while True:
            self.publish_retries += 1
            if self.playback.stopped or time.monotonic() > deadline:
                raise PlayerError(f"{message.topic}: publish failed for "
                                  f"{PUBLISH_RETRY_LIMIT_S:g} s (subscribers not taking data)")
            try:
                self._topic_pubs[message.topic].publish(message.data)
                return
            except self._RCLError:
                continue

    def _publish_clock(self, bag_time_ns: int) -> None:
        msg = self._Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(int(bag_time_ns), NS_PER_S)
        self._clock_pub.publish(msg)
        self.clock_published += 1

    def _clock_tick(self) -> None:
        if self.playback.started.is_set() and not self.playback.finished.is_set():
            self._publish_clock(self.playback.clock.now())

    # ---- services: handlers return (success, message) for std_srvs/Trigger
    def _state(self) -> str:
        return "paused" if self.playback.is_paused() else "playing"

    def _srv_pause(self) -> tuple[bool, str]:
        self.playback.pause()
        return True, self._state()

    def _srv_resume(self) -> tuple[bool, str]:
        self.playback.resume()
        return True, self._state()

    def _srv_toggle_paused(self) -> tuple[bool, str]:
        self.playback.toggle_paused()
        return True, self._state()

    def _srv_is_paused(self) -> tuple[bool, str]:
        return self.playback.is_paused(), self._state()

    def _srv_stop(self) -> tuple[bool, str]:
        self.stop()
        return True, "stopped"

    def _play_next(self) -> tuple[bool, str]:
        request = self.playback.request_step()
        if request.wait(self.play_next_timeout):
            m = request.published
            return True, f"{m.topic} at {m.log_time_ns} ns"
        if not self.playback.is_paused():
            return False, "not paused"
        return False, "no next message" if request.done else "player not ready"

    def _on_set_parameters(self, params):
        for param in params:
            if param.name == "rate":
                try:
                    self.playback.set_rate(_coerce("rate", param.value, 1.0))
                except ParameterError as exc:
                    return self._SetParametersResult(successful=False, reason=str(exc))
            elif param.name in self.PARAMETERS:
                return self._SetParametersResult(
                    successful=False, reason=f"'{param.name}' cannot change while playing")
        return self._SetParametersResult(successful=True)

    # ---- lifecycle
    def start(self) -> None:
        """Start the play thread (subscriber wait, playback, acknowledgement wait)."""
        self._thread = threading.Thread(target=self._run, name="trace_player", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self.playback.stop()

    def join(self, timeout: float | None = None) -> None:
        if self._thread is not None:
            self._thread.join(timeout)

    def _wait_for_subscribers(self) -> None:
        n = self.wait_for_subscribers
        if n <= 0:
            return
        deadline = time.monotonic() + self.wait_for_subscribers_timeout
        while True:
            counts = {t: pub.get_subscription_count() for t, pub in self._topic_pubs.items()}
            short = {t: c for t, c in counts.items() if c < n}
            if not short:
                return
            if self.playback.stopped:
                raise _Stopped()
            if time.monotonic() >= deadline:
                topic, count = next(iter(short.items()))
                raise SubscriberWaitTimeout(
                    f"{topic}: {count} matched subscription(s) after "
                    f"{self.wait_for_subscribers_timeout:g} s, waited for {n}")
            self.playback._stop.wait(0.01)

    def _run(self) -> None:
        try:
            self._wait_for_subscribers()
            t0 = time.monotonic()
            self.playback.run()
            self.play_wall_s = time.monotonic() - t0
            self._wait_acked()
        except _Stopped:
            pass
        except SubscriberWaitTimeout as exc:
            self.error = str(exc)
            self.exit_code = 1
        except Exception as exc:  # noqa: BLE001 - reported and turned into an exit code
            self.error = f"playback failed: {type(exc).__name__}: {exc}"
            self.exit_code = 1
        finally:
            self.playback.finished.set()
            self.done.set()
            try:
                self._done_guard.trigger()
            except Exception:  # noqa: BLE001 - node already destroyed
                pass

    def _wait_acked(self) -> None:
        """``Publisher.wait_for_all_acked`` for every publisher, in slices so that a stop
        (SIGINT/SIGTERM) ends the wait."""
        from rclpy.duration import Duration
        deadline = time.monotonic() + self.wait_acked_timeout
        for topic, pub in self._topic_pubs.items():
            while True:
                left = deadline - time.monotonic()
                if pub.wait_for_all_acked(Duration(nanoseconds=int(
                        max(0.0, min(0.1, left)) * NS_PER_S))):
                    break
                if left <= 0 or self.playback.stopped:
                    self.acked = False
                    self.get_logger().warning(
                        f"{topic}: not every subscriber acknowledged all messages"
                        + ("" if self.playback.stopped else
                           f" within {self.wait_acked_timeout:g} s"))
                    return

    def summary(self) -> str:
        """What was published, per topic, and the publish-time jitter (several lines)."""
        pb = self.playback
        total = sum(pb.published.values())
        lines = [f"{self.get_name()}: published {total} messages from {self.source.path} "
                 f"in {self.play_wall_s:.3f} s (rate {pb.clock.rate:g}"
                 f"{', stopped' if pb.stopped else ''})"]
        for info in self.source.topics:
            lines.append(f"  {info.name}: {pb.published.get(info.name, 0)}")
        if self._clock_pub is not None:
            lines.append(f"  /clock: {self.clock_published}")
        lines.append(f"  publish-time jitter: {pb.jitter()}")
        if self.publish_retries:
            lines.append(f"  publishes retried after the keep-all history was full: "
                         f"{self.publish_retries} (flow control, nothing lost)")
        if not self.acked:
            lines.append("  warning: not all messages were acknowledged by every subscriber")
        return "\n".join(lines)


class _Stopped(Exception):
    pass


# --------------------------------------------------------------------------- processes

def run_player(node_kwargs: dict | None = None, *, args: list[str] | None = None,
               source: PlaySource | None = None, out=None) -> int:
    """Init rclpy, run a :class:`TracePlayer` to the end, shut down; returns the exit code.

    Input errors propagate (the caller prints them). SIGINT/SIGTERM stop playback cleanly.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    out = out or sys.stdout
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    stop = threading.Event()
    previous = {}

    def on_signal(signum, frame):  # noqa: ARG001
        stop.set()

    for sig in (signal.SIGINT, signal.SIGTERM):
        previous[sig] = signal.signal(sig, on_signal)
    context = rclpy.context.Context()
    rclpy.init(args=args, context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    executor = None
    try:
        node = TracePlayer(source=source, context=context, **(node_kwargs or {}))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        node.start()
        while not node.done.is_set():
            if stop.is_set():
                node.stop()
            # Few wake-ups: each spin_once is Python work competing with the play thread for
            # the GIL. The play thread triggers a guard condition when it is done; a signal is
            # seen within one timeout.
            executor.spin_once(timeout_sec=0.25)
        node.join()
        print(node.summary(), file=out, flush=True)
        if node.error:
            print(f"{node.get_name()}: error: {node.error}", file=sys.stderr, flush=True)
        return node.exit_code
    finally:
        if node is not None:
            node.stop()
            node.join(5.0)
        if executor is not None:
            executor.shutdown(timeout_sec=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _usage() -> str:
    lines = ["usage: python -m arm_rostools.player --ros-args -p bag:=BAG [-p NAME:=VALUE ...]",
             "", "Plays a bag directory, a bare .mcap or a .csv collective log like "
             "`ros2 bag play`.", "", "parameters:"]
    for name, (default, text) in TracePlayer.PARAMETERS.items():
        lines.append(f"  {name:<31} {text} (default: {default!r})")
    return "\n".join(lines)


def _input_errors() -> tuple[type[BaseException], ...]:
    return (RosToolsError, BagError)


def main(argv: list[str] | None = None) -> int:
    """Console entry: ``python -m arm_rostools.player --ros-args -p bag:=BAG [-p rate:=2.0 ...]``.

    Exit codes: 0 played (or stopped by SIGINT/SIGTERM), 1 subscriber wait timed out or
    playback failed, 2 bad input (one line on stderr).
    """
    argv = list(sys.argv if argv is None else argv)
    user_args = argv[1:argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    if "-h" in user_args or "--help" in user_args:
        print(_usage())
        return 0
    try:
        return run_player(args=argv)
    except _input_errors() as exc:
        print(f"{DEFAULT_NODE_NAME}: error: {exc}", file=sys.stderr, flush=True)
        return 2
    except KeyboardInterrupt:
        return 0


if __name__ == "__main__":
    sys.exit(main())
