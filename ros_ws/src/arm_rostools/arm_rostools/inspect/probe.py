"""Joining a ROS domain to look at it: :class:`GraphProbe`, a hidden node in its own context.

Every inspection command joins with its own rclpy context and a node named ``_arm_cli_<pid>``
(hidden, and left out of the listings like ros2cli's own node). The domain defaults to
``ROS_DOMAIN_ID`` from the environment (0 if unset); discovery is localhost-only, as in every
graph this project starts. The questions asked of the graph are
:mod:`arm_rostools.graph_query`'s, which the recorder and the Foxglove bridge share.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any

from .. import graph_query
from ..background import BackgroundNode
from ..errors import InspectError, MessageTypeError, TopicNotFoundError
from ..graph_query import TopicTypeError

#: Discovery time of `topic list` / `node list`. Measured with the Fast DDS wheels and
#: localhost discovery on the project machines (90 fresh probes against a running graph): a
#: new participant finds most others within 0.5 s, but about one time in three it finds one of
#: them only 2-3.1 s later (a lost first exchange is repaired at the next 3 s period).
DEFAULT_SPIN_TIME = 3.5
#: A listing is settled when nothing changed for this long [s] after the spin time ...
SETTLE_QUIET_S = 0.3
#: ... or this long after it, whatever still changes [s].
SETTLE_EXTRA_S = 2.0


def is_settled(age_s: float, quiet_s: float, spin_time: float) -> bool:
    """Whether a view of the graph ``age_s`` seconds after joining, unchanged for ``quiet_s``
    seconds, is what a command may print: the rule of :meth:`GraphProbe.settle`, which the
    discovery daemon (:mod:`arm_rostools.daemon`) applies from the moment it joined."""
    return age_s >= spin_time and (quiet_s >= SETTLE_QUIET_S
                                   or age_s >= spin_time + SETTLE_EXTRA_S)


def domain_from_env() -> int:
    """``ROS_DOMAIN_ID`` from the environment (0 if unset), validated."""
    text = os.environ.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return 0
    try:
        value = int(text)
    except ValueError:
        raise InspectError(f"ROS_DOMAIN_ID={text!r} is not an integer") from None
    if not 0 <= value <= 232:
        raise InspectError(f"ROS_DOMAIN_ID={value} is out of the valid range 0..232")
    return value


def full_name(topic: str, node_name: str = "_arm_cli", namespace: str = "/", *,
              what: str = "topic") -> str:
    """The full name of a topic or service (``what``) name as the node
    ``namespace/node_name`` would expand it (``chatter`` -> ``/chatter``); :class:`InspectError`
    if it is invalid."""
    from rclpy.exceptions import InvalidTopicNameException
    from rclpy.expand_topic_name import expand_topic_name
    from rclpy.validate_full_topic_name import validate_full_topic_name

    try:
        name = expand_topic_name(topic, node_name, namespace)
        validate_full_topic_name(name)
    except (InvalidTopicNameException, ValueError, Exception) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else "invalid"
        raise InspectError(f"invalid {what} name '{topic}': {reason}") from None
    return name


class GraphProbe:
    """A hidden node in its own context, joined to ``domain_id`` (default: from the env)."""

    def __init__(self, domain_id: int | None = None) -> None:
        domain = domain_from_env() if domain_id is None else int(domain_id)
        # spun here, in the command's own loops (settle, wait_for_topic, echo, hz)
        self._own = BackgroundNode(domain, "_arm_cli", spin=False)
        self.domain_id = self._own.domain_id
        self.context = self._own.context
        self.node = self._own.node
        self.executor = self._own.executor

    # graph queries
    def topics(self, include_hidden: bool = False) -> list[tuple[str, list[str]]]:
        """The domain's topics and their types, sorted."""
        return graph_query.topic_names_and_types(self.node, include_hidden=include_hidden)

    def nodes(self, include_hidden: bool = False) -> list[str]:
        """The domain's node names, sorted, without the probe's own."""
        return graph_query.node_names(self.node, include_hidden=include_hidden,
                                      own=(self.node.get_name(), self.node.get_namespace()))

    def settle(self, spin_time: float, snapshot) -> Any:
        """Let discovery run for at least ``spin_time`` s and until ``snapshot()`` has not
        changed for :data:`SETTLE_QUIET_S` (at most ``spin_time`` + :data:`SETTLE_EXTRA_S`);
        return the last snapshot."""
        start = time.monotonic()
        last = snapshot()
        changed = start
        while True:
            self.executor.spin_once(timeout_sec=0.05)
            now = time.monotonic()
            current = snapshot()
            if current != last:
                last, changed = current, now
            if is_settled(now - start, now - changed, spin_time):
                return last

    def full_topic_name(self, topic: str) -> str:
        return full_name(topic, self.node.get_name(), self.node.get_namespace())

    def wait_for_topic(self, topic: str, timeout: float,
                       publishers: Callable[[str], list] | None = None
                       ) -> tuple[str, type, list]:
        """Wait until ``topic`` has a publisher; return (full name, message class,
        publisher infos). :class:`TopicNotFoundError` after ``timeout`` s. ``publishers``:
        who asks the graph (default this probe's node; the daemon's view, which needs no
        discovery, when one runs)."""
        name = self.full_topic_name(topic)
        publishers = publishers or self.node.get_publishers_info_by_topic
        deadline = time.monotonic() + timeout
        while True:
            pubs = publishers(name)
            if pubs:
                break
            if time.monotonic() >= deadline:
                raise TopicNotFoundError(
                    f"topic '{name}' not found: no publisher seen in ROS domain "
                    f"{self.domain_id} within {timeout:g} s (localhost discovery; is "
                    "ROS_DOMAIN_ID the one the graph printed?)")
            self.executor.spin_once(timeout_sec=0.05)
        try:
            cls = graph_query.message_type(graph_query.publisher_type(name, pubs))
        except (TopicTypeError, MessageTypeError) as exc:
            raise InspectError(str(exc)) from None
        return name, cls, pubs

    def close(self) -> None:
        self._own.close()

    def __enter__(self) -> GraphProbe:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

