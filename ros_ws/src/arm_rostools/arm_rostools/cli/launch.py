"""`arm launch GRAPH.yaml`: start a graph of nodes (see :mod:`arm_rostools.launcher`).

Each node runs as its own process with localhost discovery and one ROS_DOMAIN_ID (a free one is
leased and printed unless ``--domain-id`` is given); output lines are prefixed ``[node]``.
A node that dies stops the others: exit status 1 and a last line naming it. Ctrl-C stops all
nodes (exit status 130). A bad graph file raises :class:`arm_bringup.errors.GraphError`
(``arm: error: FILE: problem``, exit status 2).
"""

from __future__ import annotations

import argparse

from ..launcher import Graph, launch


def _domain_id(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= value <= 232:
        raise argparse.ArgumentTypeError(f"ROS domain ids are 0..232, got {value}")
    return value


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def register(subparsers) -> None:
    """Add the `launch` subcommand to ``subparsers`` (an argparse subparsers action)."""
    p = subparsers.add_parser(
        "launch", help="start a graph of nodes from a YAML graph file",
        description="Start every node of GRAPH (YAML, see arm_rostools.launcher) as a separate "
                    "process with localhost discovery and one ROS_DOMAIN_ID; forward their "
                    "output prefixed with [node]; when a node dies, stop the others and exit 1 "
                    "naming it. Ctrl-C stops all nodes (exit 130).")
    p.add_argument("graph", metavar="GRAPH.yaml", help="graph file")
    p.add_argument("--domain-id", type=_domain_id, default=None, metavar="N",
                   help="ROS_DOMAIN_ID to use (default: lease a free one and print it)")
    p.add_argument("--sigint-timeout", type=_seconds, default=10.0, metavar="S",
                   help="seconds a node gets to exit after SIGINT before SIGTERM (default 10)")
    p.add_argument("--sigterm-timeout", type=_seconds, default=5.0, metavar="S",
                   help="seconds after SIGTERM before SIGKILL (default 5)")
    p.set_defaults(func=cmd_launch)


def cmd_launch(args: argparse.Namespace) -> int:
    graph = Graph.from_yaml(args.graph)  # GraphError (one line, file named) before any start
    return launch(graph, domain_id=args.domain_id, sigint_timeout=args.sigint_timeout,
                  sigterm_timeout=args.sigterm_timeout)
