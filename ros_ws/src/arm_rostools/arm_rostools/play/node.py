"""The player node: :class:`TracePlayer` publishes a :class:`~.source.PlaySource` with rclpy,
and :func:`main` runs it as a process (``python -m arm_rostools.play --ros-args -p bag:=BAG``;
``arm play`` in :mod:`arm_rostools.cli.play` runs the same node).

The node holds what needs ROS: the publishers (recorded serialized bytes, unchanged, with the
QoS :func:`arm_rostools.qos_adapt.adapt_offer_to_recorded_offers` derives from the recorded
offers), ``/clock``, the std_srvs control services and the dynamic ``rate`` parameter, and the
play thread that runs the ROS-free :class:`~.playback.Playback` after the subscriber wait and
before the acknowledgement wait. :func:`run_player` adds what a process on a terminal has:
the status line (:mod:`.status`) and the keyboard controls (:mod:`.keyboard`), whose keys
make the same calls as the services (:meth:`TracePlayer.handle_key`). Behaviour, services,
QoS and timing: ``docs/rostools/player.md``.
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from rclpy.node import Node

from .. import qos_adapt
from ..acks import wait_for_all_acked
from ..bags.errors import BagError
from ..errors import MessageTypeError, ParameterError, RosToolsError
from ..msgtypes import message_class
from .clock import NS_PER_S
from .defaults import DEFAULT_CLOCK_HZ, DEFAULT_NODE_NAME
from .keyboard import (
    BINDINGS,
    DECREASE_RATE_FACTOR,
    INCREASE_RATE_FACTOR,
    KEY_HELP,
    KeyboardControls,
)
from .lag import DEFAULT_LAG_WARNING_S
from .parameters import coerce, topic_counts
from .playback import Playback, PlayOptions
from .source import PlayMessage, PlaySource, check_topics, load_source
from .status import DEFAULT_STATUS_HZ, PlayerStatus, StatusLine
from .timer import DEFAULT_SPIN_US, SpinTimer

__all__ = ["DEFAULT_CLOCK_HZ", "DEFAULT_NODE_NAME", "PUBLISH_RETRY_LIMIT_S", "SWITCH_INTERVAL_S",
           "PlayerError", "SubscriberWaitTimeout", "TracePlayer", "main", "run_player"]

#: GIL switch interval of the player process [s] (CPython's default is 5 ms).
SWITCH_INTERVAL_S = 0.0001
#: How long a blocked publish (keep-all history full) is retried before playback fails [s].
PUBLISH_RETRY_LIMIT_S = 30.0


class PlayerError(RosToolsError):
    """Bad input for the player (unknown type, bad option); ``str`` is one line."""


class SubscriberWaitTimeout(PlayerError):
    """``wait_for_subscribers`` was not satisfied in time (a runtime failure: exit code 1)."""


def _message_class(type_name: str, topic: str) -> type:
    """The message class of a played topic; a missing or malformed type names the topic."""
    try:
        return message_class(type_name)
    except MessageTypeError as exc:
        raise PlayerError(f"{topic}: {exc}") from None


def _trigger_callback(handler: Callable[[], tuple[bool, str]]):
    def callback(request, response):
        response.success, response.message = handler()
        return response
    return callback


class TracePlayer(Node):
    """rclpy node playing a bag or CSV log (parameters: see :data:`PARAMETERS`).

    Construction reads the parameters and the input (errors: ``BagError``, ``LogFormatError``,
    :class:`PlayerError`, ``ParameterError``: all one line), creates publishers and services;
    :meth:`start` starts the play thread (subscriber wait, playback, ack wait); :attr:`done` is
    set when it has finished. ``source=`` passes an already loaded :class:`PlaySource`;
    ``timer=`` the play loop's steady clock and waits (default a :class:`SpinTimer`; tests
    pass a fake one).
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
        "wait_for_topic_subscribers": ([], "per-topic N of wait_for_subscribers, as "
                                           "'TOPIC=N' entries (the other topics keep N)"),
        "wait_for_subscribers_timeout": (30.0, "give up waiting for subscribers after [s]"),
        "wait_acked_timeout": (10.0, "wait at most this long for acknowledgements at the end"),
        "qos_reliable": (False, "offer reliable QoS whatever was recorded"),
        "qos_depth": (0, "offer keep-last with this depth (0: as recorded)"),
        "qos_keep_all": (False, "offer keep-all history"),
        "import_rate_hz": (1000.0, "resampling rate of a CSV log played directly [Hz]"),
        "spin_threshold_us": (DEFAULT_SPIN_US, "spin-wait this long before a due time [us]; "
                                               "0: adapt to the measured wake-up latency"),
        "play_next_timeout": (5.0, "how long ~/play_next waits for the play thread [s]"),
        "lag_warning_threshold": (DEFAULT_LAG_WARNING_S, "warn when publishing is this far "
                                  "behind the clock [s]; 0: never"),
        "status_hz": (DEFAULT_STATUS_HZ, "redraws per second of the status line on a "
                                         "terminal [Hz]; 0: no status line"),
        "disable_keyboard_controls": (False, "do not read keys from a terminal on stdin"),
    }

    def __init__(self, node_name: str = DEFAULT_NODE_NAME, *, source: PlaySource | None = None,
                 timer: Any = None, **kwargs) -> None:
        super().__init__(node_name, **kwargs)
        from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
        from rclpy.impl.implementation_singleton import rclpy_implementation
        from rosgraph_msgs.msg import Clock
        from std_srvs.srv import Trigger
        self._RCLError = rclpy_implementation.RCLError
        self.publish_retries = 0
        self._SetParametersResult = SetParametersResult
        self._Clock = Clock
        p = {}
        for name, (default, text) in self.PARAMETERS.items():
            value = self.declare_parameter(
                name, default, ParameterDescriptor(description=text, dynamic_typing=True)).value
            p[name] = coerce(name, value, default)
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
        self.topic_subscribers = topic_counts(p["wait_for_topic_subscribers"] or [])
        if int(p["qos_depth"]) < 0:
            raise ParameterError("qos_depth must be >= 0")
        spin_us = float(p["spin_threshold_us"])
        if not (math.isfinite(spin_us) and spin_us >= 0):
            raise ParameterError("spin_threshold_us must be >= 0")
        self.status_hz = float(p["status_hz"])
        if not (math.isfinite(self.status_hz) and self.status_hz >= 0):
            raise ParameterError(f"status_hz must be >= 0 Hz, got {self.status_hz}")
        self.keyboard_controls = not bool(p["disable_keyboard_controls"])
        #: the process's status line (set by :func:`run_player` on a terminal): log lines
        #: erase it first
        self.status_line: StatusLine | None = None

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
            profile = qos_adapt.adapt_offer_to_recorded_offers(
                list(info.offered_qos_profiles), reliable=bool(p["qos_reliable"]),
                depth=int(p["qos_depth"]), keep_all=bool(p["qos_keep_all"]))
            self.offered_qos[info.name] = profile
            self._topic_pubs[info.name] = self.create_publisher(msg_class, info.name,
                                                                qos_adapt.to_rclpy(profile))
        self._clock_pub = None
        self.clock_published = 0
        if self.clock_hz > 0 or self.clock_on_messages:
            self._clock_pub = self.create_publisher(Clock, "/clock", qos_adapt.clock_qos())

        if timer is None:
            timer = SpinTimer(int(spin_us * 1000) if spin_us > 0 else None)
        self.playback = Playback(source.messages, self.options, self._publish,
                                 start_time_ns=source.start_time_ns, timer=timer,
                                 on_clock=self._publish_clock if self.clock_on_messages else None,
                                 lag_warning_s=float(p["lag_warning_threshold"]),
                                 on_lag_warning=self._warn)
        if self.clock_hz > 0:
            from rclpy.clock import Clock as RclClock
            from rclpy.clock import ClockType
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

    def _log(self, level: str, line: str) -> None:
        """A log line that does not garble the status line (erased first, redrawn later)."""
        log = getattr(self.get_logger(), level)
        if self.status_line is None:
            log(line)
            return
        with self.status_line.cleared():
            log(line)

    def _warn(self, line: str) -> None:
        self._log("warning", line)

    # ---- status line and keyboard controls
    def status(self) -> PlayerStatus:
        """The playback's state now, for the status line."""
        pb = self.playback
        if self.done.is_set():
            phase = "STOPPED" if pb.stopped else "DONE"
        elif not pb.started.is_set():
            phase = "WAITING"
        elif pb.finished.is_set():
            phase = "ENDING"
        elif pb.delaying:
            phase = "DELAYED"
        elif pb.is_paused():
            phase = "PAUSED"
        else:
            phase = "RUNNING"
        if phase in ("RUNNING", "PAUSED"):
            bag_time = min(pb.clock.now(), pb.end_time_ns)
        elif phase in ("WAITING", "DELAYED") or pb.last_log_time_ns is None:
            bag_time = pb.starting_time_ns  # the clock runs, but playback has not begun
        else:
            bag_time = pb.last_log_time_ns
        return PlayerStatus(phase, bag_time, pb.bag_start_ns, pb.end_time_ns - pb.bag_start_ns,
                            pb.clock.rate, pb.lag_ns() if phase == "RUNNING" else 0)

    def handle_key(self, key: str) -> tuple[bool, str] | None:
        """Do what ``key`` is bound to (:data:`.keyboard.BINDINGS`) with the calls the
        services and the ``rate`` parameter make; returns (done, what happened in one line),
        or None for an unbound key. Call it from the executor's thread, as a service."""
        action = BINDINGS.get(key)
        if action == "toggle_paused":
            return self._srv_toggle_paused()
        if action == "play_next":
            ok, message = self._play_next()
            return ok, (f"played {message}" if ok else f"play next: {message}")
        if action in ("increase_rate", "decrease_rate"):
            from rclpy.parameter import Parameter
            factor = INCREASE_RATE_FACTOR if action == "increase_rate" else DECREASE_RATE_FACTOR
            rate = self.playback.clock.rate * factor
            # through the parameter, so that ~/get_parameters reports the rate the keys set
            result = self.set_parameters([Parameter("rate", value=rate)])[0]
            return result.successful, (f"rate {rate:.3g}" if result.successful
                                       else f"rate not changed: {result.reason}")
        return None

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
                    self.playback.set_rate(coerce("rate", param.value, 1.0))
                except ParameterError as exc:
                    return self._SetParametersResult(successful=False, reason=str(exc))
            elif param.name in self.PARAMETERS:
                return self._SetParametersResult(
                    successful=False, reason=f"'{param.name}' cannot change while playing")
        return self._SetParametersResult(successful=True)

    # ---- lifecycle
    def start(self) -> None:
        """Start the play thread (subscriber wait, playback, acknowledgement wait)."""
        self._thread = threading.Thread(target=self._run, name="player_playback", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self.playback.stop()

    def join(self, timeout: float | None = None) -> None:
        if self._thread is not None:
            self._thread.join(timeout)

    def _wait_for_subscribers(self) -> None:
        wanted = {t: self.topic_subscribers.get(t, self.wait_for_subscribers)
                  for t in self._topic_pubs}
        if max(wanted.values(), default=0) <= 0:
            return
        deadline = time.monotonic() + self.wait_for_subscribers_timeout
        while True:
            counts = {t: pub.get_subscription_count() for t, pub in self._topic_pubs.items()}
            short = {t: c for t, c in counts.items() if c < wanted[t]}
            if not short:
                return
            if self.playback.stopped:
                raise _Stopped()
            if time.monotonic() >= deadline:
                topic, count = next(iter(short.items()))
                raise SubscriberWaitTimeout(
                    f"{topic}: {count} matched subscription(s) after "
                    f"{self.wait_for_subscribers_timeout:g} s, waited for {wanted[topic]}")
            self.playback.wait_for_stop(0.01)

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
        deadline = time.monotonic() + self.wait_acked_timeout
        for topic, pub in self._topic_pubs.items():
            while True:
                left = deadline - time.monotonic()
                acked = wait_for_all_acked(pub, min(0.1, left), self.context)
                if acked is None:  # SIGINT shut the context down
                    self.acked = False
                    return
                if acked:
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
        lines.append(f"  {pb.lag.summary()}")
        if self.publish_retries:
            lines.append(f"  publishes retried after the keep-all history was full: "
                         f"{self.publish_retries} (flow control, nothing lost)")
        if not self.acked:
            lines.append("  warning: not all messages were acknowledged by every subscriber")
        return "\n".join(lines)


class _Stopped(Exception):
    pass


# --------------------------------------------------------------------------- processes

def _start_keyboard(node: TracePlayer, status: StatusLine,
                    fd: int | None) -> KeyboardControls | None:
    """Keyboard controls on terminal ``fd`` (default stdin), or None if it is not one. Keys
    are run on the executor's thread (a guard condition), like service requests, so a key and
    a service never act at the same time."""
    pending: deque[str] = deque()

    def run_keys() -> None:
        while pending:
            result = node.handle_key(pending.popleft())
            if result is None:
                continue
            done, text = result
            if done and status.enabled:
                status.draw()  # the new state is the feedback
            else:
                node._log("info", text)

    guard = node.create_guard_condition(run_keys)

    def on_key(key: str) -> None:
        if key in BINDINGS:
            pending.append(key)
            guard.trigger()

    keys = KeyboardControls(on_key, fd)
    if not keys.start():
        node.destroy_guard_condition(guard)
        return None
    for line in KEY_HELP:
        node._log("info", line)
    return keys


def run_player(node_kwargs: dict | None = None, *, args: list[str] | None = None,
               source: PlaySource | None = None, out=None,
               keys_fd: int | None = None) -> int:
    """Init rclpy, run a :class:`TracePlayer` to the end, shut down; returns the exit code.

    Input errors propagate (the caller prints them). SIGINT/SIGTERM stop playback cleanly.
    When ``out`` (default stdout) is a terminal, a status line is redrawn on it; when stdin
    (or ``keys_fd``) is one, keys control playback (:mod:`.keyboard`), unless the parameter
    ``disable_keyboard_controls`` is set. The terminal's settings are restored however this
    ends.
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
    status: StatusLine | None = None
    keys: KeyboardControls | None = None
    try:
        node = TracePlayer(source=source, context=context, **(node_kwargs or {}))
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        status = StatusLine(out, node.status, node.status_hz)
        if status.enabled:
            node.status_line = status
        if node.keyboard_controls:
            keys = _start_keyboard(node, status, keys_fd)
        node.start()
        # Few wake-ups: each spin_once is Python work competing with the play thread for the
        # GIL. The play thread triggers a guard condition when it is done, keys trigger one;
        # a signal is seen within one timeout, the status line redrawn about once per timeout.
        timeout = min(0.25, status.period_s)
        while not node.done.is_set():
            if stop.is_set():
                node.stop()
            executor.spin_once(timeout_sec=timeout)
            status.tick()
        node.join()
        status.close()
        print(node.summary(), file=out, flush=True)
        if node.error:
            print(f"{node.get_name()}: error: {node.error}", file=sys.stderr, flush=True)
        return node.exit_code
    finally:
        if keys is not None:
            keys.stop()
        if status is not None:
            status.close()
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
    lines = ["usage: python -m arm_rostools.play --ros-args -p bag:=BAG [-p NAME:=VALUE ...]",
             "", "Plays a bag directory, a bare .mcap or a .csv collective log like "
             "`ros2 bag play`.", "", "parameters:"]
    for name, (default, text) in TracePlayer.PARAMETERS.items():
        lines.append(f"  {name:<31} {text} (default: {default!r})")
    return "\n".join(lines)


def _input_errors() -> tuple[type[BaseException], ...]:
    return (RosToolsError, BagError)


def main(argv: list[str] | None = None) -> int:
    """Console entry: ``python -m arm_rostools.play --ros-args -p bag:=BAG [-p rate:=2.0 ...]``.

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

