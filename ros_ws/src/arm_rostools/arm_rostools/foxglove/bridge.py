"""The ROS-free half of the Foxglove bridge: topic specs, channels and the WebSocket server.

:class:`FoxgloveBridge` owns a ``foxglove-sdk`` WebSocket server (Foxglove WebSocket protocol v1,
subprotocol ``foxglove.sdk.v1``) in a context of its own, and one channel per served ROS
topic: message encoding ``cdr``, schema name the ROS type (``sensor_msgs/msg/JointState``),
schema encoding and text exactly what the bag writer stores
(:func:`arm_rostools.bags.schema.message_definition`: ``ros2msg``, or ``ros2idl`` for a type
with no .msg file). :meth:`FoxgloveBridge.publish` hands the serialized CDR bytes of a ROS
message to the channel unchanged (no decoding, no re-encoding).

The SDK accepts only the subprotocol name ``foxglove.sdk.v1`` and answers the old name of the
same protocol, ``foxglove.websocket.v1`` (what Lichtblick before December 2025 offers), with a
bare HTTP 400 ("Missing expected sec-websocket-protocol header") that the app does not show and
the bridge does not hear of; it cannot be configured. So the bridge's port is a
:class:`_SubprotocolGate` of its own: it reads each connection's HTTP upgrade request, answers a
client that offers only the old name with an HTTP 400 whose body says what to update (and one
line on ``on_refused``, stderr by default), and relays every other connection, bytes unchanged
both ways, to the SDK's server on a loopback port of its own.

It also keeps the *demand*: which topics at least one WebSocket client subscribes to. The
server's listener callbacks run on the SDK's own threads; they only update the demand and call
``on_demand_change`` (the node wakes its executor with it), so every ROS call stays in the
node's thread (:mod:`.node`). Nothing here imports rclpy. Behaviour: ``docs/rostools/foxglove.md``.
"""

from __future__ import annotations

import errno
import socket
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass

from ..bags.schema import DefinitionNotFound, message_definition
from ..errors import MessageTypeError, ParameterError, RosToolsError
from ..msgtypes import full_type_name, split_type_name
from ..names import qualify

__all__ = ["BridgeError", "DEFAULT_HOST", "DEFAULT_NODE_NAME", "DEFAULT_PORT", "FoxgloveBridge",
           "OLD_SUBPROTOCOL", "OLD_SUBPROTOCOL_ANSWER", "SUBPROTOCOL", "TopicSpec",
           "channel_schema", "check_port", "parse_topic_spec"]

