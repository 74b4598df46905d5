"""The discovery daemon (``ros2 daemon``): one hidden node per ROS domain that stays in the graph
and answers graph questions over a unix socket, so `arm topic list` and the other inspection
commands answer at once instead of waiting ~3.5 s for discovery each time.

:mod:`.server` is the daemon, :mod:`.client` asks it and starts or stops it, :mod:`.protocol`
is what both share. Design and numbers: ``docs/rostools/inspect.md``, "The discovery daemon".
"""

from __future__ import annotations

from .client import (
    DaemonClient,
    DaemonGraph,
    DaemonStatus,
    daemon_status,
    is_running,
    spawn_daemon,
    start_daemon,
    stop_daemon,
)
from .protocol import (
    DEFAULT_IDLE_TIMEOUT,
    DaemonError,
    EndpointInfo,
    GraphCallError,
    socket_path,
)

__all__ = ["DaemonClient", "DaemonError", "DaemonGraph", "DaemonStatus", "EndpointInfo",
           "GraphCallError", "DEFAULT_IDLE_TIMEOUT", "daemon_status", "is_running",
           "socket_path", "spawn_daemon", "start_daemon", "stop_daemon"]
