"""The recorder node: ``ros2 bag record`` for this project (rosbag2 Jazzy compatible bags).

:class:`Recorder` polls the graph (:mod:`arm_rostools.graph_query`, the discovery pass every
tool shares), subscribes (raw: the exact CDR bytes) to every topic its
:class:`~arm_rostools.graph_query.TopicFilter` selects as soon as the topic has a publisher,
with a QoS matching the publishers' offers
(:func:`arm_rostools.qos_adapt.adapt_request_to_offers`), and writes each message to a
:class:`~arm_rostools.bags.BagWriter` (the ROS-free bag format). The subscriptions are waited
on by a wait set of their own and drained per wake-up
(:class:`arm_rostools.pump.SubscriptionPump`); the executor serves the discovery timer (with
``use_sim_time`` the executor waits on everything, /clock included, as before).
:func:`record` runs it in a process until SIGINT/SIGTERM: the library call of ``arm record``,
``arm_recorder`` and ``python -m arm_rostools.record``, whose arguments are
:mod:`arm_rostools.cli.record`'s. Behaviour, timestamps and QoS: ``docs/rostools/recorder.md``.
"""

from __future__ import annotations

import os
import signal
import sys
import time
from collections.abc import Iterable, Sequence

from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy

from .. import graph_query, qos_adapt
from ..bags import BagError, BagWriter
from ..bags.mcap_io import DEFAULT_CHUNK_SIZE
from ..bags.qos import profile_from_rclpy
from ..drain import drain
from ..errors import MessageTypeError
from ..graph_query import TopicFilter, TopicSelectionError, TopicTypeError
from ..pump import SubscriptionPump

__all__ = ["Recorder", "record"]


