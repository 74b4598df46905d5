"""`arm launch GRAPH.yaml`: start a graph of nodes (see ``docs/rostools/launch.md``).

Each node runs as its own process with localhost discovery and one ROS_DOMAIN_ID (a free one is
leased and printed unless ``--domain-id`` is given); output lines are prefixed ``[node]``.
A node that dies stops the others: exit status 1 and a last line naming it. Ctrl-C stops all
nodes (exit status 130). A bad graph file raises :class:`arm_rostools.errors.GraphError`
(``arm: error: FILE: problem``, exit status 2). :func:`main` is the same command on its own,
for ``python -m arm_rostools.launch``.
"""

from __future__ import annotations

import argparse
import sys

from ..errors import RosToolsError
from . import args as argtypes

#: Exit status for bad input (a bad graph file, a bad option), as argparse uses.
EXIT_BAD_INPUT = 2


DESCRIPTION = ("Start every node of GRAPH (a YAML graph file, or a Python launch description: "
               "a .py file or module defining generate_graph(**arguments), given NAME:=VALUE "
               "arguments; see docs/rostools/launch.md) as a separate process with localhost "
               "discovery and one ROS_DOMAIN_ID; forward their output prefixed with [node]; "
               "when a node dies, stop the others and exit 1 naming it. Ctrl-C stops all nodes "
               "(exit 130).")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of the command, shared by `arm launch` and ``python -m
    arm_rostools.launch`` so the two can never drift apart."""
    p.add_argument("graph", metavar="GRAPH",
                   help="graph file (YAML), or a Python description (.py file or module, e.g. "
                        "arm_bringup.launch.pipeline)")
    p.add_argument("arguments", nargs="*", metavar="NAME:=VALUE",
                   help="launch arguments of a Python description")
    p.add_argument("--show-args", action="store_true",
                   help="print a Python description's launch arguments and their defaults")
    p.add_argument("--domain-id", type=argtypes.domain_id, default=None, metavar="N",
                   help="ROS_DOMAIN_ID to use (default: $ROS_DOMAIN_ID when set, else lease a "
                        "free one and print it)")
    p.add_argument("--sigint-timeout", type=argtypes.seconds, default=10.0, metavar="S",
                   help="seconds a node gets to exit after SIGINT before SIGTERM (default 10)")
    p.add_argument("--sigterm-timeout", type=argtypes.seconds, default=5.0, metavar="S",
                   help="seconds after SIGTERM before SIGKILL (default 5)")
    p.set_defaults(func=cmd_launch)


def register(subparsers) -> None:
    """Add the `launch` subcommand to ``subparsers`` (an argparse subparsers action)."""
    p = subparsers.add_parser("launch", help="start a graph of nodes from a YAML graph file",
                              description=DESCRIPTION)
    add_arguments(p)


def cmd_launch(args: argparse.Namespace) -> int:
    """Start the graph file's nodes and supervise them until one dies or Ctrl-C."""
    from ..launch import launch  # the launcher: yaml, entry points; not for --help
    from ..launch.description import describe_arguments, load_description, parse_arguments

    if args.show_args:
        for name, default in describe_arguments(args.graph):
            print(f"{name}:={default}" if default else name)
        return 0
    # GraphError (one line, file named) before any start
    graph = load_description(args.graph, parse_arguments(args.arguments))
    from ..ros_env import requested_domain

    return launch(graph, domain_id=requested_domain(args.domain_id),
                  sigint_timeout=args.sigint_timeout,
                  sigterm_timeout=args.sigterm_timeout)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors and exit status 2, as `arm` has."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse API
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (try '{self.prog} --help')\n")


def main(argv: list[str] | None = None, *, prog: str = "arm launch") -> int:
    """The command without the `arm` front end: bad input is one line ``PROG: error: ...``
    and exit status 2 (no traceback), Ctrl-C before the graph runs is 130."""
    parser = _Parser(prog=prog, description=DESCRIPTION)
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return cmd_launch(args)
    except RosToolsError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        from ..launch import EXIT_INTERRUPTED

        return EXIT_INTERRUPTED
