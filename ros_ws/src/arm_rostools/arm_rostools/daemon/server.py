"""The discovery daemon: a hidden node that stays in one ROS domain and answers graph questions
over a unix socket, so an inspection command does not wait for discovery (``ros2 daemon``).

A fresh participant needs up to ~3.5 s to see every other one (``DEFAULT_SPIN_TIME`` of
:mod:`arm_rostools.inspect.probe`); the daemon has paid that once. A question asked while the
daemon itself is younger than the asker's spin time waits until the daemon's view is settled
by the rule a probe applies (:func:`~arm_rostools.inspect.probe.is_settled`, counted from the
daemon's start), so asking a young daemon is never less complete than probing.

Requests (one JSON object per line, answers likewise):

- ``{"op": "graph", "method": M, "args": [...], "spin_time": S}`` -> ``{"ok": true,
  "result": ..., "waited_s": W}``: one of :data:`~.protocol.GRAPH_METHODS`;
- ``{"op": "call", "service": NAME, "type": "pkg/srv/Name", "request": B64, "timeout": S}``
  -> ``{"ok": true, "result": B64}``: call a service from the daemon's node (which, unlike a
  fresh node, has long discovered the server's participant), the request and response as
  base64 CDR; ``result`` null when no server appears within ``timeout`` s;
- ``{"op": "status"}`` -> pid, domain, node name, uptime, queries answered and how many of
  them waited for discovery, services called, idle timeout, socket;
- ``{"op": "stop"}``.

Errors come back as ``{"ok": false, "error": LINE}``. The daemon exits after ``idle_timeout``
seconds without a request, on ``stop``, SIGINT or SIGTERM.
"""

from __future__ import annotations

import base64
import fcntl
import os
import signal
import socketserver
import threading
import time
from typing import Any

from ..background import BackgroundNode
from ..inspect.probe import DEFAULT_SPIN_TIME, SETTLE_EXTRA_S, is_settled
from . import protocol
from .protocol import GRAPH_METHODS, GraphCallError

#: How often the daemon looks at the graph while it may still be settling [s].
WATCH_PERIOD_S = 0.1
#: Beyond this age the graph is not watched any more: every spin time a user would ask for
#: is long past, so only the age decides (is_settled) [s].
WATCH_UNTIL_S = 60.0


class AlreadyRunning(RuntimeError):
    """Another daemon holds the domain's lock."""


