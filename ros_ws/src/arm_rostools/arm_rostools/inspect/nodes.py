"""``node info``: a node's subscribers, publishers, service servers and clients, action servers
and clients, as ``ros2 node info`` (Jazzy) prints them."""

from __future__ import annotations

import sys
from typing import TextIO

from ..errors import InspectError
from ..names import is_hidden, qualify
from .commands import write
from .probe import DEFAULT_SPIN_TIME
from .session import GraphSession

#: The sections of ``node info``, in ros2's order, and the graph question of each.
SECTIONS = (("Subscribers", "get_subscriber_names_and_types_by_node"),
            ("Publishers", "get_publisher_names_and_types_by_node"),
            ("Service Servers", "get_service_names_and_types_by_node"),
            ("Service Clients", "get_client_names_and_types_by_node"),
            ("Action Servers", "get_action_server_names_and_types_by_node"),
            ("Action Clients", "get_action_client_names_and_types_by_node"))


def split_node_name(full_name: str) -> tuple[str, str]:
    """``(name, namespace)`` of ``/ns/name`` (``name`` is ``/name``)."""
    namespace, _, name = qualify(full_name).rpartition("/")
    return name, namespace or "/"


def node_info(node: str, *, domain_id: int | None = None, include_hidden: bool = False,
              spin_time: float = DEFAULT_SPIN_TIME, daemon: bool = False,
              out: TextIO | None = None,
              err: TextIO | None = None) -> dict[str, list[tuple[str, list[str]]]]:
    """Print what ``node`` subscribes, publishes, serves and calls (``ros2 node info``);
    return the sections' ``(name, types)``, by section title. Hidden topics and services
    only with ``include_hidden``."""
    full = qualify(node)
    name, namespace = split_node_name(full)
    with GraphSession(domain_id, spin_time=spin_time, daemon=daemon) as graph:
        def snapshot():
            count = graph.nodes(include_hidden=True).count(full)
            if not count:
                return 0, {}
            return count, {title: sorted((n, list(t)) for n, t in graph.call(method, name,
                                                                               namespace)
                                         if include_hidden or not is_hidden(n))
                           for title, method in SECTIONS}

        count, sections = graph.settle(snapshot)
        if not count:
            raise InspectError(f"unable to find node '{full}' in ROS domain {graph.domain_id}")
    if count > 1:
        write(err or sys.stderr, f'There are {count} nodes in the graph with the exact name '
                                 f'"{full}". You are seeing information about only one of '
                                 'them.\n')
    text = full + "\n"
    for title, _ in SECTIONS:
        text += f"  {title}:\n"
        # ros2 prints the section's lines with print(*lines, sep="\n"): an empty one is a
        # blank line
        text += "\n".join(f"    {n}: {', '.join(t)}" for n, t in sections[title]) + "\n"
    write(out, text)
    return sections
