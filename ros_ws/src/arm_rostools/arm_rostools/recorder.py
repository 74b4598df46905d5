"""MCAP recorder node: ``ros2 bag record`` for this project (rosbag2 Jazzy compatible bags).

Raw (serialized) subscriptions store the exact CDR bytes; each message is logged at its
receive time (the middleware's reception timestamp, or the node's ROS time when
``use_sim_time`` is on, i.e. /clock) and published at its source timestamp (never 0: the
receive time stands in). Topics come from an explicit list, a regular expression (matched
against the whole name, like rosbag2's ``--regex``) or ``--all``; the graph is polled every
``discovery_interval_s`` and a topic is subscribed as soon as it has a publisher, with a QoS
that matches the publishers' offers (reliable only if all offer reliable, transient local only
if all do — rosbag2's ``adapt_request_to_offers``). The publishers' offered profiles are stored
per channel. SIGINT/SIGTERM stop it cleanly: pending messages are drained, the bag is finished
(summary, metadata.yaml), a per-topic summary is printed.

The bag format itself lives in :mod:`arm_rostools.bags` (ROS-free).
"""

from __future__ import annotations

import argparse
import re
import signal
import sys
import time
from typing import Iterable, Sequence

from rclpy.node import Node
from rclpy.parameter import Parameter

from .bags import BagError, BagWriter
from .bags.mcap_io import DEFAULT_CHUNK_SIZE
from .bags.qos import profile_from_rclpy


def _is_hidden(topic: str) -> bool:
    return any(part.startswith("_") for part in topic.split("/") if part)


def _message_class(type_name: str):
    """The Python message class of ``pkg/msg/Type`` (rosidl_runtime_py is not in the wheels)."""
    import importlib

    package, namespace, name = type_name.split("/")
    if namespace != "msg":
        raise ValueError(f"'{type_name}' is not a message type")
    return getattr(importlib.import_module(f"{package}.msg"), name)


