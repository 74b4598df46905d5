"""What the discovery daemon and its clients share: where a domain's daemon listens, the
request framing, the graph questions it answers and how their answers cross the socket.

One daemon per ROS domain and user, listening on a unix socket under the temp directory
(``arm_ros_daemon_<uid>/<domain>.sock``, the directory only the user can enter); a lock file
next to it is held by the live daemon for as long as it runs, so there is never more than one
and a crashed one never blocks the next (the kernel drops the lock). Requests and answers are
one JSON object per line. Nothing here imports rclpy: a client that only asks the graph (``arm
topic list``) never loads it, which is what makes it answer at once.
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import RosToolsError

#: Shut down after this long without a request [s] (ros2cli's daemon: 2 h).
DEFAULT_IDLE_TIMEOUT = 2 * 60 * 60.0
#: How long a client waits to connect and for the daemon to start answering [s].
CONNECT_TIMEOUT = 1.0

#: The graph questions the daemon answers: rclpy ``Node`` methods of these names and
#: arities, the two action ones from ``rclpy.action`` (as ros2cli's daemon serves them).
GRAPH_METHODS: dict[str, int] = {
    "get_node_names_and_namespaces": 0,
    "get_topic_names_and_types": 0,
    "get_service_names_and_types": 0,
    "get_publishers_info_by_topic": 1,
    "get_subscriptions_info_by_topic": 1,
    "count_publishers": 1,
    "count_subscribers": 1,
    "get_publisher_names_and_types_by_node": 2,
    "get_subscriber_names_and_types_by_node": 2,
    "get_service_names_and_types_by_node": 2,
    "get_client_names_and_types_by_node": 2,
    "get_action_server_names_and_types_by_node": 2,
    "get_action_client_names_and_types_by_node": 2,
}
_ENDPOINT_METHODS = {"get_publishers_info_by_topic", "get_subscriptions_info_by_topic"}


class DaemonError(RosToolsError):
    """The daemon could not be reached or started, or refused a question (one line)."""


class GraphCallError(LookupError):
    """A graph question the graph cannot answer (e.g. a node that left), as one line."""


def daemon_dir() -> Path:
    """The user's directory of daemon sockets, locks and logs."""
    return Path(tempfile.gettempdir()) / f"arm_ros_daemon_{os.getuid()}"


def socket_path(domain_id: int) -> Path:
    return daemon_dir() / f"{int(domain_id)}.sock"


def lock_path(domain_id: int) -> Path:
    return daemon_dir() / f"{int(domain_id)}.lock"


def log_path(domain_id: int) -> Path:
    """Where a spawned daemon's output goes (it has no terminal)."""
    return daemon_dir() / f"{int(domain_id)}.log"


def ensure_dir() -> Path:
    """The daemon directory, made if missing; :class:`DaemonError` if it is not safe."""
    path = daemon_dir()
    path.mkdir(mode=0o700, parents=True, exist_ok=True)
    if not is_safe_dir():
        raise DaemonError(f"{path} is not a directory of this user's alone: no daemon")
    return path


def is_safe_dir() -> bool:
    """Whether the daemon directory exists, is this user's and no one else may enter it: the
    daemon calls services for whoever connects, and a client must not trust a socket someone
    else put there."""
    try:
        st = daemon_dir().lstat()
    except FileNotFoundError:
        return False
    return stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid() and not st.st_mode & 0o077


def encode(message: dict) -> bytes:
    return (json.dumps(message, separators=(",", ":")) + "\n").encode()


def decode(line: bytes) -> dict:
    value = json.loads(line)
    if not isinstance(value, dict):
        raise ValueError("a request or answer is a JSON object")
    return value


# --------------------------------------------------------------------------- graph calls

def call_graph(node: Any, method: str, args: list) -> Any:
    """``method(*args)`` of the graph of rclpy ``node`` (one of :data:`GRAPH_METHODS`).

    Raises :class:`GraphCallError` for a node name the graph does not know (asked by node).
    """
    if GRAPH_METHODS.get(method) != len(args):
        raise GraphCallError(f"not a graph question: {method}/{len(args)}")
    from rclpy.impl.implementation_singleton import rclpy_implementation

    try:
        if method.startswith("get_action_"):
            import rclpy.action

            return getattr(rclpy.action, method)(node, *args)
        return getattr(node, method)(*args)
    except rclpy_implementation.NodeNameNonExistentError:
        raise GraphCallError(f"node '{_full_name(*args)}' is not in the graph") from None


def _full_name(name: str, namespace: str = "/") -> str:
    return namespace + ("" if namespace.endswith("/") else "/") + name


def to_wire(method: str, value: Any) -> Any:
    """The JSON form of :func:`call_graph`'s answer."""
    if method in _ENDPOINT_METHODS:
        return [_endpoint_to_wire(info) for info in value]
    if isinstance(value, int):
        return value
    if method == "get_node_names_and_namespaces":
        return [[name, namespace] for name, namespace in value]
    return [[name, list(types)] for name, types in value]


def from_wire(method: str, value: Any) -> Any:
    """:func:`to_wire`'s inverse, as rclpy returns it (endpoint infos as
    :class:`EndpointInfo`)."""
    if method in _ENDPOINT_METHODS:
        return [EndpointInfo.from_wire(item) for item in value]
    if isinstance(value, int):
        return value
    if method == "get_node_names_and_namespaces":
        return [(name, namespace) for name, namespace in value]
    return [(name, list(types)) for name, types in value]


@dataclass(frozen=True)
class EndpointQoS:
    """The offered or requested QoS of an endpoint: the policies as rmw's enum values, the
    durations in nanoseconds (what :mod:`arm_rostools.qos_adapt` reads of a profile)."""

    history: int
    depth: int
    reliability: int
    durability: int
    liveliness: int
    deadline_ns: int
    lifespan_ns: int
    liveliness_lease_duration_ns: int


@dataclass(frozen=True)
class EndpointInfo:
    """A ``TopicEndpointInfo`` as the daemon saw it; ``str()`` is rclpy's text of it (what
    ``topic info -v`` prints)."""

    node_name: str
    node_namespace: str
    topic_type: str
    topic_type_hash: str
    endpoint_type: str
    qos_profile: EndpointQoS
    text: str

    def __str__(self) -> str:
        return self.text

    @classmethod
    def from_wire(cls, item: dict) -> EndpointInfo:
        return cls(item["node_name"], item["node_namespace"], item["topic_type"],
                   item["topic_type_hash"], item["endpoint_type"],
                   EndpointQoS(**item["qos"]), item["text"])


def _endpoint_to_wire(info: Any) -> dict:
    qos = info.qos_profile

    def ns(duration: Any) -> int:
        return int(getattr(duration, "nanoseconds", duration))

    return {"node_name": info.node_name, "node_namespace": info.node_namespace,
            "topic_type": info.topic_type, "topic_type_hash": str(info.topic_type_hash),
            "endpoint_type": info.endpoint_type.name, "text": str(info),
            "qos": {"history": int(qos.history), "depth": int(qos.depth),
                    "reliability": int(qos.reliability), "durability": int(qos.durability),
                    "liveliness": int(qos.liveliness), "deadline_ns": ns(qos.deadline),
                    "lifespan_ns": ns(qos.lifespan),
                    "liveliness_lease_duration_ns": ns(qos.liveliness_lease_duration)}}