#: The Foxglove WebSocket default (the app's "Foxglove WebSocket" connection offers it).
DEFAULT_PORT = 8765
#: Loopback only by default: the bridge has no authentication.
DEFAULT_HOST = "127.0.0.1"
#: The bridge node's name (and the program name of ``python -m arm_rostools.foxglove``).
DEFAULT_NODE_NAME = "arm_foxglove"
#: The channels' message encoding: ROS 2 messages are served as their CDR bytes.
MESSAGE_ENCODING = "cdr"
#: The WebSocket subprotocol the SDK's server speaks, and the old name of the same protocol.
SUBPROTOCOL = "foxglove.sdk.v1"
OLD_SUBPROTOCOL = "foxglove.websocket.v1"
#: The body of the answer to a client that offers only :data:`OLD_SUBPROTOCOL`.
OLD_SUBPROTOCOL_ANSWER = (
    f"This Foxglove bridge speaks the WebSocket subprotocol {SUBPROTOCOL}: the Foxglove "
    f"WebSocket protocol v1 under its current name. This client offered only "
    f"{OLD_SUBPROTOCOL}, the old name of the same protocol. Update the app: current Foxglove "
    "releases connect, and so does Lichtblick from the release with "
    "lichtblick-suite/lichtblick#819 (December 2025) on; a script's WebSocket client connects "
    f"with the subprotocol {SUBPROTOCOL}.\n")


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
        on_refused: Called (on a gate thread) with one line when a client offering only the old
            subprotocol name is refused; default: the line on stderr.

    Raises :class:`BridgeError` when the port cannot be bound (one line naming it).
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *,
                 name: str = "arm foxglove bridge",
                 on_demand_change: Callable[[], None] | None = None,
                 message_backlog_size: int | None = None,
                 on_refused: Callable[[str], None] | None = None) -> None:
        import foxglove

        check_port(port)
        self.host = host
        self._lock = threading.Lock()
        self._demand: dict[str, int] = {}  # topic -> subscribed clients
        self._on_demand_change = on_demand_change
        self._channels: dict[str, object] = {}
        self.types: dict[str, str] = {}  #: topic -> ROS type of the advertised channel
        self.forwarded: dict[str, int] = {}  #: topic -> messages handed to the server
        listener = _listen(host, port)  # first: a port in use is an error before anything runs
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(
                name=name, host="127.0.0.1", port=0, context=self._context,
                server_listener=_Listener(self), message_backlog_size=message_backlog_size)
        except RuntimeError as exc:
            listener.close()
            raise BridgeError(f"cannot start the WebSocket server: "
                              f"{str(exc).removeprefix('FoxgloveError: ')}") from None
        self._gate = _SubprotocolGate(listener, int(self._server.port),
                                      on_refused or _print_to_stderr)
        self.port: int = int(listener.getsockname()[1])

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
        """Stop accepting connections, unadvertise every channel, stop the server and end the
        relayed connections once the server has closed them (idempotent)."""
        gate = getattr(self, "_gate", None)
        if gate is not None:
            gate.stop_accepting()
        for channel in self._channels.values():
            channel.close()
        self._channels.clear()
        server, self._server = getattr(self, "_server", None), None
        if server is not None:
            server.stop()
        if gate is not None:
            gate.close_links()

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


