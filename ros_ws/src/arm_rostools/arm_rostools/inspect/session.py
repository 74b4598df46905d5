"""Where an inspection command gets the graph from: the domain's discovery daemon when one runs,
else a fresh probe that waits the spin time (ros2cli's ``NodeStrategy``).

With ``daemon=True`` (the `arm` verbs, unless ``--no-daemon``) a :class:`GraphSession` asks the
daemon of the domain (:mod:`arm_rostools.daemon`) when one answers, so nothing waits for
discovery; when none does, it starts one for the commands that follow (``spawn``) and probes
this once, as ros2cli does. Service calls (``service call``, every ``param`` verb) are made
by the daemon's node when one runs (:meth:`GraphSession.call_service`): it has long
discovered the server, where a fresh node often needs ~3 s to. Commands that need a live
node of their own (a subscription, a publisher) take :attr:`GraphSession.probe`; they still
ask the daemon what it knows (a topic's type and publishers) instead of waiting for their own
node's discovery.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from .. import graph_query
from ..daemon import DaemonClient, DaemonError, DaemonGraph, GraphCallError, spawn_daemon
from ..daemon.protocol import call_graph
from ..errors import InspectError
from ..msgtypes import type_name_of
from .probe import DEFAULT_SPIN_TIME, GraphProbe, domain_from_env


class GraphSession:
    """The graph of ``domain_id`` (default: from the env) for one command.

    Args:
        spin_time: Discovery time of a probe, and what a young daemon waits for [s].
        daemon: Ask the domain's daemon when one runs (else a probe is used).
        spawn: With ``daemon``, start one when none runs (for the next command).
    """

    def __init__(self, domain_id: int | None = None, *, spin_time: float = DEFAULT_SPIN_TIME,
                 daemon: bool = False, spawn: bool = True) -> None:
        self.domain_id = domain_from_env() if domain_id is None else int(domain_id)
        self.spin_time = float(spin_time)
        self._probe: GraphProbe | None = None
        self._client: DaemonClient | None = None
        self._service_clients: dict[tuple[str, type], Any] = {}
        #: the daemon's graph, or None when this session probes
        self.daemon: DaemonGraph | None = None
        if daemon:
            self._connect(spawn)
        if self.daemon is None:
            self.graph: Any = self.probe.node
            self.own = (self.probe.node.get_name(), self.probe.node.get_namespace())

    def _connect(self, spawn: bool) -> None:
        client = DaemonClient.connect(self.domain_id)
        status = None
        if client is not None:
            try:
                status = client.status()
            except DaemonError:  # going away: probe instead
                client.close()
                client = None
        if client is None:
            if spawn:
                try:
                    spawn_daemon(self.domain_id)
                except (OSError, DaemonError):
                    pass  # no daemon: this command and the next ones probe
            return
        self._client = client
        self.daemon = client.graph(self.spin_time)
        self.graph = self.daemon
        #: the asking node's (name, namespace), left out of node listings
        self.own = (status.node_name, status.node_namespace)

    @property
    def source(self) -> str:
        """``"daemon"`` or ``"probe"``: where the answers come from."""
        return "daemon" if self.daemon is not None else "probe"

    @property
    def probe(self) -> GraphProbe:
        """This command's own node in the domain (made on first use)."""
        if self._probe is None:
            self._probe = GraphProbe(self.domain_id)
        return self._probe

    # ---- questions
    def call(self, method: str, *args: Any) -> Any:
        """A graph method's answer (:data:`arm_rostools.daemon.protocol.GRAPH_METHODS`), from
        the daemon or the probe's node. A question about a node that is not in the graph is
        an :class:`InspectError`."""
        try:
            if self.daemon is not None:
                return self.daemon.call(method, *args)
            return call_graph(self.probe.node, method, list(args))
        except (DaemonError, GraphCallError) as exc:
            raise InspectError(str(exc)) from None

    def settle(self, snapshot: Callable[[], Any]) -> Any:
        """``snapshot()`` once discovery has settled: at once from the daemon (it settles
        itself), after the spin time from a probe."""
        if self.daemon is not None:
            return snapshot()
        return self.probe.settle(self.spin_time, snapshot)

    def topics(self, include_hidden: bool = False) -> list[tuple[str, list[str]]]:
        """The domain's topics and their types, sorted (not settled: see :meth:`settle`)."""
        return graph_query.topic_names_and_types(self.graph, include_hidden=include_hidden)

    def nodes(self, include_hidden: bool = False) -> list[str]:
        """The domain's node names, sorted, without the asking node (not settled)."""
        return graph_query.node_names(self.graph, include_hidden=include_hidden, own=self.own)

    def wait_for_topic(self, topic: str, timeout: float) -> tuple[str, type, list]:
        """:meth:`GraphProbe.wait_for_topic`, asking the daemon when one runs (no wait for
        the probe's own discovery)."""
        publishers = None
        if self.daemon is not None:
            def publishers(name: str) -> list:
                return self.call("get_publishers_info_by_topic", name)
        return self.probe.wait_for_topic(topic, timeout, publishers)

    def call_service(self, name: str, srv: type, request: Any, timeout: float, *,
                     on_wait: Callable[[], None] | None = None,
                     check: Callable[[], None] | None = None) -> Any:
        """The response of service ``name`` (class ``srv``) to ``request``: called by the
        daemon's node when one runs, else by the probe's. None when no server appears within
        ``timeout`` s; :class:`InspectError` when it does not answer within ``timeout`` s.

        ``on_wait()`` is called once if the server is not seen at once (what ros2 prints then);
        ``check()``, which may raise, while waiting for it (e.g. for a server of another type).
        """
        if self.daemon is not None:
            if check is not None:
                check()
            if on_wait is not None and name not in dict(self.call("get_service_names_and_types")):
                on_wait()
            from rclpy.serialization import deserialize_message, serialize_message

            try:
                data = self._client.call_service(name, type_name_of(srv),
                                                 serialize_message(request), timeout)
            except DaemonError as exc:
                raise InspectError(str(exc)) from None
            return None if data is None else deserialize_message(data, srv.Response)
        probe = self.probe
        client = self._service_clients.get((name, srv))
        if client is None:
            client = self._service_clients[(name, srv)] = probe.node.create_client(srv, name)
        if on_wait is not None and not client.service_is_ready():
            on_wait()
        deadline = time.monotonic() + timeout
        while not client.service_is_ready():
            if check is not None:
                check()
            if time.monotonic() >= deadline:
                return None
            probe.executor.spin_once(timeout_sec=0.05)
        future = client.call_async(request)
        probe.executor.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done():
            raise InspectError(f"service '{name}' did not answer within {timeout:g} s")
        return future.result()

    def close(self) -> None:
        if self._probe is not None:
            self._probe.close()
        if self._client is not None:
            self._client.close()

    def __enter__(self) -> GraphSession:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