class Recorder(Node):
    """The recorder node: raw subscriptions feeding a :class:`BagWriter`.

    Build with an initialised rclpy context; :meth:`run` spins until :meth:`request_stop`
    (the signal handlers of :func:`record` call it), then drains and closes the bag.
    """

    #: messages taken per subscription callback (see :meth:`_callback_for`)
    DRAIN_BATCH = 256

    def __init__(self, output_dir: str, *, topics: Iterable[str] = (), regex: str | None = None,
                 all_topics: bool = False, exclude_regex: str | None = None,
                 use_sim_time: bool = False, max_bag_duration_s: float | None = None,
                 max_bag_size_bytes: int | None = None, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 custom_metadata: dict[str, str] | None = None, include_hidden: bool = False,
                 discovery_interval_s: float = 0.1, queue_depth: int = 0,
                 node_name: str = "arm_recorder", context=None) -> None:
        self.selected_topics = [self._qualify(t) for t in topics]
        if not self.selected_topics and not regex and not all_topics:
            raise BagError(output_dir, "nothing to record: give topics, --regex or --all")
        try:
            self._regex = re.compile(regex) if regex else None
            self._exclude = re.compile(exclude_regex) if exclude_regex else None
        except re.error as exc:
            raise BagError(output_dir, f"invalid topic regex: {exc}") from None
        self.all_topics = all_topics
        self.include_hidden = include_hidden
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
        self._warned: set[str] = set()
        self._stop = False
        self._started = time.monotonic()
        self._ros_clock = self.get_clock()
        self._discover()
        from rclpy.clock import Clock, ClockType
        # steady clock: with use_sim_time the node clock stands still until /clock arrives
        self._timer = self.create_timer(discovery_interval_s, self._discover,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    @staticmethod
    def _qualify(topic: str) -> str:
        return topic if topic.startswith("/") else "/" + topic

    # -- discovery ---------------------------------------------------------------------------
    def _selected(self, topic: str) -> bool:
        if self._exclude is not None and self._exclude.fullmatch(topic):
            return False
        if topic in self.selected_topics:
            return True
        if self._regex is not None and self._regex.fullmatch(topic):
            return True
        if self.all_topics:
            return self.include_hidden or not _is_hidden(topic)
        return False

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text)

    def _discover(self) -> None:
        if self._stop:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic in self._subs or not self._selected(topic):
                continue
            if len(types) != 1:
                self._warn_once(topic, f"topic '{topic}' has several types {types}: not recorded")
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue  # only subscribers so far: wait for a publisher and its offered QoS
            try:
                self._subscribe(topic, types[0], publishers)
            except BagError as exc:
                self._warn_once(topic, f"topic '{topic}' not recorded: {exc}")

    def _subscribe(self, topic: str, type_name: str, publishers) -> None:
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        try:
            msg_type = _message_class(type_name)
        except (AttributeError, ImportError, ValueError) as exc:
            self._warn_once(topic, f"topic '{topic}': type '{type_name}' unavailable ({exc})")
            return
        offered = [profile_from_rclpy(p.qos_profile) for p in publishers]
        type_hash = ""
        for p in publishers:
            text = str(p.topic_type_hash)
            if text.startswith("RIHS"):
                type_hash = text
                break
        self.writer.add_topic(topic, type_name, offered, type_hash or None,
                              allow_missing_definition=True)
        reliable = all(int(p.qos_profile.reliability) == int(ReliabilityPolicy.RELIABLE)
                       for p in publishers)
        latched = all(int(p.qos_profile.durability) == int(DurabilityPolicy.TRANSIENT_LOCAL)
                      for p in publishers)
        # History does not affect QoS compatibility. KEEP_ALL on a reliable subscription makes
        # the middleware hold back (not acknowledge) samples the recorder has not taken yet,
        # so a reliable publisher with enough history never loses one to a slow recorder.
        qos = QoSProfile(history=(HistoryPolicy.KEEP_ALL if reliable and self.queue_depth <= 0
                                  else HistoryPolicy.KEEP_LAST),
                         depth=max(1, self.queue_depth),
                         reliability=(ReliabilityPolicy.RELIABLE if reliable
                                      else ReliabilityPolicy.BEST_EFFORT),
                         durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                                     else DurabilityPolicy.VOLATILE))
        self.counts[topic] = 0
        self.topic_types[topic] = type_name
        holder: list = []
        sub = self.create_subscription(msg_type, topic, self._callback_for(topic, holder), qos,
                                       raw=True)
        holder.append(sub)
        self._subs[topic] = sub
        self.get_logger().info(f"Subscribed to topic '{topic}'")

    def _callback_for(self, topic: str, holder: list):
        """The subscription callback. After the executor hands it one message it takes the
        ones already queued on the same subscription directly (up to ``DRAIN_BATCH``): the
        executor's per-message wait-set round trip is what limits rclpy's throughput."""
        write = self.writer.write
        counts = self.counts
        clock = self._ros_clock
        sim = self.use_sim_time
        time_ns = time.time_ns
        batch = self.DRAIN_BATCH

        def store(data: bytes, info: dict) -> None:
            if sim:
                log_time = clock.now().nanoseconds
            else:
                log_time = info.get("received_timestamp") or time_ns()
            write(topic, data, log_time, info.get("source_timestamp") or log_time)

        def on_message(data: bytes, info: dict) -> None:
            store(data, info)
            taken = 1
            if holder:
                sub = holder[0]
                with sub.handle:
                    take = sub.handle.take_message
                    msg_type = sub.msg_type
                    while taken < batch:
                        item = take(msg_type, True)
                        if item is None:
                            break
                        store(item[0], item[1])
                        taken += 1
            counts[topic] += taken
            self.total += taken

        return on_message

    # -- running -----------------------------------------------------------------------------
    def request_stop(self, *_args) -> None:
        self._stop = True

    @property
    def stopping(self) -> bool:
        return self._stop

    def run(self, executor=None, *, drain_quiet_s: float = 0.3, drain_max_s: float = 5.0) -> None:
        """Spin until :meth:`request_stop`, drain what is still queued, then :meth:`close`."""
        from rclpy.executors import SingleThreadedExecutor

        own = executor is None
        if own:
            executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self)
        try:
            while not self._stop and self.context.ok():
                executor.spin_once(timeout_sec=0.1)
            stop_at = last_change = time.monotonic()
            last_total = self.total
            while self.context.ok():
                now = time.monotonic()
                if now - last_change >= drain_quiet_s or now - stop_at >= drain_max_s:
                    break
                executor.spin_once(timeout_sec=0.02)
                if self.total != last_total:
                    last_total, last_change = self.total, time.monotonic()
        finally:
            executor.remove_node(self)
            if own:
                executor.shutdown()
            self.close()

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
           out=None) -> Recorder:
    """Run a recorder in this process until SIGINT/SIGTERM; returns it (bag closed)."""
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
        recorder.run()
        print(recorder.summary(), file=out, flush=True)
        return recorder
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        rclpy.try_shutdown()


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point: ``arm_recorder [TOPICS...] [--all] [--regex R] -o DIR ...``."""
    from .cli.bag import add_record_arguments, run_record_args

    parser = argparse.ArgumentParser(prog="arm_recorder", description=__doc__.splitlines()[0])
    add_record_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run_record_args(args)
    except BagError as exc:
        print(f"arm_recorder: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
