"""Asking a domain's discovery daemon, and starting, stopping and checking it.

:class:`DaemonClient` is one connection; :meth:`DaemonClient.graph` gives a :class:`DaemonGraph`,
which has the graph methods of an rclpy node (so :mod:`arm_rostools.graph_query` takes it) and
answers from the daemon's view. Nothing here imports rclpy. A daemon is started as its own
process (``python -m arm_rostools.daemon``) in its own session, so it outlives the command that
started it; its output goes to :func:`~.protocol.log_path`.
"""

from __future__ import annotations

import base64
import fcntl
import os
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from typing import Any

from . import protocol
from .protocol import DaemonError

#: How long a graph question may wait for a young daemon to settle, beyond its spin time [s].
ANSWER_MARGIN_S = 10.0
#: How long `start` waits for a spawned daemon to answer, `stop` for it to leave [s].
START_STOP_TIMEOUT = 10.0

#: Daemons this process spawned, by domain: reaped when they stop (no zombie children).
_spawned: dict[int, subprocess.Popen] = {}


@dataclass(frozen=True)
class DaemonStatus:
    """What a running daemon reports: who it is, how long it has run [s], the graph questions
    it answered, how many of those waited for its discovery to settle, the services it
    called."""

    pid: int
    domain_id: int
    node_name: str
    node_namespace: str
    uptime_s: float
    answered: int
    waited: int
    calls: int
    idle_timeout_s: float
    socket: str

    def format(self) -> str:
        """``ros2 daemon status``'s line, then the details."""
        ns = self.node_namespace
        node = ns + ("" if ns.endswith("/") else "/") + self.node_name
        return ("The daemon is running\n"
                f"  ROS domain: {self.domain_id}\n  pid: {self.pid}\n  node: {node}\n"
                f"  up: {self.uptime_s:.1f} s\n"
                f"  queries answered: {self.answered} ({self.waited} waited for discovery)\n"
                f"  services called: {self.calls}\n"
                f"  idle timeout: {self.idle_timeout_s:g} s\n  socket: {self.socket}\n")


class DaemonClient:
    """One connection to the daemon of a domain; use :meth:`connect`."""

    def __init__(self, sock: socket.socket, domain_id: int) -> None:
        self._sock = sock
        self._file = sock.makefile("rb")
        self.domain_id = int(domain_id)

    @classmethod
    def connect(cls, domain_id: int,
                timeout: float = protocol.CONNECT_TIMEOUT) -> DaemonClient | None:
        """A connection to the domain's daemon, or None when none answers."""
        path = protocol.socket_path(domain_id)
        if not protocol.is_safe_dir() or not path.exists():
            return None
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        sock.settimeout(timeout)
        try:
            sock.connect(str(path))
        except OSError:  # a socket file of a daemon that died, or one going away
            sock.close()
            return None
        return cls(sock, domain_id)

    def request(self, message: dict, timeout: float = protocol.CONNECT_TIMEOUT) -> Any:
        """Send one request, return its ``result``; :class:`DaemonError` on a refusal or a
        lost connection."""
        return self.exchange(message, timeout)["result"]

    def exchange(self, message: dict, timeout: float = protocol.CONNECT_TIMEOUT) -> dict:
        """Send one request, return the whole answer (``result``, ``waited_s``)."""
        self._sock.settimeout(timeout)
        try:
            self._sock.sendall(protocol.encode(message))
            line = self._file.readline()
        except OSError as exc:
            raise DaemonError(f"the daemon of ROS domain {self.domain_id} did not answer: "
                              f"{exc}") from None
        if not line:
            raise DaemonError(f"the daemon of ROS domain {self.domain_id} closed the "
                              "connection")
        answer = protocol.decode(line)
        if not answer.get("ok"):
            raise DaemonError(str(answer.get("error")))
        return answer

    def status(self) -> DaemonStatus:
        return DaemonStatus(**self.request({"op": "status"}))

    def graph(self, spin_time: float) -> DaemonGraph:
        """The daemon's graph; each question waits, if the daemon is younger than
        ``spin_time`` s, until its view is settled."""
        return DaemonGraph(self, spin_time)

    def call_service(self, service: str, type_name: str, request: bytes,
                     timeout: float) -> bytes | None:
        """Call ``service`` (``pkg/srv/Name``) from the daemon's node with a serialized
        request; the serialized response, or None when no server appears within ``timeout``
        s. :class:`DaemonError` if the server does not answer in time."""
        answer = self.request({"op": "call", "service": service, "type": type_name,
                               "request": base64.b64encode(request).decode(),
                               "timeout": float(timeout)},
                              timeout=2 * float(timeout) + ANSWER_MARGIN_S)
        return None if answer is None else base64.b64decode(answer)

    def stop(self) -> None:
        self.request({"op": "stop"})

    def close(self) -> None:
        self._file.close()
        self._sock.close()

    def __enter__(self) -> DaemonClient:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class DaemonGraph:
    """The graph methods of an rclpy node, answered by the daemon (endpoint infos as
    :class:`~.protocol.EndpointInfo`). ``waited_s``: how long the answers waited for the
    daemon's discovery to settle, in total [s]."""

    def __init__(self, client: DaemonClient, spin_time: float) -> None:
        self.client = client
        self.spin_time = float(spin_time)
        self.waited_s = 0.0

    def call(self, method: str, *args: Any) -> Any:
        """``method(*args)`` as rclpy's node returns it (one of
        :data:`~.protocol.GRAPH_METHODS`)."""
        answer = self.client.exchange(
            {"op": "graph", "method": method, "args": list(args), "spin_time": self.spin_time},
            timeout=self.spin_time + ANSWER_MARGIN_S)
        self.waited_s += float(answer.get("waited_s", 0.0))
        return protocol.from_wire(method, answer["result"])

    def get_node_names_and_namespaces(self) -> list[tuple[str, str]]:
        return self.call("get_node_names_and_namespaces")

    def get_topic_names_and_types(self) -> list[tuple[str, list[str]]]:
        return self.call("get_topic_names_and_types")

    def get_publishers_info_by_topic(self, topic_name: str) -> list[protocol.EndpointInfo]:
        return self.call("get_publishers_info_by_topic", topic_name)


