"""`arm topic list|info|echo|hz|bw|pub`: inspect the topics of a running graph, like
``ros2 topic``.

They join the ROS domain of ``ROS_DOMAIN_ID`` in the environment (the id `arm run` and
`arm launch` print) with localhost discovery::

    ROS_DOMAIN_ID=37 arm topic list -t
    ROS_DOMAIN_ID=37 arm topic info /inceptor/collective -v
    ROS_DOMAIN_ID=37 arm topic echo /arm/joint_states --once --field position
    ROS_DOMAIN_ID=37 arm topic hz /inceptor/collective --window 1000
    ROS_DOMAIN_ID=37 arm topic bw /arm/joint_states
    ROS_DOMAIN_ID=37 arm topic pub /chatter std_msgs/msg/String "{data: hello}" -r 2

`list` and `info` ask the domain's discovery daemon (started by the first of them; see
:mod:`.daemon`); `echo`, `hz` and `bw` use it, when it runs, to find the topic. A topic not
seen within ``--timeout`` seconds raises :class:`arm_rostools.errors.TopicNotFoundError` (one
line, exit status 2 from `arm`). Output formats: ``docs/rostools/inspect.md``; `arm node` is
:mod:`.node`.
"""

from __future__ import annotations

import argparse
import sys

from .. import inspect as it
from ..inspect import topics as tp
from . import args as argtypes


def register(subparsers) -> None:
    """Add `topic` (list, info, echo, hz, bw, pub) to ``subparsers``."""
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
    argtypes.add_no_daemon(ls)
    ls.set_defaults(func=cmd_topic_list)

    info = tsub.add_parser("info", help="print a topic's type and endpoint counts",
                           description="Print the type of TOPIC and how many publishers and "
                                       "subscriptions it has.")
    info.add_argument("topic", metavar="TOPIC")
    info.add_argument("-v", "--verbose", action="store_true",
                      help="also print each endpoint: node, type hash, GID and QoS profile")
    argtypes.add_spin_time(info, it.DEFAULT_SPIN_TIME)
    argtypes.add_no_daemon(info)
    info.set_defaults(func=cmd_topic_info)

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
    _add_timeout(echo)
    argtypes.add_no_daemon(echo)
    echo.set_defaults(func=cmd_topic_echo)

    hz = tsub.add_parser("hz", help="print the receive rate of a topic",
                         description="Print the average receive rate of TOPIC once per second "
                                     "(min/max/std dev of the intervals over the window).")
    hz.add_argument("topic", metavar="TOPIC")
    hz.add_argument("-w", "--window", type=argtypes.positive_int, default=it.DEFAULT_WINDOW_SIZE,
                    metavar="N", help=f"window size in messages (default "
                                      f"{it.DEFAULT_WINDOW_SIZE})")
    _add_duration(hz)
    _add_timeout(hz)
    argtypes.add_no_daemon(hz)
    hz.set_defaults(func=cmd_topic_hz)

    bw = tsub.add_parser("bw", help="print the received bandwidth of a topic",
                         description="Print the bandwidth TOPIC uses once per second (bytes "
                                     "per second, mean/min/max message size over the window).")
    bw.add_argument("topic", metavar="TOPIC")
    bw.add_argument("-w", "--window", type=argtypes.positive_int, default=it.DEFAULT_BW_WINDOW,
                    metavar="N", help=f"window size in messages (default "
                                      f"{it.DEFAULT_BW_WINDOW})")
    _add_duration(bw)
    _add_timeout(bw)
    argtypes.add_no_daemon(bw)
    bw.set_defaults(func=cmd_topic_bw)

    _register_pub(tsub)


def _add_timeout(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--timeout", type=argtypes.seconds, default=it.DEFAULT_TOPIC_TIMEOUT,
                        metavar="S", help=f"error if no publisher is seen within S seconds "
                                          f"(default {it.DEFAULT_TOPIC_TIMEOUT:g})")


def _add_duration(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--duration", type=argtypes.seconds, default=None, metavar="S",
                        help="stop after S seconds (default: until Ctrl-C)")