class Recorder(Node):
    """The recorder node: raw subscriptions feeding a :class:`BagWriter`.

    Build with an initialised rclpy context; :meth:`run` spins until :meth:`request_stop`
    (the signal handlers of :func:`record` call it), then drains and closes the bag.
    """

    #: messages taken per executor wake-up of a subscription (see :mod:`arm_rostools.drain`)
    DRAIN_BATCH = 256

    #: Keep-last depth of best-effort subscriptions when ``queue_depth`` is 0 (the default).
    BEST_EFFORT_DEPTH = 1000

    #: The recorder looks at its subscriptions at most this often [s]; what arrives meanwhile
    #: waits in the middleware queue and is written in one go (:mod:`arm_rostools.pump`). The
    #: log time of a message is its receive time, which this does not change. Only while every
    #: subscription is keep-all (reliable publishers, ``queue_depth`` 0: the queue cannot
    #: overflow) and without ``use_sim_time`` (log time = the clock at the take); otherwise
    #: the recorder wakes per message as before.
    BATCH_INTERVAL_S = 0.005

    def __init__(self, output_dir: str, *, topics: Iterable[str] = (), regex: str | None = None,
                 all_topics: bool = False, exclude_regex: str | None = None,
                 use_sim_time: bool = False, max_bag_duration_s: float | None = None,
                 max_bag_size_bytes: int | None = None, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 custom_metadata: dict[str, str] | None = None, include_hidden: bool = False,
                 discovery_interval_s: float = 0.1, queue_depth: int = 0,
                 node_name: str = "arm_recorder", context=None) -> None:
        try:  # before the writer: a bad selection must not leave an output directory behind
            self.topic_filter = TopicFilter.create(topics, regex, all_topics, exclude_regex,
                                                   include_hidden)
        except TopicSelectionError as exc:
            raise BagError(output_dir, str(exc)) from None
        self.use_sim_time = use_sim_time
        self.queue_depth = queue_depth
        self.writer = BagWriter(output_dir, chunk_size=chunk_size, custom_metadata=custom_metadata,
                                split_duration_s=max_bag_duration_s,
                                split_size_bytes=max_bag_size_bytes)
        super().__init__(node_name, context=context, parameter_overrides=[
            Parameter("use_sim_time", Parameter.Type.BOOL, use_sim_time)])
        self.counts: dict[str, int] = {}
        self.topic_types: dict[str, str] = {}
        self.total = 0
        self._subs: dict[str, object] = {}
        self._takers: dict[str, object] = {}  # topic -> take every queued message
        self._pump: SubscriptionPump | None = None
        # see BATCH_INTERVAL_S; off for keep-last subscriptions (see _subscribe)
        self._batching = not use_sim_time
        self._warned: set[str] = set()
        self._stop = False
        self._started = time.monotonic()
        self._ros_clock = self.get_clock()
        self._discover()
        from rclpy.clock import Clock, ClockType
        # steady clock: with use_sim_time the node clock stands still until /clock arrives
        self._timer = self.create_timer(discovery_interval_s, self._discover,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    # -- discovery ---------------------------------------------------------------------------
    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text)

    def _discover(self) -> None:
        if self._stop:
            return
        for topic, types in graph_query.selected_topics(self, self.topic_filter, self._subs):
            try:
                type_name = graph_query.single_type(topic, types)
            except TopicTypeError as exc:
                self._warn_once(topic, f"{exc}: not recorded")
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue  # only subscribers so far: wait for a publisher and its offered QoS
            try:
                self._subscribe(topic, type_name, publishers)
            except BagError as exc:
                self._warn_once(topic, f"topic '{topic}' not recorded: {exc}")

    def _subscribe(self, topic: str, type_name: str, publishers) -> None:
        try:
            # only pkg/msg/Type topics: service event topics are rosbag2's --services, which
            # we do not implement
            msg_type = graph_query.message_type(type_name, messages_only=True)
        except MessageTypeError as exc:
            self._warn_once(topic, f"topic '{topic}': type '{type_name}' unavailable ({exc})")
            return
        offered = [profile_from_rclpy(p.qos_profile) for p in publishers]
        self.writer.add_topic(topic, type_name, offered, graph_query.offered_type_hash(publishers),
                              allow_missing_definition=True)
        # queue_depth <= 0: keep-all when every publisher is reliable, so the middleware does
        # not acknowledge samples the recorder has not taken yet and a reliable publisher with
        # enough history never loses one to a slow recorder; best effort then keeps the last
        # BEST_EFFORT_DEPTH (with a depth of 1, 123 of a burst of 200 arrived on a loaded
        # machine: the queue overflows while the recorder writes another topic's messages).
        # A positive queue_depth is keep-last that depth.
        depth = self.queue_depth if self.queue_depth > 0 else self.BEST_EFFORT_DEPTH
        qos = qos_adapt.adapt_request_to_offers(publishers, depth,
                                                keep_all_if_reliable=self.queue_depth <= 0)
        self.counts[topic] = 0
        self.topic_types[topic] = type_name
        on_message, take = self._callbacks_for(topic)
        sub = self.create_subscription(msg_type, topic, on_message, qos, raw=True)
        self._subs[topic] = sub
        self._takers[topic] = take
        if qos.history != HistoryPolicy.KEEP_ALL:
            # a keep-last queue overflows while nobody looks: no batching from now on
            self._batching = False
        if self._pump is not None:
            self._pump.add(sub, take)
            if not self._batching:
                self._pump.batch_interval_s = 0.0
        self.get_logger().info(f"Subscribed to topic '{topic}'")

    def _callbacks_for(self, topic: str):
        """``(on_message, take)``: the executor's subscription callback, which writes the
        message the executor hands it, then the ones already queued behind it; and the pump's
        ``take()``, which writes the queued ones (up to ``DRAIN_BATCH`` per wake-up each,
        :func:`arm_rostools.drain.drain`)."""
        write = self.writer.write
        counts = self.counts
        subs = self._subs
        clock = self._ros_clock
        sim = self.use_sim_time
        time_ns = time.time_ns
        more = self.DRAIN_BATCH - 1

        def store(data: bytes, info: dict) -> None:
            if sim:
                log_time = clock.now().nanoseconds
            else:
                log_time = info.get("received_timestamp") or time_ns()
            write(topic, data, log_time, info.get("source_timestamp") or log_time)

        def on_message(data: bytes, info: dict) -> None:
            store(data, info)
            taken = 1
            sub = subs.get(topic)
            if sub is not None:
                taken += drain(sub, store, True, more, with_info=True)
            counts[topic] += taken
            self.total += taken

        def take() -> int:
            taken = drain(subs[topic], store, True, more + 1, with_info=True)
            counts[topic] += taken
            self.total += taken
            return taken

        return on_message, take

    @property
    def batching(self) -> bool:
        """Whether the recorder takes what arrived in the last :attr:`BATCH_INTERVAL_S` in one
        go (every subscription keep-all, no sim time) rather than waking per message."""
        return self._batching

    # -- running -----------------------------------------------------------------------------
    def request_stop(self, *_args) -> None:
        self._stop = True

    @property
    def stopping(self) -> bool:
        return self._stop

    def run(self, executor=None, *, drain_quiet_s: float = 0.3, drain_max_s: float = 5.0,
            teardown: bool = True) -> None:
        """Spin until :meth:`request_stop`, take what is still arriving (until nothing came
        for ``drain_quiet_s``, at most ``drain_max_s``), then :meth:`close`. With ``teardown``
        False only the bag is closed: the node, the executor and the middleware are left to the
        process's exit (the recorder process: :func:`record` with ``exit_process``)."""
        from rclpy.executors import SingleThreadedExecutor

        own = executor is None
        if own:
            executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self)
        if self.use_sim_time:
            # the node clock follows /clock, a subscription of the executor's: it must see
            # every /clock message before the recorded ones taken after it (log time = the
            # clock at the take), so the executor waits on everything, as rclpy's spin does
            def spin_once(timeout: float) -> None:
                executor.spin_once(timeout_sec=timeout)
        else:
            self._pump = SubscriptionPump(
                executor, self.context,
                batch_interval_s=self.BATCH_INTERVAL_S if self._batching else 0.0)
            for topic, take in self._takers.items():
                self._pump.add(self._subs[topic], take)
            spin_once = self._pump.spin_once
        try:
            while not self._stop and self.context.ok():
                spin_once(0.1)
            stop_at = last_change = time.monotonic()
            last_total = self.total
            while self.context.ok():
                now = time.monotonic()
                if now - last_change >= drain_quiet_s or now - stop_at >= drain_max_s:
                    break
                spin_once(0.02)
                if self.total != last_total:
                    last_total, last_change = self.total, time.monotonic()
        finally:
            self._pump = None
            if teardown:
                executor.remove_node(self)
                if own:
                    executor.shutdown()
                self.close()
            else:
                self.writer.close()

    def close(self) -> dict:
        meta = self.writer.close()
        try:
            self.destroy_node()
        except Exception:  # already destroyed
            pass
        return meta

    def summary(self) -> str:
        files = self.writer.files
        meta = self.writer.metadata or {}
        duration = meta.get("duration", {}).get("nanoseconds", 0) / 1e9
        lines = [f"recorded {self.total} messages on {len(self.counts)} topic(s) to "
                 f"{self.writer.path} ({len(files)} file(s), {duration:.3f} s of data)"]
        width = max((len(t) for t in self.counts), default=0)
        for topic, count in self.counts.items():
            lines.append(f"  {topic.ljust(width)}  {count:>9d}  {self.topic_types[topic]}")
        return "\n".join(lines)