class GraphDaemon:
    """The daemon of ``domain_id``: holds the domain's lock, joins the domain, serves
    :meth:`handle` on the domain's socket until :meth:`stop` or ``idle_timeout`` s without a
    request.

    Raises:
        AlreadyRunning: another daemon serves the domain.
    """

    def __init__(self, domain_id: int, idle_timeout: float = protocol.DEFAULT_IDLE_TIMEOUT
                 ) -> None:
        self.domain_id = int(domain_id)
        self.idle_timeout = float(idle_timeout)
        protocol.ensure_dir()
        self._lock_fd = os.open(protocol.lock_path(self.domain_id), os.O_RDWR | os.O_CREAT,
                                0o600)
        try:
            fcntl.flock(self._lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(self._lock_fd)
            raise AlreadyRunning(f"a daemon already serves ROS domain {self.domain_id}") from None
        # spun by its own thread: service calls wait for their responses in the handlers
        self._own = BackgroundNode(self.domain_id, "_arm_daemon")
        self.node = self._own.node
        self.started = time.monotonic()
        self.path = protocol.socket_path(self.domain_id)
        self._stop = threading.Event()
        self._state = threading.Lock()  # the counters and the graph watch
        self.answered = 0
        self.waited = 0
        self.calls = 0
        self._clients: dict[tuple[str, str], Any] = {}  # kept: never destroyed while spun
        self.last_request = self.started
        self._last_change = self.started
        self._snapshot = self._graph_snapshot()
        self._server: socketserver.UnixStreamServer | None = None

    # ---- settling
    def _graph_snapshot(self) -> Any:
        return (sorted(self.node.get_node_names_and_namespaces()),
                sorted((n, sorted(t)) for n, t in self.node.get_topic_names_and_types()),
                sorted((n, sorted(t)) for n, t in self.node.get_service_names_and_types()))

    def _watch(self) -> None:
        """Note when the graph last changed (the quiet part of the settle rule)."""
        snapshot = self._graph_snapshot()
        with self._state:
            if snapshot != self._snapshot:
                self._snapshot = snapshot
                self._last_change = time.monotonic()

    def _wait_settled(self, spin_time: float) -> float:
        """Block until the daemon's view is settled for ``spin_time``; the seconds waited (0
        when it already was)."""
        start = now = time.monotonic()
        while not self._stop.is_set():
            with self._state:
                quiet = now - self._last_change
            if is_settled(now - self.started, quiet, spin_time):
                return now - start
            time.sleep(WATCH_PERIOD_S / 2)
            now = time.monotonic()
        return now - start

    # ---- requests
    def status(self) -> dict:
        with self._state:
            return {"pid": os.getpid(), "domain_id": self.domain_id,
                    "node_name": self.node.get_name(),
                    "node_namespace": self.node.get_namespace(),
                    "uptime_s": time.monotonic() - self.started, "answered": self.answered,
                    "waited": self.waited, "calls": self.calls,
                    "idle_timeout_s": self.idle_timeout,
                    "socket": str(self.path)}

    def handle(self, request: dict) -> dict:
        """The answer to one request (see the module docstring)."""
        with self._state:
            self.last_request = time.monotonic()
        op = request.get("op")
        if op == "status":
            return {"ok": True, "result": self.status()}
        if op == "stop":
            self._stop.set()
            return {"ok": True, "result": None}
        if op == "call":
            return self._call(request)
        if op != "graph":
            return {"ok": False, "error": f"unknown request {op!r}"}
        method, args = request.get("method"), list(request.get("args") or [])
        if method not in GRAPH_METHODS:
            return {"ok": False, "error": f"not a graph question: {method!r}"}
        waited = self._wait_settled(float(request.get("spin_time", DEFAULT_SPIN_TIME)))
        try:
            result = protocol.to_wire(method, protocol.call_graph(self.node, method, args))
        except GraphCallError as exc:
            return {"ok": False, "error": str(exc)}
        with self._state:
            self.answered += 1
            self.waited += waited > 0.0
        return {"ok": True, "result": result, "waited_s": waited}

    def _call(self, request: dict) -> dict:
        from rclpy.serialization import deserialize_message, serialize_message

        from ..errors import MessageTypeError
        from ..msgtypes import message_class

        name, type_name = str(request.get("service")), str(request.get("type"))
        timeout = float(request.get("timeout", 10.0))
        try:
            cls = message_class(type_name)
        except MessageTypeError as exc:
            return {"ok": False, "error": str(exc)}
        if not hasattr(cls, "Request"):
            return {"ok": False, "error": f"'{type_name}' is not a service type"}
        with self._state:
            client = self._clients.get((name, type_name))
            if client is None:
                client = self._clients[(name, type_name)] = self.node.create_client(cls, name)
        if not client.wait_for_service(timeout_sec=timeout):
            return {"ok": True, "result": None}
        response = client.call(deserialize_message(base64.b64decode(request["request"]),
                                                   cls.Request), timeout_sec=timeout)
        if response is None:
            return {"ok": False, "error": f"service '{name}' did not answer within "
                                          f"{timeout:g} s"}
        with self._state:
            self.calls += 1
        return {"ok": True, "result": base64.b64encode(serialize_message(response)).decode()}

    # ---- serving
    def serve(self) -> None:
        """Serve until stopped or idle; then leave the domain and release the lock."""
        daemon = self

        class Handler(socketserver.StreamRequestHandler):
            def handle(self) -> None:
                for line in self.rfile:
                    try:
                        answer = daemon.handle(protocol.decode(line))
                    except ValueError as exc:
                        answer = {"ok": False, "error": f"malformed request: {exc}"}
                    self.wfile.write(protocol.encode(answer))
                    self.wfile.flush()

        class Server(socketserver.ThreadingMixIn, socketserver.UnixStreamServer):
            daemon_threads = True

        # a socket file left by a daemon that was killed: ours now, we hold the lock
        self.path.unlink(missing_ok=True)
        self._server = Server(str(self.path), Handler)
        os.chmod(self.path, 0o600)
        thread = threading.Thread(target=self._server.serve_forever, args=(0.2,),
                                  name="arm-daemon-server", daemon=True)
        thread.start()
        try:
            while not self._stop.wait(WATCH_PERIOD_S):
                now = time.monotonic()
                if now - self.started < WATCH_UNTIL_S + SETTLE_EXTRA_S:
                    self._watch()
                with self._state:
                    idle = now - self.last_request
                if idle > self.idle_timeout:
                    print(f"idle for {idle:.0f} s: shutting down", flush=True)
                    break
        finally:
            self.close()
            thread.join(timeout=2.0)

    def stop(self) -> None:
        self._stop.set()

    def close(self) -> None:
        """Stop serving, leave the domain, remove the socket, release the lock (idempotent)."""
        self._stop.set()
        if self._server is not None:
            self._server.shutdown()
            self._server.server_close()
            self._server = None
            self.path.unlink(missing_ok=True)
        self._own.close()
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # releases the flock
            self._lock_fd = None


def run_daemon(domain_id: int, idle_timeout: float = protocol.DEFAULT_IDLE_TIMEOUT) -> int:
    """Process entry: serve ``domain_id`` until stopped, idle or signalled. Exit code 0 (also
    when another daemon already serves the domain: the one wanted is running), 2 when the
    daemon directory is not safe to serve from."""
    try:
        daemon = GraphDaemon(domain_id, idle_timeout)
    except AlreadyRunning as exc:
        print(exc, flush=True)
        return 0
    except protocol.DaemonError as exc:
        print(f"arm daemon: error: {exc}", flush=True)
        return 2
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: daemon.stop())
    print(f"serving ROS domain {domain_id} on {daemon.path} (node {daemon.node.get_name()}, "
          f"pid {os.getpid()})", flush=True)
    daemon.serve()
    return 0
