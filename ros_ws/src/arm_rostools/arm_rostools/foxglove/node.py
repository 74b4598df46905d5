"""The bridge node: ROS topics, as received, to a :class:`~.bridge.FoxgloveBridge`.

:class:`BridgeNode` advertises a channel for every selected topic (the typed ones at once, the
others when discovery shows their type) and subscribes to a topic only while a WebSocket client
subscribes to its channel, as the C++ foxglove_bridge does: with no client the bridge costs
the graph nothing. Subscriptions are raw (the exact CDR bytes are forwarded) and taken in
batches (:func:`arm_rostools.drain.drain` from a :class:`arm_rostools.pump.SubscriptionPump`
that wakes at most every :attr:`BridgeNode.BATCH_INTERVAL_S`).

QoS: :func:`arm_rostools.qos_adapt.adapt_request_to_offers` (compatible with every publisher,
transient local when all publishers are), but best effort unless the topic is latched: a live
view must never hold back a reliable pipeline publisher (a reliable reader that falls behind
makes a keep-all or deep keep-last writer keep and resend samples for it); a viewer that
cannot keep up loses messages instead. Latched topics stay reliable so that their last sample
surely reaches a late subscriber.

:func:`serve` runs it in a process until SIGINT/SIGTERM: the library call of ``arm foxglove`` and
``python -m arm_rostools.foxglove``, whose arguments are :mod:`arm_rostools.cli.foxglove`'s.
Behaviour: ``docs/rostools/foxglove.md``.
"""

from __future__ import annotations

import os
import signal
import sys
import time
from collections.abc import Sequence
from typing import Any, TextIO

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from .. import graph_query, qos_adapt
from ..drain import drain
from ..errors import MessageTypeError
from ..graph_query import TopicFilter, TopicTypeError
from ..pump import SubscriptionPump
from .bridge import DEFAULT_NODE_NAME, BridgeError, FoxgloveBridge, TopicSpec, channel_schema

__all__ = ["BridgeNode", "serve"]


class BridgeNode(Node):
    """Serve the ``selection``'s topics on ``bridge`` (see the module docstring).

    Args:
        bridge: The running WebSocket server (the caller closes it).
        specs: Topics named up front; those with a type are advertised at once.
        selection: Which discovered topics are served besides (``--all``, ``--regex``); None:
            only ``specs``.
        discovery_interval_s: How often the graph is polled for new topics and publishers.
        queue_depth: Keep-last depth of each subscription (messages waiting to be taken).
    """

    #: Messages taken per wake-up and subscription (bounds the work of one wake-up).
    DRAIN_BATCH = 1000
    #: The node looks at its subscriptions at most this often [s]: a display refreshes at
    #: ~60 Hz, so batching 20 ms costs nothing visible and saves a wake-up per message.
    BATCH_INTERVAL_S = 0.02

    def __init__(self, bridge: FoxgloveBridge, specs: Sequence[TopicSpec] = (), *,
                 selection: TopicFilter | None = None, discovery_interval_s: float = 0.5,
                 queue_depth: int = 1000, node_name: str = DEFAULT_NODE_NAME,
                 context: Any = None, cli_args: list[str] | None = None) -> None:
        super().__init__(node_name, context=context, cli_args=cli_args)
        self.bridge = bridge
        self.queue_depth = max(1, int(queue_depth))
        names = [s.topic for s in specs]
        self.selection = selection or TopicFilter.create(names, purpose="serve")
        self._wanted_types = {s.topic: s.type_name for s in specs}
        self._subs: dict[str, Any] = {}
        self._warned: set[str] = set()
        self._stop = False
        self._pump: SubscriptionPump | None = None
        self.received = 0  #: messages taken from ROS and handed to the server
        for spec in specs:
            if spec.type_name is not None:
                bridge.advertise(spec.topic, spec.type_name)  # BridgeError: bad type, one line
        from rclpy.clock import Clock, ClockType

        self._wake = self.create_guard_condition(self._reconcile)
        self._timer = self.create_timer(discovery_interval_s, self._discover,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._discover()

    # -- called on SDK threads -------------------------------------------------------------------
    def demand_changed(self) -> None:
        """Wake the executor: a client (un)subscribed (thread-safe; ignored once stopped)."""
        if not self._stop:
            try:
                self._wake.trigger()
            except Exception:  # destroyed while the server was closing its channels
                pass

    # -- the node's thread -----------------------------------------------------------------------
    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text)

    def _discover(self) -> None:
        """Advertise newly seen selected topics, then match subscriptions to the demand."""
        if self._stop:
            return
        for topic, types in graph_query.selected_topics(self, self.selection):
            wanted = self._wanted_types.get(topic)
            if self.bridge.is_advertised(topic):
                if wanted is not None and types and wanted not in types:
                    self._warn_once(f"type:{topic}", f"topic '{topic}' has type(s) {types}, "
                                    f"served as '{wanted}': clients cannot decode it")
                continue
            try:
                type_name = graph_query.single_type(topic, types)
            except TopicTypeError as exc:
                self._warn_once(topic, f"{exc}: not served")
                continue
            try:
                self.bridge.advertise(topic, type_name)
            except BridgeError as exc:
                self._warn_once(topic, f"topic '{topic}' not served: {exc}")
                continue
            self.get_logger().info(f"Advertised topic '{topic}' ({type_name})")
        self._reconcile()

    def _reconcile(self) -> None:
        """Subscribe to demanded topics that have a publisher; drop the others."""
        if self._stop:
            return
        demanded = self.bridge.demanded()
        for topic in [t for t in self._subs if t not in demanded]:
            self._unsubscribe(topic)
        for topic in demanded:
            if topic in self._subs or not self.bridge.is_advertised(topic):
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if publishers:  # else: the next discovery pass, once one shows up
                self._subscribe(topic, publishers)

    def subscription_qos(self, publishers: Sequence[Any]):
        """The QoS of a bridge subscription (see the module docstring)."""
        qos = qos_adapt.adapt_request_to_offers(publishers, self.queue_depth)
        if qos.durability != DurabilityPolicy.TRANSIENT_LOCAL:
            qos.reliability = ReliabilityPolicy.BEST_EFFORT
        return qos

    def _subscribe(self, topic: str, publishers: Sequence[Any]) -> None:
        type_name = self.bridge.types[topic]
        try:
            msg_type = graph_query.message_type(type_name)
        except MessageTypeError as exc:
            self._warn_once(f"class:{topic}", f"topic '{topic}' not served: {exc}")
            return
        forward = self.bridge.publish
        time_ns = time.time_ns

        def store(data: bytes, info: dict) -> None:
            forward(topic, data, info.get("received_timestamp") or time_ns())

        def on_message(data: bytes, info: dict) -> None:
            store(data, info)
            self.received += 1 + drain(sub, store, True, self.DRAIN_BATCH - 1, with_info=True)

        def take() -> int:
            n = drain(sub, store, True, self.DRAIN_BATCH, with_info=True)
            self.received += n
            return n

        sub = self.create_subscription(msg_type, topic, on_message,
                                       self.subscription_qos(publishers), raw=True)
        self._subs[topic] = (sub, take)
        if self._pump is not None:
            self._pump.add(sub, take)
        self.get_logger().info(f"Subscribed to topic '{topic}' (a client is watching)")

    def _unsubscribe(self, topic: str) -> None:
        sub, _take = self._subs.pop(topic)
        if self._pump is not None:
            self._pump.remove(sub)
        self.destroy_subscription(sub)
        self.get_logger().info(f"Unsubscribed from topic '{topic}' (no client watching)")

    @property
    def subscribed(self) -> list[str]:
        """Topics the node subscribes to now (a client watches them)."""
        return list(self._subs)

    # -- running -----------------------------------------------------------------------------------
    def request_stop(self, *_args: Any) -> None:
        self._stop = True

    def run(self, executor: Any = None) -> None:
        """Spin until :meth:`request_stop` (or the context shuts down), then destroy the
        subscriptions and the node (the caller closes the bridge)."""
        from rclpy.executors import SingleThreadedExecutor

        own = executor is None
        if own:
            executor = SingleThreadedExecutor(context=self.context)
        executor.add_node(self)
        self._pump = SubscriptionPump(executor, self.context,
                                      batch_interval_s=self.BATCH_INTERVAL_S)
        for sub, take in self._subs.values():
            self._pump.add(sub, take)
        try:
            while not self._stop and self.context.ok():
                self._pump.spin_once(0.1)
        finally:
            self._stop = True
            self._pump = None
            executor.remove_node(self)
            if own:
                executor.shutdown()
            for topic in list(self._subs):
                sub, _ = self._subs.pop(topic)
                self.destroy_subscription(sub)
            self.destroy_node()


