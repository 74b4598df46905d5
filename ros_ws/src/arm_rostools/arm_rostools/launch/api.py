"""The blocking runner behind ``arm launch`` and ``python -m arm_rostools.launch``.

:func:`launch` owns what a foreground command must: the domain lease, turning Ctrl-C and
SIGTERM into an orderly stop of every node (a second Ctrl-C kills), and one last
``[launch]`` line that says why the graph ended. Library users who need the nodes running
while they do something else use :meth:`Graph.start` instead.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Mapping

from ..ros_env import DomainLease
from .graph import Graph, load_graph
from .output import OutputSink, default_sink
from .runner import EXIT_INTERRUPTED, EXIT_TERMINATED


def launch(graph: Graph | str | os.PathLike, *, domain_id: int | None = None,
           sink: OutputSink | None = None, sigint_timeout: float = 10.0,
           sigterm_timeout: float = 5.0, env: Mapping[str, str] | None = None) -> int:
    """Run a graph until a node ends it or the user interrupts; return the exit status.

    ``domain_id`` None leases a free domain (:class:`DomainLease`) for the run and announces
    it. Ctrl-C (SIGINT) or SIGTERM stop every node; a second Ctrl-C goes straight to SIGKILL.
    Returns 0, :data:`EXIT_NODE_FAILED` (1, a node died: the last ``[launch]`` line names it),
    :data:`EXIT_INTERRUPTED` (130) or :data:`EXIT_TERMINATED` (143).
    """
    graph = load_graph(graph)
    sink = sink or default_sink
    lease = DomainLease() if domain_id is None else None
    domain = lease.domain_id if lease is not None else int(domain_id)
    main_thread = threading.current_thread() is threading.main_thread()
    terminated = False
    old_term = None
    interrupted_by: int | None = None

    old_int = None

    def on_term(signum, frame):  # noqa: ARG001 - signal API
        nonlocal terminated
        terminated = True
        raise KeyboardInterrupt

    run = None
    try:
        if main_thread:
            old_term = signal.signal(signal.SIGTERM, on_term)
            # Also when started with SIGINT ignored (a background job of a script).
            old_int = signal.signal(signal.SIGINT, signal.default_int_handler)
        sink("launch", "stderr", f"graph '{graph.name}': {len(graph.nodes)} node(s), "
                                 f"ROS_DOMAIN_ID={domain} (localhost discovery)")
        run = graph.start(domain, env=env, sink=sink, sigint_timeout=sigint_timeout,
                          sigterm_timeout=sigterm_timeout)
        try:
            result = run.wait()
        except KeyboardInterrupt:
            interrupted_by = EXIT_TERMINATED if terminated else EXIT_INTERRUPTED
            sink("launch", "stderr", "terminated: stopping every node" if terminated
                 else "interrupted: stopping every node (Ctrl-C again to kill)")
            try:
                result = run.stop("interrupted")
            except KeyboardInterrupt:
                result = run.kill()
        if interrupted_by is not None:
            result.returncode = interrupted_by
        if result.failed_node is not None:
            sink("launch", "stderr", f"graph '{graph.name}' failed: {result.reason}")
        else:
            sink("launch", "stderr", f"graph '{graph.name}' stopped: {result.reason}")
        return result.returncode
    finally:
        if run is not None:
            try:
                run.stop()
            except KeyboardInterrupt:
                run.kill()
        if main_thread and old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        if main_thread and old_int is not None:
            signal.signal(signal.SIGINT, old_int)
        if lease is not None:
            lease.release()
