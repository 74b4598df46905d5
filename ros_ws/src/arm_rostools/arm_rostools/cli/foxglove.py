"""``arm foxglove``: serve topics live to Foxglove or Lichtblick (Foxglove WebSocket protocol).

The verb owns the bridge's command line and calls the library,
:func:`arm_rostools.foxglove.node.serve`, with plain values. ``cli.py`` calls :func:`register`
with its sub-parsers; the handler is stored as ``func`` (``args.func(args) -> int``).
:func:`main` is the same command on its own, ``python -m arm_rostools.foxglove`` (the bridge
node of a graph, :func:`arm_rostools.foxglove.node_launch`). A front end that knows a default
topic list (the ``arm`` command: the pipeline's topics and types) passes it as
``default_topics``; this package knows no pipeline. Bad input (a port in use, a malformed
topic or type) raises :class:`~arm_rostools.foxglove.bridge.BridgeError` or another
:class:`~arm_rostools.errors.RosToolsError` (one line; the front end exits 2). rclpy is
imported only when the bridge starts. Behaviour: ``docs/rostools/foxglove.md``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Iterable, Sequence

from ..errors import RosToolsError
from ..foxglove.bridge import (
    DEFAULT_HOST,
    DEFAULT_NODE_NAME,
    DEFAULT_PORT,
    TopicSpec,
    check_port,
    parse_topic_spec,
)

#: ``() -> [(topic, type), ...]``: the topics served when none is given (evaluated at run time,
#: so building the parser stays cheap).
DefaultTopics = Callable[[], Iterable[tuple[str, str]]]


def add_foxglove_arguments(parser: argparse.ArgumentParser, *,
                           default_help: str = "") -> None:
    """The bridge's arguments (``arm foxglove`` and ``python -m arm_rostools.foxglove``)."""
    parser.add_argument("topics", nargs="*", metavar="TOPIC[:TYPE]",
                        help="topics to serve, e.g. /arm/joint_states:sensor_msgs/msg/JointState "
                             "(without a type: the type the graph shows, once it appears)"
                             + default_help)
    parser.add_argument("--topics", dest="topic_list", default=None, metavar="LIST",
                        help="comma-separated topics (same form), instead of or besides the "
                             "positional ones")
    parser.add_argument("-a", "--all", action="store_true", dest="all_topics",
                        help="also serve every topic the graph shows (polled; new topics are "
                             "advertised as they appear)")
    parser.add_argument("-e", "--regex", default=None, metavar="R",
                        help="also serve topics whose whole name matches this expression")
    parser.add_argument("-x", "--exclude-regex", default=None, metavar="R",
                        help="do not serve discovered topics whose whole name matches this")
    parser.add_argument("--include-hidden-topics", action="store_true",
                        help="with --all, also serve hidden topics (a name part starting with _)")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT,
                        help="TCP port of the WebSocket server (default %(default)s; 0: any "
                             "free port, printed at start)")
    parser.add_argument("--host", default=DEFAULT_HOST,
                        help="address to bind (default %(default)s: this machine only; "
                             "0.0.0.0 for every interface — the bridge has no authentication)")


def topic_specs(args: argparse.Namespace,
                default_topics: DefaultTopics | None = None) -> list[TopicSpec]:
    """The parsed topic list of ``args``; ``default_topics`` when none is given and neither
    ``--all`` nor ``--regex`` is set. Raises ``BridgeError`` for a malformed entry."""
    texts = list(args.topics)
    if args.topic_list:
        texts += [t for t in (x.strip() for x in args.topic_list.split(",")) if t]
    specs = [parse_topic_spec(t) for t in texts]
    if not specs and not args.all_topics and not args.regex and default_topics is not None:
        specs = [parse_topic_spec(f"{t}:{ty}") for t, ty in default_topics()]
    seen: dict[str, TopicSpec] = {}
    for spec in specs:  # a topic given twice: the typed entry wins
        if spec.topic not in seen or spec.type_name is not None:
            seen[spec.topic] = spec
    return list(seen.values())


def run_foxglove_args(args: argparse.Namespace, *, ros_args: list[str] | None = None,
                      default_topics: DefaultTopics | None = None) -> int:
    """Serve with parsed :func:`add_foxglove_arguments` until SIGINT/SIGTERM; returns 0."""
    check_port(args.port)
    specs = topic_specs(args, default_topics)
    from ..foxglove.node import serve  # imports rclpy

    return serve(specs, host=args.host, port=args.port, regex=args.regex,
                 all_topics=args.all_topics, exclude_regex=args.exclude_regex,
                 include_hidden=args.include_hidden_topics, ros_args=ros_args)


def register(subparsers, *, default_topics: DefaultTopics | None = None,
             default_name: str = "") -> None:
    """Add ``foxglove`` to an argparse sub-parsers object. ``default_topics`` (with
    ``default_name`` saying what they are, for the help) is served when no topic is given."""
    fox = subparsers.add_parser(
        "foxglove", help="serve topics live to Foxglove/Lichtblick (ws://localhost:8765)",
        description="Serve ROS topics live over the Foxglove WebSocket protocol (ros2msg "
                    "schemas, CDR payloads as received) until SIGINT/SIGTERM; open "
                    "ws://localhost:PORT in Foxglove or Lichtblick.")
    add_foxglove_arguments(fox, default_help=(f"; default: {default_name}" if default_name
                                              else ""))
    fox.set_defaults(func=lambda args: run_foxglove_args(args, default_topics=default_topics))


def main(argv: Sequence[str] | None = None) -> int:
    """The bridge on its own: ``python -m arm_rostools.foxglove [TOPIC[:TYPE] ...] [--all]
    [--port P] [--host H] [--ros-args ...]`` (``argv`` None: ``sys.argv``, program name
    first). What follows ``--ros-args`` goes to rclpy (node name, remappings). Exit codes: 0
    stopped by SIGINT/SIGTERM, 2 bad input (one line on stderr: a port in use, a bad topic or
    type)."""
    argv = list(sys.argv if argv is None else argv)
    user = argv[1:argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    parser = argparse.ArgumentParser(
        prog=DEFAULT_NODE_NAME,
        description="Serve ROS topics live over the Foxglove WebSocket protocol (ros2msg "
                    "schemas, CDR payloads as received) until SIGINT/SIGTERM.")
    add_foxglove_arguments(parser)
    args = parser.parse_args(user)
    try:
        return run_foxglove_args(args, ros_args=argv)
    except RosToolsError as exc:
        print(f"{DEFAULT_NODE_NAME}: error: {exc}", file=sys.stderr, flush=True)
        return 2
