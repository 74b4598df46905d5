"""Launch a graph for a test, wait until its topics are ready, always tear it down.

The ergonomics of ``launch_pytest`` / ``launch_testing_ros.WaitForTopics`` on top of
:mod:`arm_rostools.launch`: :func:`launch_graph` (a context manager) and :func:`graph_fixture`
(the same as a pytest fixture) yield a :class:`LaunchedGraph`. What "ready" means, what is
guaranteed about message delivery and about teardown is in ``docs/rostools/testing.md``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import re
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import Any

from ..launch import Graph, GraphResult, GraphRun, OutputSink, load_graph
from ..qos_adapt import adapt_request_to_offers
from ..ros_env import DomainLease, ros_environment
from .collector import COLLECTOR_DEPTH, Collector, full_topic_name, message_type
from .errors import GraphFailed, HarnessError, WaitTimeout

__all__ = ["Topic", "LaunchedGraph", "launch_graph", "graph_fixture", "HarnessError",
           "GraphFailed", "WaitTimeout"]


@dataclasses.dataclass
class Topic:
    """A topic to wait for (and, with ``collect``, to collect).

    ``msg_type``: the message class or ``"pkg/msg/Type"``; None = discovered from the graph.
    ``subscribers``: also wait for a subscriber other than the collector (None = the
    ``require_subscribers`` default of :func:`launch_graph`). ``qos``: the collector's QoS
    (default: reliable, volatile, keep last 10000 when ``msg_type`` is given, else adapted to
    the publishers' offers by :func:`arm_rostools.qos_adapt.adapt_request_to_offers`).
    ``raw``: collect serialized bytes instead of messages.
    """

    name: str
    msg_type: Any = None
    subscribers: bool | None = None
    qos: Any = None
    raw: bool = False
    collect: bool = True


def _as_topic(item: Any) -> Topic:
    """A :class:`Topic` (a copy) from any ``wait_for_topics`` entry, name made absolute and
    type resolved."""
    if isinstance(item, Topic):
        topic = dataclasses.replace(item)
    elif isinstance(item, str):
        topic = Topic(item)
    elif isinstance(item, (tuple, list)) and len(item) == 2:
        topic = Topic(item[0], item[1])
    else:
        raise TypeError(f"wait_for_topics entries are names, (name, type) or Topic, got {item!r}")
    topic.name = full_topic_name(topic.name)
    if topic.msg_type is not None:
        topic.msg_type = message_type(topic.msg_type)
    return topic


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
        collector's subscription is matched (or has already received a message); raise
        :class:`WaitTimeout` naming what is missing, or :class:`GraphFailed` as soon as a
        node dies."""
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
                needs_subscribers = default_subs if t.subscribers is None else t.subscribers
                if t.collect and self.collector.subscribed(name) and self.collector.count(name) \
                        and (ended is not None or not needs_subscribers
                             or self.collector.subscribers(name)):
                    # a message arrived: the topic was ready, even if its publisher (and the
                    # graph) already finished, as a short replay can before this poll; while
                    # the graph runs, the subscribers it asks for must be seen too (under load
                    # the collector's first message can come before their discovery)
                    del pending[name]
                    continue
                pubs = self.collector.publishers(name)
                if not pubs:
                    continue
                if needs_subscribers and not self.collector.subscribers(name):
                    continue
                if t.collect:
                    if not self.collector.subscribed(name):
                        types = sorted({i.topic_type for i in pubs})
                        if len(types) != 1:
                            raise HarnessError(f"topic '{name}' has several types: {types}; "
                                               "give the type in wait_for_topics")
                        qos = t.qos if t.qos is not None else \
                            adapt_request_to_offers(pubs, COLLECTOR_DEPTH)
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

    def assert_wait_for(self, name: str, pattern: str, timeout: float = 10.0,
                        stream: str | None = None) -> re.Match:
        """Wait until a line node ``name`` printed (``stream``: "stdout" or "stderr"; None:
        either) matches the regular expression ``pattern``; the match. launch_testing's
        ``proc_output.assertWaitFor``.

        Raises:
            WaitTimeout: No line matched within ``timeout`` s (its last lines are quoted).
            GraphFailed: A node died meanwhile.
        """
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout
        while True:
            # every kept line each time: the launcher keeps the last 5000 of a node, so an
            # index into them would drift once it drops old ones
            lines = self.run.output(name, stream)
            for line in lines:
                found = regex.search(line)
                if found:
                    return found
            self.check()
            if time.monotonic() >= deadline:
                tail = "; ".join(line.strip() for line in lines[-5:] if line.strip())
                raise WaitTimeout(f"node '{name}' printed no line matching {pattern!r} within "
                                  f"{timeout:g} s (its last lines: {tail or 'none'})")
            time.sleep(0.02)

    @property
    def exit_codes(self) -> dict[str, int]:
        """Node name -> exit code, once the graph has stopped (empty while it runs)."""
        res = self.run.result
        return {} if res is None else dict(res.exit_codes)

    def assert_exit_codes(self, allowed: Iterable[int] = (0,)) -> None:
        """After the graph stopped, every node exited with a code in ``allowed``:
        launch_testing's post-shutdown ``assertExitCodes``.

        Raises:
            GraphFailed: The graph has not stopped, or a node's code is not allowed (named,
                with its last output lines).
        """
        codes = self.exit_codes
        if not codes:
            raise GraphFailed(f"graph '{self.run.graph.name}' has not stopped: no exit codes "
                              "yet (check them after the block)")
        allowed = set(allowed)
        bad = {n: c for n, c in codes.items() if c not in allowed}
        if bad:
            name = next(iter(bad))
            tail = "; ".join(line.strip() for line in self.run.output(name)[-5:]
                             if line.strip())
            raise GraphFailed(f"graph '{self.run.graph.name}': exit codes {bad} not in "
                              f"{sorted(allowed)}" + (f"; last output of '{name}': {tail}"
                                                      if tail else ""))


@contextlib.contextmanager
def launch_graph(graph: Graph | str | os.PathLike, wait_for_topics: Iterable[Any] = (), *,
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


def graph_fixture(graph: Graph | str | os.PathLike | Callable[[], Graph],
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
