"""``topic info``, ``topic bw`` and ``topic pub``, printing what ros2cli (Jazzy) prints.

``info`` asks the graph (the daemon's, when one runs); ``bw`` subscribes raw with the QoS of
``echo`` and ``hz``; ``pub`` publishes from this command's own node, the message filled from
YAML (:mod:`.values`), with ``ros2 topic pub``'s QoS options and loop.
"""

from __future__ import annotations

import dataclasses
import time
from typing import TextIO

from ..errors import InspectError
from ..names import qualify
from ..qos_adapt import adapt_request_to_offers
from .bw import DEFAULT_BW_WINDOW, BwReport, BwStats
from .commands import DEFAULT_TOPIC_TIMEOUT, ECHO_DEPTH, write
from .probe import DEFAULT_SPIN_TIME
from .session import GraphSession
from .values import fill_message, interface_class, parse_values

#: How long a publisher stays up after its last message, for it to reach the wire [s].
DEFAULT_KEEP_ALIVE = 0.1
#: The QoS policy keywords `topic pub` takes (rclpy's short keys, without "unknown").
QOS_PROFILES = ("default", "system_default", "sensor_data", "services_default", "parameters",
                "parameter_events", "action_status_default", "best_available")
QOS_RELIABILITY = ("system_default", "reliable", "best_effort", "best_available")
QOS_DURABILITY = ("system_default", "transient_local", "volatile", "best_available")
QOS_HISTORY = ("system_default", "keep_last", "keep_all")
QOS_LIVELINESS = ("system_default", "automatic", "manual_by_topic", "best_available")


@dataclasses.dataclass
class TopicInfo:
    """What ``topic info`` printed: the type(s) and the publisher and subscription counts."""

    types: list[str]
    publishers: int
    subscriptions: int


def topic_info(topic: str, *, domain_id: int | None = None, verbose: bool = False,
               spin_time: float = DEFAULT_SPIN_TIME, daemon: bool = False,
               out: TextIO | None = None) -> TopicInfo:
    """Print a topic's type and its publisher and subscription counts (``ros2 topic info
    [-v]``: with ``verbose`` every endpoint's node, type hash, GUID and QoS too)."""
    name = qualify(topic)
    with GraphSession(domain_id, spin_time=spin_time, daemon=daemon) as graph:
        def snapshot():
            types = dict(graph.topics(include_hidden=True)).get(name)
            if types is None:
                return None
            return (types, graph.call("count_publishers", name),
                    graph.call("count_subscribers", name))

        found = graph.settle(snapshot)
        if found is None:
            raise InspectError(f"unknown topic '{name}' in ROS domain {graph.domain_id}")
        types, publishers, subscriptions = found
        end = "\n\n" if verbose else "\n"
        text = f"Type: {types[0] if len(types) == 1 else types}{end}"
        text += f"Publisher count: {publishers}{end}"
        if verbose:
            text += "".join(f"{info}{end}"
                            for info in graph.call("get_publishers_info_by_topic", name))
        text += f"Subscription count: {subscriptions}{end}"
        if verbose:
            text += "".join(f"{info}{end}"
                            for info in graph.call("get_subscriptions_info_by_topic", name))
    write(out, text)
    return TopicInfo(list(types), publishers, subscriptions)


def topic_bw(topic: str, *, domain_id: int | None = None, window: int = DEFAULT_BW_WINDOW,
             timeout: float = DEFAULT_TOPIC_TIMEOUT, duration: float | None = None,
             daemon: bool = False, out: TextIO | None = None) -> list[BwReport]:
    """Print the received bandwidth of ``topic`` once per second (``ros2 topic bw``) until
    Ctrl-C or ``duration`` seconds; return the reports printed."""
    stats = BwStats(window)
    reports: list[BwReport] = []
    with GraphSession(domain_id, daemon=daemon, spawn=False) as graph:
        name, cls, pubs = graph.wait_for_topic(topic, timeout)
        probe = graph.probe
        probe.node.create_subscription(
            cls, name, lambda raw: stats.add(time.monotonic_ns(), len(raw)),
            adapt_request_to_offers(pubs, ECHO_DEPTH), raw=True)
        write(out, f"Subscribed to [{name}]\n")
        start = time.monotonic()
        next_report = start + 1.0
        try:
            while duration is None or time.monotonic() - start < duration:
                probe.executor.spin_once(timeout_sec=0.05)
                if time.monotonic() >= next_report:
                    next_report += 1.0
                    report = stats.report(time.monotonic_ns())
                    if report is not None:
                        reports.append(report)
                        write(out, report.format() + "\n")
        except KeyboardInterrupt:
            pass
    return reports


