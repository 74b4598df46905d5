"""The ROS-free half of the Foxglove bridge: topic specs, channels and the WebSocket server.

:class:`FoxgloveBridge` owns a ``foxglove-sdk`` WebSocket server (Foxglove WebSocket protocol,
subprotocol ``foxglove.websocket.v1``) in a context of its own, and one channel per served ROS
topic: message encoding ``cdr``, schema name the ROS type (``sensor_msgs/msg/JointState``),
schema encoding and text exactly what the bag writer stores
(:func:`arm_rostools.bags.schema.message_definition`: ``ros2msg``, or ``ros2idl`` for a type
with no .msg file). :meth:`FoxgloveBridge.publish` hands the serialized CDR bytes of a ROS
message to the channel unchanged (no decoding, no re-encoding).

It also keeps the *demand*: which topics at least one WebSocket client subscribes to. The
server's listener callbacks run on the SDK's own threads; they only update the demand and call
``on_demand_change`` (the node wakes its executor with it), so every ROS call stays in the
node's thread (:mod:`.node`). Nothing here imports rclpy. Behaviour: ``docs/rostools/foxglove.md``.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

from ..bags.schema import DefinitionNotFound, message_definition
from ..errors import MessageTypeError, ParameterError, RosToolsError
from ..msgtypes import full_type_name, split_type_name
from ..names import qualify

__all__ = ["BridgeError", "DEFAULT_HOST", "DEFAULT_NODE_NAME", "DEFAULT_PORT", "FoxgloveBridge",
           "TopicSpec", "channel_schema", "check_port", "parse_topic_spec"]

#: The Foxglove WebSocket default (the app's "Foxglove WebSocket" connection offers it).
DEFAULT_PORT = 8765
#: Loopback only by default: the bridge has no authentication.
DEFAULT_HOST = "127.0.0.1"
#: The bridge node's name (and the program name of ``python -m arm_rostools.foxglove``).
DEFAULT_NODE_NAME = "arm_foxglove"
#: The channels' message encoding: ROS 2 messages are served as their CDR bytes.
MESSAGE_ENCODING = "cdr"


class BridgeError(RosToolsError):
    """Bad bridge input (a topic spec, a type without definition, a port in use); one line."""


@dataclass(frozen=True)
class TopicSpec:
    """A topic to serve: its absolute name and, when known up front, its ROS type
    (``pkg/msg/Type``); ``type_name`` None means "the type the graph shows"."""

    topic: str
    type_name: str | None = None

    def arg(self) -> str:
        """The command-line form :func:`parse_topic_spec` reads back (``TOPIC[:TYPE]``)."""
        return self.topic if self.type_name is None else f"{self.topic}:{self.type_name}"


def parse_topic_spec(text: str) -> TopicSpec:
    """``/topic:pkg/msg/Type`` or ``/topic`` (type from discovery) -> :class:`TopicSpec`.

    Topic names never contain ``:``, so the first one separates the type. Raises
    :class:`BridgeError` for an empty name or a malformed type.
    """
    name, sep, type_name = str(text).partition(":")
    name = name.strip()
    if not name or name == "/" or any(c.isspace() for c in name):
        raise BridgeError(f"topic '{text}': expected TOPIC or TOPIC:pkg/msg/Type")
    if not sep:
        return TopicSpec(qualify(name))
    try:
        full = full_type_name(type_name.strip())
    except MessageTypeError:
        raise BridgeError(f"topic '{text}': malformed message type '{type_name}' "
                          "(expected pkg/msg/Type)") from None
    return TopicSpec(qualify(name), full)


def channel_schema(type_name: str) -> tuple[str, str, bytes]:
    """``(schema name, schema encoding, schema data)`` of the channel of a ROS type: the bag
    writer's definition (one source: :func:`arm_rostools.bags.schema.message_definition`).

    Raises :class:`BridgeError` when the type is not a message type or no interface file of it
    is installed (Foxglove cannot decode a channel without its schema).
    """
    try:
        full = full_type_name(type_name)
        if split_type_name(full)[1] != "msg":
            raise MessageTypeError(f"'{type_name}' is not a message type")
        encoding, text = message_definition(full)
    except MessageTypeError as exc:
        raise BridgeError(str(exc)) from None
    except DefinitionNotFound:
        raise BridgeError(f"message type '{type_name}': no .msg or .idl definition installed "
                          "(looked in AMENT_PREFIX_PATH and the interpreter's share/)") from None
    return full, encoding, text.encode("utf-8")


def check_port(port: int) -> int:
    """``port`` if it is 0 (any free port) to 65535, else :class:`ParameterError`."""
    if not isinstance(port, int) or isinstance(port, bool) or not 0 <= port <= 65535:
        raise ParameterError(f"port must be 0-65535 (0: any free port), got {port!r}")
    return port


class FoxgloveBridge:
    """A Foxglove WebSocket server with one ``cdr`` channel per served ROS topic.

    Args:
        host: Address to bind (``127.0.0.1``: this machine only; ``0.0.0.0``: every interface).
        port: TCP port; 0 picks a free one (:attr:`port` says which).
        name: The server name clients show.
        on_demand_change: Called (on an SDK thread) whenever the set of subscribed topics
            changes; it must only wake the owner up (see the module docstring).

    Raises :class:`BridgeError` when the port cannot be bound (one line naming it).
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *,
                 name: str = "arm foxglove bridge",
                 on_demand_change: Callable[[], None] | None = None,
                 message_backlog_size: int | None = None) -> None:
        import foxglove

        check_port(port)
        self.host = host
        self._lock = threading.Lock()
        self._demand: dict[str, int] = {}  # topic -> subscribed clients
        self._on_demand_change = on_demand_change
        self._channels: dict[str, object] = {}
        self.types: dict[str, str] = {}  #: topic -> ROS type of the advertised channel
        self.forwarded: dict[str, int] = {}  #: topic -> messages handed to the server
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(
                name=name, host=host, port=port, context=self._context,
                server_listener=_Listener(self), message_backlog_size=message_backlog_size)
        except RuntimeError as exc:
            text = str(exc)
            if "in use" in text:
                raise BridgeError(f"cannot serve on {host}:{port}: the port is in use (another "
                                  "bridge or Foxglove server?); choose one with --port") from None
            raise BridgeError(f"cannot serve on {host}:{port}: "
                              f"{text.removeprefix('FoxgloveError: ')}") from None
        self.port: int = int(self._server.port)

    @property
    def url(self) -> str:
        """``ws://HOST:PORT`` to give Foxglove or Lichtblick."""
        host = "localhost" if self.host in ("127.0.0.1", "::1", "localhost") else self.host
        return f"ws://{host}:{self.port}"

    # -- channels ------------------------------------------------------------------------------
    def advertise(self, topic: str, type_name: str) -> None:
        """Create (advertise to every client) the channel of ``topic``; a topic already
        advertised is left as it is. Raises :class:`BridgeError` (see :func:`channel_schema`)."""
        import foxglove

        if topic in self._channels:
            return
        name, encoding, data = channel_schema(type_name)
        channel = foxglove.Channel(topic, message_encoding=MESSAGE_ENCODING,
                                   schema=foxglove.Schema(name=name, encoding=encoding, data=data),
                                   context=self._context)
        self._channels[topic] = channel
        self.types[topic] = name
        self.forwarded[topic] = 0

    def is_advertised(self, topic: str) -> bool:
        return topic in self._channels

    @property
    def topics(self) -> list[str]:
        """The advertised topics, in the order they were advertised."""
        return list(self._channels)

    def publish(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """Send one serialized message (its CDR bytes, unchanged) to the clients subscribed to
        ``topic``'s channel, stamped ``log_time_ns`` (the bridge's receive time)."""
        self._channels[topic].log(data, log_time=log_time_ns)
        self.forwarded[topic] += 1

    # -- demand (SDK threads) --------------------------------------------------------------------
    def demanded(self) -> set[str]:
        """Topics at least one client subscribes to now (thread-safe snapshot)."""
        with self._lock:
            return {t for t, n in self._demand.items() if n > 0}

    def _change_demand(self, topic: str, delta: int) -> None:
        with self._lock:
            self._demand[topic] = max(0, self._demand.get(topic, 0) + delta)
        if self._on_demand_change is not None:
            self._on_demand_change()

    # -- end ---------------------------------------------------------------------------------------
    def close(self) -> None:
        """Unadvertise every channel and stop the server (idempotent)."""
        for channel in self._channels.values():
            channel.close()
        self._channels.clear()
        server, self._server = getattr(self, "_server", None), None
        if server is not None:
            server.stop()

    def __enter__(self) -> FoxgloveBridge:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _Listener:
    """The SDK's ``ServerListener``: client (un)subscriptions update the bridge's demand."""

    def __init__(self, bridge: FoxgloveBridge) -> None:
        self._bridge = bridge

    def on_subscribe(self, client, channel) -> None:  # noqa: ARG002 - SDK API
        self._bridge._change_demand(channel.topic, +1)

    def on_unsubscribe(self, client, channel) -> None:  # noqa: ARG002 - SDK API
        self._bridge._change_demand(channel.topic, -1)