def record(output_dir: str, *, topics: Sequence[str] = (), regex: str | None = None,
           all_topics: bool = False, use_sim_time: bool = False,
           max_bag_duration_s: float | None = None, max_bag_size_bytes: int | None = None,
           chunk_size: int = DEFAULT_CHUNK_SIZE, exclude_regex: str | None = None,
           include_hidden: bool = False, custom_metadata: dict[str, str] | None = None,
           out=None, exit_process: bool = False) -> Recorder:
    """Run a recorder in this process until SIGINT/SIGTERM; returns it (bag closed).

    ``exit_process``: once the bag is closed and the summary printed, end the process with
    status 0 at once, without destroying the node or shutting the middleware down. Used by the
    recorder's own process (``python -m arm_rostools.record``, the graph's recorder node): the
    DDS teardown that follows a graph whose other processes were just SIGKILLed can crash
    (SIGSEGV at exit, about 1 in 20 crash-stop runs under load, after the bag was closed:
    the known class of ros2/rclpy#178 and eProsima/Fast-DDS#1906), which would turn a
    complete recording into a failed node. Nothing of the recording depends on that teardown.
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    out = out or sys.stdout
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    recorder = None
    previous = {}
    early: list[int] = []  # a signal before the node exists still stops the recording

    def on_signal(signum, _frame) -> None:
        if recorder is None:
            early.append(signum)
        else:
            recorder.request_stop()

    try:
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, on_signal)
        recorder = Recorder(output_dir, topics=topics, regex=regex, all_topics=all_topics,
                            use_sim_time=use_sim_time, max_bag_duration_s=max_bag_duration_s,
                            max_bag_size_bytes=max_bag_size_bytes, chunk_size=chunk_size,
                            exclude_regex=exclude_regex, include_hidden=include_hidden,
                            custom_metadata=custom_metadata)
        if early:
            recorder.request_stop()
        print(f"Recording to {recorder.writer.path} (Ctrl-C to stop)", file=out, flush=True)
        recorder.run(teardown=not exit_process)
        print(recorder.summary(), file=out, flush=True)
        if exit_process:
            sys.stderr.flush()
            os._exit(0)
        return recorder
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        rclpy.try_shutdown()
