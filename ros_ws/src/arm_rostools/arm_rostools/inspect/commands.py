"""The inspection commands: ``topic list``, ``topic echo``, ``topic hz``, ``node list``.

Each asks the graph through a :class:`~.session.GraphSession` (the domain's discovery daemon
with ``daemon=True``, else a fresh :class:`~.probe.GraphProbe`), prints what ros2cli (Jazzy)
prints (formats: ``docs/rostools/inspect.md``) and returns what it printed, so tests and
scripts can use the values without parsing text. ``echo`` and ``hz`` subscribe with a QoS
adapted to the publishers (:func:`arm_rostools.qos_adapt.adapt_request_to_offers`, keep last
100), as ``ros2 topic echo`` does.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from ..errors import InspectError
from ..qos_adapt import adapt_request_to_offers
from .echo import DEFAULT_TRUNCATE_LENGTH, check_field, format_echo, parse_field, select_field
from .hz import DEFAULT_WINDOW_SIZE, HzReport, HzStats
from .probe import DEFAULT_SPIN_TIME
from .session import GraphSession

#: How long `topic echo/hz` wait for a publisher of the topic before giving up.
DEFAULT_TOPIC_TIMEOUT = 10.0
#: History depth of the echo/hz subscription (ros2 topic echo's default).
ECHO_DEPTH = 100


def write(out: TextIO | None, text: str) -> None:
    """Write and flush at once: a user piping `echo` into another tool sees each message
    when it arrives."""
    out = out or sys.stdout
    out.write(text)
    out.flush()


# --------------------------------------------------------------------------------------------
# Commands


def topic_list(*, domain_id: int | None = None, show_types: bool = False, count: bool = False,
               include_hidden: bool = False, spin_time: float = DEFAULT_SPIN_TIME,
               daemon: bool = False, out: TextIO | None = None) -> list[tuple[str, list[str]]]:
    """Print the topics of the domain (``ros2 topic list [-t] [-c]``); return them.
    ``daemon``: ask the domain's discovery daemon (started if none runs)."""
    with GraphSession(domain_id, spin_time=spin_time, daemon=daemon) as graph:
        topics = graph.settle(lambda: graph.topics(include_hidden))
    if count:
        write(out, f"{len(topics)}\n")
    else:
        lines = [f"{n} [{', '.join(t)}]" if show_types else n for n, t in topics]
        write(out, "".join(line + "\n" for line in lines))
    return topics


def node_list(*, domain_id: int | None = None, count: bool = False,
              include_hidden: bool = False, spin_time: float = DEFAULT_SPIN_TIME,
              daemon: bool = False, out: TextIO | None = None,
              err: TextIO | None = None) -> list[str]:
    """Print the nodes of the domain (``ros2 node list [-a] [-c]``); return them.
    ``daemon``: ask the domain's discovery daemon (started if none runs)."""
    with GraphSession(domain_id, spin_time=spin_time, daemon=daemon) as graph:
        nodes = graph.settle(lambda: graph.nodes(include_hidden))
    if count:
        write(out, f"{len(nodes)}\n")
    else:
        write(out, "".join(n + "\n" for n in nodes))
    if len(set(nodes)) != len(nodes):
        write(err or sys.stderr, "WARNING: Be aware that there are nodes in the graph that "
                                  "share an exact name, which can have unintended side "
                                  "effects.\n")
    return nodes


def topic_echo(topic: str, *, domain_id: int | None = None, once: bool = False,
               count: int | None = None, field: str | None = None,
               timeout: float = DEFAULT_TOPIC_TIMEOUT,
               duration: float | None = None,
               truncate_length: int | None = DEFAULT_TRUNCATE_LENGTH, no_arr: bool = False,
               no_str: bool = False, daemon: bool = False, out: TextIO | None = None) -> int:
    """Print messages of ``topic`` (``ros2 topic echo``) until Ctrl-C, ``once``, ``count``
    messages or ``duration`` seconds; return how many were printed. ``daemon``: find the
    topic's type and publishers from a running discovery daemon."""
    path = parse_field(field)
    if count is not None and count <= 0:
        raise InspectError(f"--count must be a positive number of messages, got {count}")
    limit = 1 if once else count
    printed = 0
    with GraphSession(domain_id, daemon=daemon, spawn=False) as graph:
        name, cls, pubs = graph.wait_for_topic(topic, timeout)
        probe = graph.probe
        check_field(cls, path, field or "")

        def on_msg(msg) -> None:
            nonlocal printed
            if limit is not None and printed >= limit:
                return
            value = select_field(msg, path, field=field)
            write(out, format_echo(value, truncate_length=truncate_length, no_arr=no_arr,
                                    no_str=no_str))
            printed += 1

        probe.node.create_subscription(cls, name, on_msg,
                                       adapt_request_to_offers(pubs, ECHO_DEPTH))
        start = time.monotonic()
        try:
            while limit is None or printed < limit:
                if duration is not None and time.monotonic() - start >= duration:
                    break
                probe.executor.spin_once(timeout_sec=0.05)
        except KeyboardInterrupt:
            pass
    return printed


def topic_hz(topic: str, *, domain_id: int | None = None, window: int = DEFAULT_WINDOW_SIZE,
             timeout: float = DEFAULT_TOPIC_TIMEOUT, duration: float | None = None,
             daemon: bool = False, out: TextIO | None = None) -> list[HzReport]:
    """Print the receive rate of ``topic`` once per second (``ros2 topic hz``) until Ctrl-C or
    ``duration`` seconds; return the reports printed. ``daemon``: as :func:`topic_echo`."""
    stats = HzStats(window)
    reports: list[HzReport] = []
    with GraphSession(domain_id, daemon=daemon, spawn=False) as graph:
        name, cls, pubs = graph.wait_for_topic(topic, timeout)
        probe = graph.probe
        probe.node.create_subscription(cls, name, lambda _raw: stats.add(time.monotonic_ns()),
                                       adapt_request_to_offers(pubs, ECHO_DEPTH), raw=True)
        start = time.monotonic()
        try:
            while duration is None or time.monotonic() - start < duration:
                probe.executor.spin_once(timeout_sec=0.05)
                rep = stats.report()
                if rep is not None:
                    reports.append(rep)
                    write(out, rep.format() + "\n")
        except KeyboardInterrupt:
            pass
    return reports
