"""Test harness: launch a graph, wait for its topics, collect messages, always tear down.

The ergonomics of ``launch_pytest`` / ``launch_testing_ros.WaitForTopics``, on top of
:mod:`arm_rostools.launcher`::

    from sensor_msgs.msg import JointState
    from arm_rostools.launcher import Graph, NodeSpec
    from arm_rostools.testing import Topic, launch_graph

    graph = Graph([NodeSpec("talker", module="my_pkg.talker", parameters={"rate_hz": 100.0}),
                   NodeSpec("relay", module="my_pkg.relay")])
    with launch_graph(graph, wait_for_topics=[("/joint_states", JointState),
                                              Topic("/relayed", subscribers=False)],
                      timeout=30) as g:
        msgs = g.collector.wait_for("/relayed", count=10, timeout=10)
        assert msgs[0].header.frame_id == "..."
    assert g.processes_alive() == []        # nothing left behind

:func:`launch_graph` leases an exclusive ROS domain, starts the graph in it, creates a
:class:`Collector` (an rclpy node in its own :class:`rclpy.context.Context` bound to that
domain, spun in a background thread), and waits until every topic of ``wait_for_topics`` has a
publisher, a subscriber other than the collector (unless ``subscribers=False``), and, for the
collected topics, until the collector's subscription is matched to every publisher. (Node
*names* behind the endpoints can be discovered up to ~3 s later than the endpoints themselves,
see :data:`arm_rostools.inspect_tools.DEFAULT_SPIN_TIME`; the wait does not depend on them.) Topics given
with a message type are subscribed before the graph starts; topics without a type are subscribed
as soon as the type is discovered. Either way, with the usual volatile durability, messages a
node publishes before discovery has matched it with the collector are not delivered (DDS
semantics, as with ``ros2 topic echo``): a node whose first messages matter should wait for
subscribers (as the trace player can) or publish transient-local. On leaving the block, whatever happened in it, the processes
are stopped (SIGINT, SIGTERM, SIGKILL), their process groups reaped, the collector's context
shut down and the domain released. A node that dies during the wait or the test body makes the
harness fail fast naming it (:class:`GraphFailed`, with the node's last output lines).

:func:`graph_fixture` wraps the same as a pytest fixture.

The collector's process needs localhost-only discovery: creating a :class:`Collector` sets
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (and removes ``ROS_STATIC_PEERS``) in this
process's environment, as every graph of the project uses.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import itertools
import os
import threading
import time
from collections import defaultdict
from typing import Any, Callable, Iterable, Iterator, Mapping

from .launcher import Graph, GraphResult, GraphRun, OutputSink, load_graph
from .ros_env import DomainLease, ros_environment

__all__ = ["Topic", "Collector", "LaunchedGraph", "launch_graph", "graph_fixture",
           "HarnessError", "GraphFailed", "WaitTimeout", "resolve_message_type",
           "collector_qos"]


class HarnessError(AssertionError):
    """A harness expectation failed (a test failure, not bad user input)."""


class GraphFailed(HarnessError):
    """A node of the graph died while the test was waiting or running."""


class WaitTimeout(HarnessError, TimeoutError):
    """Topics did not become ready, or messages did not arrive, within the timeout."""


# --------------------------------------------------------------------------------------------
# Topics and message types


@dataclasses.dataclass
class Topic:
    """A topic to wait for (and, with ``collect``, to collect).

    ``msg_type``: the message class or ``"pkg/msg/Type"``; None = discovered from the graph.
    ``subscribers``: also wait for a subscriber other than the collector (None = the
    ``require_subscribers`` default of :func:`launch_graph`). ``qos``: the collector's QoS
    (default :func:`collector_qos`). ``raw``: collect serialized bytes instead of messages.
    """

    name: str
    msg_type: Any = None
    subscribers: bool | None = None
    qos: Any = None
    raw: bool = False
    collect: bool = True


def _as_topic(item: Any) -> Topic:
    if isinstance(item, Topic):
        topic = dataclasses.replace(item)
    elif isinstance(item, str):
        topic = Topic(item)
    elif isinstance(item, (tuple, list)) and len(item) == 2:
        topic = Topic(item[0], item[1])
    else:
        raise TypeError(f"wait_for_topics entries are names, (name, type) or Topic, got {item!r}")
    topic.name = _full_name(topic.name)
    if topic.msg_type is not None:
        topic.msg_type = resolve_message_type(topic.msg_type)
    return topic


def _full_name(name: str) -> str:
    if not isinstance(name, str) or not name:
        raise ValueError(f"invalid topic name {name!r}")
    return name if name.startswith("/") else "/" + name


def resolve_message_type(msg_type: Any) -> type:
    """A message class from a class, ``"pkg/msg/Type"`` or ``"pkg/Type"``."""
    if not isinstance(msg_type, str):
        return msg_type
    parts = msg_type.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"invalid message type {msg_type!r} (expected pkg/msg/Type)")
    pkg, kind, name = parts
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
        return getattr(module, name)
    except (ImportError, AttributeError):
        raise ValueError(f"unknown message type {msg_type!r}") from None


def collector_qos(depth: int = 10000):
    """Default QoS of collector subscriptions: reliable, volatile, keep last ``depth``."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy, DurabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def qos_matching_publishers(infos, depth: int = 10000):
    """A QoS that matches every publisher in ``infos`` (like ``ros2 topic echo``): reliable
    only if all are reliable, transient local only if all are."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    qos = collector_qos(depth)
    if infos and not all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos):
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    if infos and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos):
        qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
    return qos


# --------------------------------------------------------------------------------------------
# Collector

_collector_ids = itertools.count()


class Collector:
    """Subscribes in this process (own rclpy context in ``domain_id``, own spin thread) and
    accumulates messages per topic.

    ``abort`` (optional) is called while waiting; it raises to end a wait early (the harness
    uses it to fail fast when a node died).
    """

    def __init__(self, domain_id: int, *, abort: Callable[[], None] | None = None) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        os.environ.pop("ROS_STATIC_PEERS", None)
        self.domain_id = int(domain_id)
        self.abort = abort
        self._cond = threading.Condition()
        self._messages: dict[str, list] = defaultdict(list)
        self._stamps: dict[str, list[float]] = defaultdict(list)
        self._subs: dict[str, Any] = {}
        self._closed = False
        self.context = Context()
        rclpy.init(context=self.context, domain_id=self.domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)
        try:
            self.node = rclpy.create_node(
                f"_arm_test_collector_{os.getpid()}_{next(_collector_ids)}",
                context=self.context, start_parameter_services=False,
                enable_rosout=False)
            self._executor = SingleThreadedExecutor(context=self.context)
            self._executor.add_node(self.node)
        except BaseException:
            self.context.try_shutdown()
            raise
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name=f"collector-{self.domain_id}",
                                        daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException

        while not self._stop.is_set():
            try:
                self._executor.spin_once(timeout_sec=0.05)
            except ExternalShutdownException:
                break
            except Exception:  # context shut down under us during close()
                if self._stop.is_set() or not self.context.ok():
                    break
                raise

    # -- subscriptions ----------------------------------------------------------------------

    def subscribe(self, topic: str, msg_type: Any, *, qos: Any = None, raw: bool = False):
        """Start collecting ``topic`` (idempotent per topic). Returns the subscription."""
        topic = _full_name(topic)
        with self._cond:
            if topic in self._subs:
                return self._subs[topic]
        cls = resolve_message_type(msg_type)

        def on_msg(msg, topic=topic):
            with self._cond:
                self._messages[topic].append(msg)
                self._stamps[topic].append(time.monotonic())
                self._cond.notify_all()

        sub = self.node.create_subscription(cls, topic, on_msg,
                                            qos if qos is not None else collector_qos(), raw=raw)
        with self._cond:
            self._subs[topic] = sub
        return sub

    def subscribed(self, topic: str) -> bool:
        return _full_name(topic) in self._subs

    def matched_publishers(self, topic: str) -> int:
        sub = self._subs.get(_full_name(topic))
        return 0 if sub is None else sub.get_publisher_count()

    # -- messages ---------------------------------------------------------------------------

    def messages(self, topic: str) -> list:
        """Messages received so far on ``topic`` (a copy, in arrival order)."""
        with self._cond:
            return list(self._messages.get(_full_name(topic), ()))

    def receive_times(self, topic: str) -> list[float]:
        """``time.monotonic()`` at the arrival of each message of :meth:`messages`."""
        with self._cond:
            return list(self._stamps.get(_full_name(topic), ()))

    def count(self, topic: str) -> int:
        with self._cond:
            return len(self._messages.get(_full_name(topic), ()))

    def clear(self, topic: str | None = None) -> None:
        with self._cond:
            topics = [_full_name(topic)] if topic else list(self._messages)
            for t in topics:
                self._messages.pop(t, None)
                self._stamps.pop(t, None)

    def wait_for(self, topic: str, count: int = 1, timeout: float = 10.0,
                 predicate: Callable[[Any], bool] | None = None) -> list:
        """Block until ``count`` messages (matching ``predicate`` if given) are collected on
        ``topic``; return them all (the matching ones with a predicate). Raise
        :class:`WaitTimeout` on timeout, or what ``abort`` raises."""
        topic = _full_name(topic)
        if topic not in self._subs:
            raise HarnessError(f"collector: topic '{topic}' is not collected (add it to "
                               "wait_for_topics or call collector.subscribe)")
        deadline = time.monotonic() + timeout
        while True:
            with self._cond:
                got = self._messages.get(topic, [])
                sel = [m for m in got if predicate(m)] if predicate else list(got)
                if len(sel) >= count:
                    return sel
                left = deadline - time.monotonic()
                if left <= 0:
                    what = " matching the predicate" if predicate else ""
                    raise WaitTimeout(f"collector: {len(sel)} of {count} messages{what} on "
                                      f"'{topic}' after {timeout:g} s "
                                      f"(publishers matched: {self.matched_publishers(topic)})")
                self._cond.wait(min(left, 0.1))
            if self.abort is not None:
                self.abort()

    # -- graph queries ----------------------------------------------------------------------

    def publishers(self, topic: str) -> list:
        """Publisher endpoint infos of ``topic`` (the collector has none)."""
        return [i for i in self.node.get_publishers_info_by_topic(_full_name(topic))
                if not self._own(i)]

    def subscribers(self, topic: str) -> list:
        """Subscription endpoint infos of ``topic``, without the collector's own."""
        return [i for i in self.node.get_subscriptions_info_by_topic(_full_name(topic))
                if not self._own(i)]

    def _own(self, info) -> bool:
        return info.node_name == self.node.get_name() and \
            info.node_namespace == self.node.get_namespace()

    def topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        return self.node.get_topic_names_and_types()

    def node_names(self) -> list[str]:
        own = self.node.get_name()
        return sorted(ns.rstrip("/") + "/" + n for n, ns in
                      self.node.get_node_names_and_namespaces() if n != own)

    # -- shutdown ---------------------------------------------------------------------------

    def close(self) -> None:
        """Stop spinning, destroy the node, shut the context down (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        self._thread.join(timeout=5.0)
        try:
            self._executor.remove_node(self.node)
            self._executor.shutdown(timeout_sec=1.0)
            self.node.destroy_node()
        finally:
            self.context.try_shutdown()

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> "Collector":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# --------------------------------------------------------------------------------------------
# Launched graph


class LaunchedGraph:
    """What :func:`launch_graph` yields: the running graph, its domain and the collector."""

    def __init__(self, run: GraphRun, collector: Collector, domain_id: int,
                 require_subscribers: bool) -> None:
        self.run = run
        self.collector = collector
        self.domain_id = domain_id
        self.require_subscribers = require_subscribers
        #: Environment for extra processes a test starts in the same domain (e.g. the CLI).
        self.env = ros_environment(domain_id)

    @property
    def pids(self) -> dict[str, int]:
        """Node name -> pid of every node process."""
        return self.run.pids

    def processes_alive(self) -> list[int]:
        """PIDs of node processes (or members of their process groups) that still exist."""
        return self.run.processes_alive()

    def output(self, name: str, stream: str | None = None) -> list[str]:
        """Lines printed so far by node ``name``."""
        return self.run.output(name, stream)

    @property
    def result(self) -> GraphResult | None:
        """How the graph ended, once it did (None while running)."""
        return self.run.result

    def check(self) -> None:
        """Raise :class:`GraphFailed` if a node has died (not stopped by us)."""
        res = self.run.result
        if res is None or res.failed_node is None:
            return
        name = res.failed_node
        tail = self.run.output(name)[-15:]
        text = "; ".join(line.strip() for line in tail if line.strip())
        raise GraphFailed(f"graph '{self.run.graph.name}': {res.reason}"
                          + (f"; last output of '{name}': {text}" if text else ""))

    def wait_for_topics(self, topics: Iterable[Any], timeout: float = 30.0,
                        require_subscribers: bool | None = None) -> None:
        """Wait until each topic has publishers (+ subscribers) and, if collected, the
        collector's subscription is matched; raise :class:`WaitTimeout` naming what is
        missing, or :class:`GraphFailed` as soon as a node dies."""
        default_subs = self.require_subscribers if require_subscribers is None \
            else require_subscribers
        pending = {t.name: t for t in map(_as_topic, topics)}
        for t in pending.values():
            if t.collect and t.msg_type is not None:
                self.collector.subscribe(t.name, t.msg_type, qos=t.qos, raw=t.raw)
        deadline = time.monotonic() + timeout
        while pending:
            ended = self.run.result
            for name, t in list(pending.items()):
                pubs = self.collector.publishers(name)
                if not pubs:
                    continue
                if (default_subs if t.subscribers is None else t.subscribers) and \
                        not self.collector.subscribers(name):
                    continue
                if t.collect:
                    if not self.collector.subscribed(name):
                        types = sorted({i.topic_type for i in pubs})
                        if len(types) != 1:
                            raise HarnessError(f"topic '{name}' has several types: {types}; "
                                               "give the type in wait_for_topics")
                        qos = t.qos if t.qos is not None else qos_matching_publishers(pubs)
                        self.collector.subscribe(name, types[0], qos=qos, raw=t.raw)
                    if self.collector.matched_publishers(name) < len(pubs):
                        continue
                del pending[name]
            if not pending:
                break
            self.check()
            if ended is not None:
                raise GraphFailed(f"graph '{self.run.graph.name}' ended ({ended.reason}) "
                                  f"before these topics were ready: {', '.join(pending)}")
            if time.monotonic() >= deadline:
                raise WaitTimeout(self._describe_pending(pending, default_subs, timeout))
            time.sleep(0.05)

    def _describe_pending(self, pending: Mapping[str, Topic], default_subs: bool,
                          timeout: float) -> str:
        parts = []
        for name, t in pending.items():
            pubs = self.collector.publishers(name)
            subs = self.collector.subscribers(name)
            need = []
            if not pubs:
                need.append("no publisher")
            if (default_subs if t.subscribers is None else t.subscribers) and not subs:
                need.append("no subscriber")
            if pubs and t.collect and self.collector.matched_publishers(name) < len(pubs):
                need.append(f"collector matched {self.collector.matched_publishers(name)} of "
                            f"{len(pubs)} publishers (QoS incompatible?)")
            parts.append(f"'{name}': {', '.join(need) or 'not ready'}")
        known = sorted(n for n, _ in self.collector.topic_names_and_types())
        return (f"topics not ready after {timeout:g} s in domain {self.domain_id}: "
                f"{'; '.join(parts)} (topics seen: {', '.join(known) or 'none'})")

    def stop(self) -> GraphResult:
        """Stop the graph now (the context manager does it anyway)."""
        return self.run.stop()


@contextlib.contextmanager
def launch_graph(graph: "Graph | str | os.PathLike", wait_for_topics: Iterable[Any] = (), *,
                 timeout: float = 30.0, require_subscribers: bool = True,
                 domain_id: int | None = None, check_exit: bool = True,
                 sink: OutputSink | None = None, sigint_timeout: float = 5.0,
                 sigterm_timeout: float = 3.0) -> Iterator[LaunchedGraph]:
    """Launch ``graph`` (a :class:`Graph` or a graph file) in an exclusive domain, wait for
    ``wait_for_topics`` and yield a :class:`LaunchedGraph`; always tear everything down.

    ``wait_for_topics`` entries: ``"/name"``, ``("/name", MsgType or "pkg/msg/Type")`` or
    :class:`Topic`. ``timeout`` bounds the wait. ``require_subscribers``: wait for a
    subscriber other than the collector too (per topic: ``Topic(subscribers=...)``).
    ``check_exit``: when the block ends normally, raise :class:`GraphFailed` if a node died
    during it. ``domain_id``: use this domain instead of leasing one. ``sink``: receives the
    nodes' output lines (default: printed with a ``[name]`` prefix, which pytest captures).
    """
    graph = load_graph(graph)
    lease = DomainLease() if domain_id is None else None
    domain = lease.domain_id if lease is not None else int(domain_id)
    collector = None
    run = None
    try:
        handle_box: list[LaunchedGraph] = []
        collector = Collector(domain, abort=lambda: handle_box[0].check() if handle_box else None)
        topics = [_as_topic(t) for t in wait_for_topics]
        for t in topics:  # typed topics: subscribed before any node starts, nothing missed
            if t.collect and t.msg_type is not None:
                collector.subscribe(t.name, t.msg_type, qos=t.qos, raw=t.raw)
        run = graph.start(domain, sink=sink, sigint_timeout=sigint_timeout,
                          sigterm_timeout=sigterm_timeout)
        handle = LaunchedGraph(run, collector, domain, require_subscribers)
        handle_box.append(handle)
        handle.wait_for_topics(topics, timeout=timeout)
        yield handle
        if check_exit:
            handle.check()
    finally:
        try:
            if run is not None:
                run.stop("test finished")
        finally:
            try:
                if collector is not None:
                    collector.close()
            finally:
                if lease is not None:
                    lease.release()


def graph_fixture(graph: "Graph | str | os.PathLike | Callable[[], Graph]",
                  wait_for_topics: Iterable[Any] = (), *, scope: str = "function",
                  name: str | None = None, **kwargs):
    """A pytest fixture that yields a :class:`LaunchedGraph` (see :func:`launch_graph`)::

        talkers = graph_fixture(Graph.from_yaml(HERE / "graph.yaml"), ["/chatter"])

        def test_chatter(talkers):
            assert talkers.collector.wait_for("/chatter", 5)

    ``graph`` may be a callable building the graph at fixture set-up (e.g. with a fresh
    token per test). Teardown stops everything even when the test failed.
    """
    import pytest

    topics = list(wait_for_topics)

    @pytest.fixture(scope=scope, name=name)
    def _launched_graph():
        g = graph() if callable(graph) and not isinstance(graph, Graph) else graph
        with launch_graph(g, topics, **kwargs) as handle:
            yield handle

    return _launched_graph