def _print_to_stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _listen(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host:port`` (SO_REUSEADDR: a restarted bridge need not wait
    out the last one's TIME_WAIT), or a one-line :class:`BridgeError`."""
    try:
        family = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM,
                                    flags=socket.AI_PASSIVE)[0][0]
        return socket.create_server((host, port), family=family, backlog=16)
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            raise BridgeError(f"cannot serve on {host}:{port}: the port is in use (another "
                              "bridge or Foxglove server?); choose one with --port") from None
        raise BridgeError(f"cannot serve on {host}:{port}: {exc.strerror or exc}") from None


def _offered_subprotocols(head: bytes) -> list[str]:
    """The subprotocols an HTTP upgrade request offers: every ``Sec-WebSocket-Protocol`` header
    (case-insensitive name, comma-separated values, RFC 6455 section 4.1), in order."""
    out = []
    for line in head.decode("latin-1").split("\r\n")[1:]:
        name, sep, value = line.partition(":")
        if sep and name.strip().lower() == "sec-websocket-protocol":
            out += [v.strip() for v in value.split(",") if v.strip()]
    return out


class _SubprotocolGate:
    """The bridge's listening socket in front of the SDK's server (module docstring).

    One thread accepts; each connection gets a thread that reads the HTTP request head (at most
    :attr:`HEAD_LIMIT` bytes within :attr:`HANDSHAKE_TIMEOUT_S`), then either answers it (only
    the old subprotocol name offered) or opens a connection to the SDK's loopback port, writes
    the head there and relays: that thread copies client to server, a second one server to
    client, each end's EOF passed on as a half-close. Relaying keeps TCP's flow control end to
    end, so a slow client still fills the SDK's per-client queue, which drops the oldest
    messages as before.
    """

    HEAD_LIMIT = 65536
    HANDSHAKE_TIMEOUT_S = 10.0
    #: How long :meth:`close_links` waits for the SDK to close a relayed connection itself.
    CLOSE_GRACE_S = 2.0
    CHUNK = 65536

    def __init__(self, listener: socket.socket, upstream_port: int,
                 on_refused: Callable[[str], None]) -> None:
        self._listener = listener
        self._upstream = ("127.0.0.1", upstream_port)
        self._on_refused = on_refused
        self._lock = threading.Lock()
        self._links: dict[int, tuple[socket.socket, socket.socket, threading.Event]] = {}
        self._threads: list[threading.Thread] = []
        self._accepting = True
        self._acceptor = threading.Thread(target=self._accept, name="foxglove-gate",
                                          daemon=True)
        self._acceptor.start()

    def _spawn(self, target: Callable[..., None], *args: object) -> None:
        thread = threading.Thread(target=target, args=args, daemon=True)
        with self._lock:
            self._threads = [t for t in self._threads if t.is_alive()]
            self._threads.append(thread)
        thread.start()

    def _accept(self) -> None:
        while self._accepting:
            try:
                client, peer = self._listener.accept()
            except OSError:
                return  # the listener was shut down
            self._spawn(self._serve, client, peer)

    def _serve(self, client: socket.socket, peer: tuple) -> None:
        try:
            client.settimeout(self.HANDSHAKE_TIMEOUT_S)
            head = b""
            while b"\r\n\r\n" not in head and len(head) < self.HEAD_LIMIT:
                data = client.recv(self.CHUNK)
                if not data:
                    client.close()
                    return
                head += data
            offered = _offered_subprotocols(head)
            if OLD_SUBPROTOCOL in offered and SUBPROTOCOL not in offered:
                self._refuse(client, peer, offered)
                return
            upstream = socket.create_connection(self._upstream, timeout=self.HANDSHAKE_TIMEOUT_S)
        except OSError:
            client.close()  # a client that went away or timed out, or the server is stopping
            return
        client.settimeout(None)
        upstream.settimeout(None)
        done = threading.Event()
        with self._lock:
            self._links[id(client)] = (client, upstream, done)
        try:
            upstream.sendall(head)
            self._spawn(self._downstream, upstream, client, done)
            _copy(client, upstream)
            done.wait()
        except OSError:
            pass
        finally:
            with self._lock:
                self._links.pop(id(client), None)
            client.close()
            upstream.close()

    @staticmethod
    def _downstream(upstream: socket.socket, client: socket.socket,
                    done: threading.Event) -> None:
        try:
            _copy(upstream, client)
        finally:
            done.set()

    def _refuse(self, client: socket.socket, peer: tuple, offered: list[str]) -> None:
        body = OLD_SUBPROTOCOL_ANSWER.encode()
        try:
            client.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Type: text/plain; "
                           b"charset=utf-8\r\nContent-Length: %d\r\nConnection: close\r\n\r\n"
                           % len(body) + body)
            client.shutdown(socket.SHUT_WR)
        except OSError:
            pass
        finally:
            client.close()
        self._on_refused(
            f"Foxglove bridge: refused the WebSocket client at {peer[0]}:{peer[1]}: it offered "
            f"the subprotocol {', '.join(offered)}; this bridge speaks {SUBPROTOCOL} (the same "
            "protocol v1 under its current name): update Foxglove or Lichtblick "
            "(docs/rostools/foxglove.md, 'Which app versions')")

    def stop_accepting(self) -> None:
        """Close the listening socket (idempotent); connections already relayed go on."""
        self._accepting = False
        try:
            self._listener.shutdown(socket.SHUT_RDWR)  # wakes the blocked accept() on Linux
        except OSError:
            pass
        self._listener.close()
        self._acceptor.join(timeout=self.HANDSHAKE_TIMEOUT_S)

    def close_links(self) -> None:
        """After the server stopped: wait up to :attr:`CLOSE_GRACE_S` for it to have closed each
        relayed connection (its close frame passed on), then shut every socket down and join
        the threads."""
        with self._lock:
            links = list(self._links.values())
        for client, upstream, done in links:
            done.wait(self.CLOSE_GRACE_S)
            for sock in (client, upstream):
                try:
                    sock.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
        with self._lock:
            threads = list(self._threads)
        for thread in threads:
            thread.join(timeout=self.HANDSHAKE_TIMEOUT_S)


def _copy(src: socket.socket, dst: socket.socket) -> None:
    """Copy ``src`` to ``dst`` until ``src``'s EOF (or either fails), then half-close ``dst``."""
    try:
        while True:
            data = src.recv(_SubprotocolGate.CHUNK)
            if not data:
                break
            dst.sendall(data)
    except OSError:
        pass
    finally:
        try:
            dst.shutdown(socket.SHUT_WR)
        except OSError:
            pass