@dataclasses.dataclass
class PubQoS:
    """``topic pub``'s QoS arguments: a preset (rclpy's short key) and its overrides."""

    profile: str = "default"
    depth: int | None = None
    history: str | None = None
    reliability: str | None = None
    durability: str | None = None
    liveliness: str | None = None
    liveliness_lease_duration_s: float | None = None

    def to_rclpy(self):
        """The rclpy ``QoSProfile`` (ros2topic's ``profile_configure_short_keys``)."""
        from rclpy.duration import Duration
        from rclpy.qos import (
            QoSDurabilityPolicy,
            QoSHistoryPolicy,
            QoSLivelinessPolicy,
            QoSPresetProfiles,
            QoSProfile,
            QoSReliabilityPolicy,
        )

        preset = QoSPresetProfiles.get_from_short_key(self.profile)
        # a copy: the preset is rclpy's shared object
        qos = QoSProfile(**{k: getattr(preset, k) for k in (
            "history", "depth", "reliability", "durability", "lifespan", "deadline",
            "liveliness", "liveliness_lease_duration", "avoid_ros_namespace_conventions")})
        if self.history:
            qos.history = QoSHistoryPolicy.get_from_short_key(self.history)
        if self.durability:
            qos.durability = QoSDurabilityPolicy.get_from_short_key(self.durability)
        if self.reliability:
            qos.reliability = QoSReliabilityPolicy.get_from_short_key(self.reliability)
        if self.liveliness:
            qos.liveliness = QoSLivelinessPolicy.get_from_short_key(self.liveliness)
        if self.liveliness_lease_duration_s is not None \
                and self.liveliness_lease_duration_s >= 0:
            qos.liveliness_lease_duration = Duration(
                nanoseconds=int(self.liveliness_lease_duration_s * 1e9))
        if self.depth is not None and self.depth >= 0:
            qos.depth = self.depth
        elif qos.durability == QoSDurabilityPolicy.TRANSIENT_LOCAL and qos.depth == 0:
            qos.depth = 1
        return qos


def topic_pub(topic: str, type_name: str, values: str = "{}", *,
              domain_id: int | None = None, rate: float = 1.0, print_nth: int = 1,
              times: int = 0, wait_matching_subscriptions: int | None = None,
              max_wait_time: float | None = None, keep_alive: float = DEFAULT_KEEP_ALIVE,
              node_name: str | None = None, qos: PubQoS | None = None,
              out: TextIO | None = None) -> int:
    """Publish a message of ``type_name`` filled from the YAML ``values`` on ``topic``
    (``ros2 topic pub``) at ``rate`` Hz, ``times`` times (0: until Ctrl-C); return how many
    were published.

    ``wait_matching_subscriptions`` (default 1 with ``times``, else 0) subscriptions must
    match first, for at most ``max_wait_time`` s. ``header: auto`` and ``stamp: now`` are
    the current time at each publish. ``node_name``: publish from a node of that name (default
    the command's hidden one).
    """
    if rate <= 0:
        raise InspectError(f"rate must be a positive number of Hz, got {rate}")
    cls = interface_class(type_name, "msg")
    fields = parse_values(values)
    wait = int(times != 0) if wait_matching_subscriptions is None \
        else int(wait_matching_subscriptions)
    if wait == 0 and max_wait_time is not None:
        raise InspectError("--max-wait-time-secs is only effective with "
                           "--wait-matching-subscriptions, --once or --times")
    msg = cls()
    stamps = fill_message(msg, fields, expand_header_auto=True, expand_time_now=True)
    profile = (qos or PubQoS()).to_rclpy()
    with GraphSession(domain_id) as graph:
        probe = graph.probe
        name = probe.full_topic_name(topic)
        node = probe.node
        if node_name:
            import rclpy
            from rclpy.exceptions import InvalidNodeNameException

            try:
                node = rclpy.create_node(node_name, context=probe.context)
            except InvalidNodeNameException as exc:
                reason = str(exc).splitlines()[0]
                raise InspectError(f"invalid node name '{node_name}': {reason}") from None
            probe.executor.add_node(node)
        pub = node.create_publisher(cls, name, profile)
        count = 0
        try:
            _wait_for_subscriptions(pub, wait, max_wait_time, probe, out)
            write(out, "publisher: beginning loop\n")
            start = time.monotonic()
            while True:
                now = node.get_clock().now().to_msg()
                for set_stamp in stamps:
                    set_stamp(now)
                count += 1
                if print_nth and count % print_nth == 0:
                    write(out, f"publishing #{count}: {msg!r}\n\n")
                pub.publish(msg)
                if times and count >= times:
                    break
                due = start + count / rate
                while (left := due - time.monotonic()) > 0:
                    probe.executor.spin_once(timeout_sec=min(left, 0.05))
            time.sleep(keep_alive)  # for the last message to reach the wire
        except KeyboardInterrupt:
            pass
        finally:
            if node is not probe.node:
                probe.executor.remove_node(node)
                node.destroy_node()
    return count


def _wait_for_subscriptions(pub, wanted: int, max_wait: float | None, probe,
                            out: TextIO | None) -> None:
    """ros2's wait: a line each second until ``wanted`` subscriptions match the publisher."""
    start = time.monotonic()
    next_line = start
    while pub.get_subscription_count() < wanted:
        now = time.monotonic()
        if max_wait is not None and now - start >= max_wait:
            raise InspectError(f"timed out waiting for subscribers: expected {wanted} "
                               f"subscriber(s) but only got {pub.get_subscription_count()} "
                               f"within {max_wait:g} s")
        if now >= next_line:
            write(out, f"Waiting for at least {wanted} matching subscription(s)...\n")
            next_line += 1.0
        probe.executor.spin_once(timeout_sec=0.1)