# --------------------------------------------------------------------------- lifecycle

def is_running(domain_id: int) -> bool:
    """Whether a daemon holds the domain's lock (alive, maybe not answering yet)."""
    if not protocol.is_safe_dir():
        return False
    try:
        fd = os.open(protocol.lock_path(domain_id), os.O_RDWR)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)  # also releases the lock if we got it
    return False


def spawn_daemon(domain_id: int, idle_timeout: float = protocol.DEFAULT_IDLE_TIMEOUT) -> bool:
    """Start the domain's daemon in the background unless one runs; do not wait for it.
    Returns whether a process was started (a second one started at the same moment leaves
    at once: the lock decides)."""
    from ..ros_env import ros_environment

    if is_running(domain_id):
        return False
    protocol.ensure_dir()
    with open(protocol.log_path(domain_id), "ab") as log:
        _spawned[int(domain_id)] = subprocess.Popen(
            [sys.executable, "-m", "arm_rostools.daemon", "--domain-id", str(int(domain_id)),
             "--idle-timeout", repr(float(idle_timeout))],
            env=ros_environment(int(domain_id)), stdin=subprocess.DEVNULL, stdout=log,
            stderr=subprocess.STDOUT, cwd="/", start_new_session=True, close_fds=True)
    return True


def start_daemon(domain_id: int, idle_timeout: float = protocol.DEFAULT_IDLE_TIMEOUT,
                 timeout: float = START_STOP_TIMEOUT) -> bool:
    """Start the domain's daemon and wait until it answers (``ros2 daemon start``). Returns
    False when one was already running. :class:`DaemonError` if it does not answer within
    ``timeout`` s."""
    client = DaemonClient.connect(domain_id)
    if client is not None:
        client.close()
        return False
    started = spawn_daemon(domain_id, idle_timeout)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        client = DaemonClient.connect(domain_id)
        if client is not None:
            client.close()
            return started
        process = _spawned.get(int(domain_id))
        if started and process is not None and process.poll() is not None \
                and not is_running(domain_id):
            break  # it died (a daemon that lost the start to another leaves it the lock)
        time.sleep(0.05)
    raise DaemonError(f"the daemon of ROS domain {domain_id} did not start within "
                      f"{timeout:g} s (its log: {protocol.log_path(domain_id)})")


def stop_daemon(domain_id: int, timeout: float = START_STOP_TIMEOUT) -> bool:
    """Stop the domain's daemon and wait until it has left (``ros2 daemon stop``). Returns
    False when none was running."""
    client = DaemonClient.connect(domain_id)
    if client is None:
        return False
    with client:
        client.stop()
    deadline = time.monotonic() + timeout
    while is_running(domain_id):
        if time.monotonic() >= deadline:
            raise DaemonError(f"the daemon of ROS domain {domain_id} did not stop within "
                              f"{timeout:g} s")
        time.sleep(0.05)
    process = _spawned.pop(int(domain_id), None)
    if process is not None:
        process.wait(timeout=timeout)
    return True


def daemon_status(domain_id: int) -> DaemonStatus | None:
    """The running daemon's status, or None when none answers."""
    client = DaemonClient.connect(domain_id)
    if client is None:
        return None
    with client:
        return client.status()