def serve(specs: Sequence[TopicSpec] = (), *, host: str, port: int, regex: str | None = None,
          all_topics: bool = False, exclude_regex: str | None = None,
          include_hidden: bool = False, ros_args: list[str] | None = None,
          out: TextIO | None = None) -> int:
    """Serve topics on ``ws://host:port`` until SIGINT/SIGTERM; returns 0.

    The server is bound before ROS starts, so a port in use is a :class:`BridgeError` at once;
    every typed spec's schema is checked the same way. ``ros_args`` are the process's
    ``--ros-args`` (node name, remappings), handed to rclpy. The domain is ``ROS_DOMAIN_ID``
    (0 if unset); discovery is localhost-only, as in every graph this project starts, unless
    ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is set (e.g. ``SUBNET`` to view another machine's graph).
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    out = out or sys.stdout
    specs = list(specs)
    if not specs and not regex and not all_topics:
        raise BridgeError("nothing to serve: give topics, --regex or --all")
    for spec in specs:  # before the server: a bad type is a one-line error, nothing started
        if spec.type_name is not None:
            channel_schema(spec.type_name)
    selection = TopicFilter.create([s.topic for s in specs], regex, all_topics, exclude_regex,
                                   include_hidden, purpose="serve")
    node: BridgeNode | None = None
    stop_early: list[int] = []

    def on_signal(signum: int, _frame: Any) -> None:
        if node is None:
            stop_early.append(signum)
        else:
            node.request_stop()

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    bridge = FoxgloveBridge(host, port, on_demand_change=lambda: node and node.demand_changed())
    try:
        os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        rclpy.init(args=ros_args, signal_handler_options=SignalHandlerOptions.NO)
        try:
            node = BridgeNode(bridge, specs, selection=selection)
            if stop_early:
                node.request_stop()
            print(f"Foxglove bridge on {bridge.url} ({len(bridge.topics)} topic(s) advertised"
                  f"{', more as they appear' if regex or all_topics else ''}; ROS_DOMAIN_ID "
                  f"{node.context.get_domain_id()}, "
                  f"{os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'].lower()} discovery; Ctrl-C to "
                  "stop)", file=out, flush=True)
            node.run()
        finally:
            rclpy.try_shutdown()
        total = sum(bridge.forwarded.values())
        watched = sum(1 for n in bridge.forwarded.values() if n)
        print(f"Foxglove bridge stopped: forwarded {total} message(s) on {watched} topic(s)",
              file=out, flush=True)
        return 0
    finally:
        bridge.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
