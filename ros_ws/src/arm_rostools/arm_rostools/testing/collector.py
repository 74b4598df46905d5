"""The harness's subscriber: an rclpy node in its own context that collects messages per topic.

Its own :class:`rclpy.context.Context` bound to the graph's domain (and its own spin thread)
lets several graphs run in one pytest process without sharing discovery or executors. Tests
block on :meth:`Collector.wait_for`, which waits on a condition notified by each message, not
on a timer. Creating a collector sets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (and removes
``ROS_STATIC_PEERS``) in this process's environment, as every graph of the project uses.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

from ..background import BackgroundNode
from ..errors import MessageTypeError
from ..msgtypes import message_class
from ..qos_adapt import reliable_volatile
from .errors import HarnessError, WaitTimeout

#: History depth of collector subscriptions: deep enough that no test loses a message.
COLLECTOR_DEPTH = 10000


def full_topic_name(name: str) -> str:
    """``/name`` for ``name`` (the harness accepts relative names for the root namespace)."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"invalid topic name {name!r}")
    return name if name.startswith("/") else "/" + name


def message_type(msg_type: Any) -> type:
    """A message class from a class, ``"pkg/msg/Type"`` or ``"pkg/Type"``.

    The lookup is :func:`arm_rostools.msgtypes.message_class`; a bad name stays a
    ``ValueError`` for tests (the harness raised that before there was one lookup)."""
    if not isinstance(msg_type, str):
        return msg_type
    try:
        return message_class(msg_type)
    except MessageTypeError as exc:
        raise ValueError(str(exc)) from None


class Collector(BackgroundNode):
    """Subscribes in this process (own rclpy context in ``domain_id``, own spin thread:
    :class:`arm_rostools.background.BackgroundNode`) and accumulates messages per topic.

    ``abort`` (optional) is called while waiting; it raises to end a wait early (the harness
    uses it to fail fast when a node died).
    """

    def __init__(self, domain_id: int, *, abort: Callable[[], None] | None = None) -> None:
        self.abort = abort
        self._messages: dict[str, list] = defaultdict(list)
        self._stamps: dict[str, list[float]] = defaultdict(list)
        self._subs: dict[str, Any] = {}
        super().__init__(domain_id, "_arm_test_collector")
        self._cond = self.lock

    # -- subscriptions ----------------------------------------------------------------------

    def subscribe(self, topic: str, msg_type: Any, *, qos: Any = None, raw: bool = False):
        """Start collecting ``topic`` (idempotent per topic). Returns the subscription."""
        topic = full_topic_name(topic)
        with self._cond:
            if topic in self._subs:
                return self._subs[topic]
        cls = message_type(msg_type)

        def on_msg(msg, topic=topic):
            with self._cond:
                self._messages[topic].append(msg)
                self._stamps[topic].append(time.monotonic())
                self._cond.notify_all()

        if qos is None:
            qos = reliable_volatile(COLLECTOR_DEPTH)
        sub = self.node.create_subscription(cls, topic, on_msg, qos, raw=raw)
        with self._cond:
            self._subs[topic] = sub
        return sub

    def subscribed(self, topic: str) -> bool:
        """Whether :meth:`subscribe` was called for ``topic``."""
        return full_topic_name(topic) in self._subs

    def matched_publishers(self, topic: str) -> int:
        """Publishers our subscription is matched with (0 if not subscribed): a publisher is
        discovered before it is matched, and only matched ones deliver."""
        sub = self._subs.get(full_topic_name(topic))
        return 0 if sub is None else sub.get_publisher_count()

    # -- messages ---------------------------------------------------------------------------

    def messages(self, topic: str) -> list:
        """Messages received so far on ``topic`` (a copy, in arrival order)."""
        with self._cond:
            return list(self._messages.get(full_topic_name(topic), ()))

    def receive_times(self, topic: str) -> list[float]:
        """``time.monotonic()`` at the arrival of each message of :meth:`messages`."""
        with self._cond:
            return list(self._stamps.get(full_topic_name(topic), ()))

    def count(self, topic: str) -> int:
        """How many messages were received on ``topic`` (without copying them)."""
        with self._cond:
            return len(self._messages.get(full_topic_name(topic), ()))

    def clear(self, topic: str | None = None) -> None:
        """Forget the messages received so far (of ``topic``, or of every topic)."""
        with self._cond:
            topics = [full_topic_name(topic)] if topic else list(self._messages)
            for t in topics:
                self._messages.pop(t, None)
                self._stamps.pop(t, None)

    def wait_for(self, topic: str, count: int = 1, timeout: float = 10.0,
                 predicate: Callable[[Any], bool] | None = None) -> list:
        """Block until ``count`` messages (matching ``predicate`` if given) are collected on
        ``topic``; return them all (the matching ones with a predicate). Raise
        :class:`WaitTimeout` on timeout, or what ``abort`` raises."""
        topic = full_topic_name(topic)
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
        return super().publishers(full_topic_name(topic))

    def subscribers(self, topic: str) -> list:
        """Subscription endpoint infos of ``topic``, without the collector's own."""
        return super().subscribers(full_topic_name(topic))

    def topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        """Every topic discovered in the domain, with its type names."""
        return self.node.get_topic_names_and_types()

    def node_names(self) -> list[str]:
        """Fully qualified names of the nodes discovered, without the collector."""
        own = self.node.get_name()
        return sorted(ns.rstrip("/") + "/" + n for n, ns in
                      self.node.get_node_names_and_namespaces() if n != own)
