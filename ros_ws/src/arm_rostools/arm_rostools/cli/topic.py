"""`arm topic list|echo|hz`: inspect the topics of a running graph, like ``ros2 topic``.

They join the ROS domain of ``ROS_DOMAIN_ID`` in the environment (the id `arm run` and
`arm launch` print) with localhost discovery::

    ROS_DOMAIN_ID=37 arm topic list -t
    ROS_DOMAIN_ID=37 arm topic echo /arm/joint_states --once --field position
    ROS_DOMAIN_ID=37 arm topic hz /inceptor/collective --window 1000

A topic not seen within ``--timeout`` seconds raises
:class:`arm_rostools.errors.TopicNotFoundError` (one line, exit status 2 from `arm`).
Output formats: ``docs/rostools/inspect.md``; `arm node list` is :mod:`.node`.
"""

from __future__ import annotations

import argparse

from .. import inspect as it
from . import args as argtypes


def register(subparsers) -> None:
    """Add `topic` (list, echo, hz) to ``subparsers``."""
    topic = subparsers.add_parser(
        "topic", help="inspect topics of a running graph (domain: $ROS_DOMAIN_ID)",
        description="Inspect the topics of the ROS domain given by ROS_DOMAIN_ID (localhost "
                    "discovery), like `ros2 topic`.")
    tsub = topic.add_subparsers(dest="topic_command", required=True, metavar="VERB",
                                parser_class=type(topic))

    ls = tsub.add_parser("list", help="list topics", description="Print the topic names.")
    ls.add_argument("-t", "--show-types", action="store_true", help="also print the types")
    ls.add_argument("-c", "--count-topics", action="store_true", help="only print how many")
    ls.add_argument("--include-hidden-topics", action="store_true",
                    help="also list hidden topics (a name component starting with _)")
    argtypes.add_spin_time(ls, it.DEFAULT_SPIN_TIME)
    ls.set_defaults(func=cmd_topic_list)

    echo = tsub.add_parser("echo", help="print messages of a topic as YAML",
                           description="Print each message of TOPIC as YAML followed by ---.")
    echo.add_argument("topic", metavar="TOPIC")
    echo.add_argument("--once", action="store_true", help="print one message and exit")
    echo.add_argument("--count", type=argtypes.positive_int, default=None, metavar="N",
                      help="print N messages and exit")
    echo.add_argument("--field", default=None, metavar="F",
                      help="print only this field, e.g. header.stamp or position.0")
    echo.add_argument("-f", "--full-length", action="store_true",
                      help="do not truncate long sequences and strings")
    echo.add_argument("-l", "--truncate-length", type=argtypes.non_negative_int,
                      default=it.DEFAULT_TRUNCATE_LENGTH, metavar="L",
                      help=f"truncate sequences/strings longer than L "
                           f"(default {it.DEFAULT_TRUNCATE_LENGTH})")
    echo.add_argument("--no-arr", action="store_true", help="do not print sequence contents")
    echo.add_argument("--no-str", action="store_true", help="do not print string contents")
    echo.add_argument("--timeout", type=argtypes.seconds, default=it.DEFAULT_TOPIC_TIMEOUT,
                      metavar="S", help=f"error if no publisher is seen within S seconds "
                                        f"(default {it.DEFAULT_TOPIC_TIMEOUT:g})")
    echo.set_defaults(func=cmd_topic_echo)

    hz = tsub.add_parser("hz", help="print the receive rate of a topic",
                         description="Print the average receive rate of TOPIC once per second "
                                     "(min/max/std dev of the intervals over the window).")
    hz.add_argument("topic", metavar="TOPIC")
    hz.add_argument("-w", "--window", type=argtypes.positive_int, default=it.DEFAULT_WINDOW_SIZE,
                    metavar="N", help=f"window size in messages (default "
                                      f"{it.DEFAULT_WINDOW_SIZE})")
    hz.add_argument("--duration", type=argtypes.seconds, default=None, metavar="S",
                    help="stop after S seconds (default: until Ctrl-C)")
    hz.add_argument("--timeout", type=argtypes.seconds, default=it.DEFAULT_TOPIC_TIMEOUT,
                    metavar="S", help=f"error if no publisher is seen within S seconds "
                                      f"(default {it.DEFAULT_TOPIC_TIMEOUT:g})")
    hz.set_defaults(func=cmd_topic_hz)


def cmd_topic_list(args: argparse.Namespace) -> int:
    it.topic_list(show_types=args.show_types, count=args.count_topics,
                  include_hidden=args.include_hidden_topics, spin_time=args.spin_time)
    return 0


def cmd_topic_echo(args: argparse.Namespace) -> int:
    it.topic_echo(args.topic, once=args.once, count=args.count, field=args.field,
                  timeout=args.timeout,
                  truncate_length=None if args.full_length else args.truncate_length,
                  no_arr=args.no_arr, no_str=args.no_str)
    return 0


def cmd_topic_hz(args: argparse.Namespace) -> int:
    it.topic_hz(args.topic, window=args.window, timeout=args.timeout, duration=args.duration)
    return 0