def _register_pub(tsub) -> None:
    pub = tsub.add_parser("pub", help="publish a message to a topic",
                          description="Publish a message of TYPE filled from VALUES (YAML) on "
                                      "TOPIC at RATE Hz, like `ros2 topic pub`. 'header: auto' "
                                      "and 'stamp: now' are the time of each publish.")
    pub.add_argument("topic", metavar="TOPIC", help="e.g. /chatter")
    pub.add_argument("message_type", metavar="TYPE", help="e.g. std_msgs/msg/String")
    values = pub.add_mutually_exclusive_group()
    values.add_argument("values", metavar="VALUES", nargs="?", default="{}",
                        help="the fields in YAML, e.g. '{data: hello}' (default: all defaults)")
    values.add_argument("--stdin", action="store_true", help="read VALUES from standard input")
    pub.add_argument("-r", "--rate", type=argtypes.positive_float, default=1.0, metavar="N",
                     help="publishing rate in Hz (default 1)")
    pub.add_argument("-p", "--print", dest="print_nth", type=argtypes.non_negative_int,
                     default=1, metavar="N",
                     help="print only every N-th published message (default 1; 0: none)")
    times = pub.add_mutually_exclusive_group()
    times.add_argument("-1", "--once", action="store_true", help="publish one message and exit")
    times.add_argument("-t", "--times", type=argtypes.non_negative_int, default=0, metavar="N",
                       help="publish N times and exit (default 0: until Ctrl-C)")
    pub.add_argument("-w", "--wait-matching-subscriptions", type=argtypes.non_negative_int,
                     default=None, metavar="N",
                     help="first wait for N matching subscriptions (default 1 with --once or "
                          "--times, else 0)")
    pub.add_argument("--max-wait-time-secs", type=argtypes.positive_float, default=None,
                     metavar="S", help="give up waiting for subscriptions after S seconds "
                                       "(default: wait for ever)")
    pub.add_argument("--keep-alive", type=argtypes.positive_float, default=it.DEFAULT_KEEP_ALIVE,
                     metavar="S", help=f"keep the publisher alive S seconds after the last "
                                       f"message (default {it.DEFAULT_KEEP_ALIVE:g})")
    pub.add_argument("-n", "--node-name", default=None, metavar="NAME",
                     help="publish from a node of this name (default: a hidden one)")
    pub.add_argument("--qos-profile", choices=tp.QOS_PROFILES, default="default",
                     help="QoS preset to publish with (default: default)")
    pub.add_argument("--qos-depth", type=argtypes.non_negative_int, default=None, metavar="N",
                     help="history depth (overrides the preset's)")
    pub.add_argument("--qos-history", choices=tp.QOS_HISTORY, default=None,
                     help="history policy (overrides the preset's)")
    pub.add_argument("--qos-reliability", choices=tp.QOS_RELIABILITY, default=None,
                     help="reliability policy (overrides the preset's)")
    pub.add_argument("--qos-durability", choices=tp.QOS_DURABILITY, default=None,
                     help="durability policy (overrides the preset's)")
    pub.add_argument("--qos-liveliness", choices=tp.QOS_LIVELINESS, default=None,
                     help="liveliness policy (overrides the preset's)")
    pub.add_argument("--qos-liveliness-lease-duration-seconds", type=argtypes.seconds,
                     default=None, metavar="S",
                     help="liveliness lease duration (overrides the preset's)")
    pub.set_defaults(func=cmd_topic_pub)


def cmd_topic_list(args: argparse.Namespace) -> int:
    it.topic_list(show_types=args.show_types, count=args.count_topics,
                  include_hidden=args.include_hidden_topics, spin_time=args.spin_time,
                  daemon=not args.no_daemon)
    return 0


def cmd_topic_info(args: argparse.Namespace) -> int:
    it.topic_info(args.topic, verbose=args.verbose, spin_time=args.spin_time,
                  daemon=not args.no_daemon)
    return 0


def cmd_topic_echo(args: argparse.Namespace) -> int:
    it.topic_echo(args.topic, once=args.once, count=args.count, field=args.field,
                  timeout=args.timeout,
                  truncate_length=None if args.full_length else args.truncate_length,
                  no_arr=args.no_arr, no_str=args.no_str, daemon=not args.no_daemon)
    return 0


def cmd_topic_hz(args: argparse.Namespace) -> int:
    it.topic_hz(args.topic, window=args.window, timeout=args.timeout, duration=args.duration,
                daemon=not args.no_daemon)
    return 0


def cmd_topic_bw(args: argparse.Namespace) -> int:
    it.topic_bw(args.topic, window=args.window, timeout=args.timeout, duration=args.duration,
                daemon=not args.no_daemon)
    return 0


def cmd_topic_pub(args: argparse.Namespace) -> int:
    qos = tp.PubQoS(args.qos_profile, args.qos_depth, args.qos_history, args.qos_reliability,
                    args.qos_durability, args.qos_liveliness,
                    args.qos_liveliness_lease_duration_seconds)
    it.topic_pub(args.topic, args.message_type, sys.stdin.read() if args.stdin else args.values,
                 rate=args.rate, print_nth=args.print_nth, times=1 if args.once else args.times,
                 wait_matching_subscriptions=args.wait_matching_subscriptions,
                 max_wait_time=args.max_wait_time_secs, keep_alive=args.keep_alive,
                 node_name=args.node_name, qos=qos)
    return 0
