"""``arm record`` and ``arm bag info|verify|reindex``: sub-commands for the ``arm`` CLI.

``cli.py`` calls :func:`register` with its sub-parsers; each sub-command stores its handler as
``func`` (``args.func(args) -> int``). Bad input raises :class:`~arm_rostools.bags.BagError`
(one-line message naming the file and the problem): ``cli.py`` prints
``arm: error: <message>`` and exits 2. This module does not import rclpy unless ``record``
runs, so ``arm bag ...`` works (and starts fast) without a ROS graph.
"""

from __future__ import annotations

import argparse
import sys

from ..bags import BagCorruptError, BagError, BagReader, format_info, reindex, verify
from ..bags.mcap_io import DEFAULT_CHUNK_SIZE


def add_record_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("topics", nargs="*", metavar="TOPIC", help="topics to record")
    parser.add_argument("-a", "--all", action="store_true", dest="all_topics",
                        help="record every topic (the graph is polled; new topics are added)")
    parser.add_argument("-e", "--regex", default=None, metavar="R",
                        help="record topics whose whole name matches this regular expression")
    parser.add_argument("-x", "--exclude-regex", default=None, metavar="R",
                        help="do not record topics whose whole name matches this expression")
    parser.add_argument("--include-hidden-topics", action="store_true",
                        help="with --all/--regex, also record hidden topics (a part starting _)")
    parser.add_argument("-o", "--output", required=True, metavar="DIR",
                        help="bag directory to create (must not exist, or be empty)")
    parser.add_argument("--use-sim-time", action="store_true",
                        help="log messages at /clock time instead of their receive time")
    parser.add_argument("-d", "--max-bag-duration", type=float, default=None, metavar="S",
                        help="split the bag into files of at most S seconds")
    parser.add_argument("-b", "--max-bag-size", type=int, default=None, metavar="B",
                        help="split the bag into files of about B bytes (minimum 1024)")
    parser.add_argument("--chunk-size", type=int, default=DEFAULT_CHUNK_SIZE, metavar="B",
                        help="MCAP chunk size in bytes (default %(default)s, as rosbag2); a "
                             "killed recorder loses at most the open chunk")
    parser.add_argument("--custom-data", action="append", default=[], metavar="KEY=VALUE",
                        help="custom_data entry of metadata.yaml (repeatable)")


def run_record_args(args: argparse.Namespace) -> int:
    custom = {}
    for item in args.custom_data:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise BagError(args.output, f"--custom-data '{item}' is not KEY=VALUE")
        custom[key] = value
    from ..recorder import record  # imports rclpy

    record(args.output, topics=args.topics, regex=args.regex, all_topics=args.all_topics,
           use_sim_time=args.use_sim_time, max_bag_duration_s=args.max_bag_duration,
           max_bag_size_bytes=args.max_bag_size, chunk_size=args.chunk_size,
           exclude_regex=args.exclude_regex, include_hidden=args.include_hidden_topics,
           custom_metadata=custom)
    return 0


def bag_info(args: argparse.Namespace, out=None) -> int:
    out = out or sys.stdout
    bag = BagReader(args.bag)
    out.write(format_info(bag))
    if getattr(args, "verbose", False):
        for topic in bag.topics:
            out.write(f"\n{topic.name}\n  type hash: {topic.type_hash or '-'}\n"
                      f"  offered QoS:\n")
            for line in (topic.qos or "[]").splitlines():
                out.write(f"    {line}\n")
    return 0


def bag_verify(args: argparse.Namespace, out=None) -> int:
    out = out or sys.stdout
    report = verify(args.bag)
    print(report.text(), file=out)
    if not report.ok:
        more = f" (and {len(report.problems) - 1} more)" if len(report.problems) > 1 else ""
        raise BagCorruptError(args.bag, f"verification failed: {report.problems[0]}{more}")
    return 0


def bag_reindex(args: argparse.Namespace, out=None) -> int:
    out = out or sys.stdout
    report = reindex(args.bag, keep_backup=not args.no_backup)
    print(report.text(), file=out)
    return 0


def register(subparsers) -> None:
    """Add ``record`` and ``bag {info,verify,reindex}`` to an argparse sub-parsers object."""
    rec = subparsers.add_parser(
        "record", help="record topics to a rosbag2-compatible MCAP bag (like ros2 bag record)",
        description="Record topics to a rosbag2 (Jazzy) MCAP bag directory until SIGINT/SIGTERM.")
    add_record_arguments(rec)
    rec.set_defaults(func=run_record_args)

    bag = subparsers.add_parser("bag", help="inspect, verify and repair bags (like ros2 bag)")
    bag_sub = bag.add_subparsers(dest="bag_command", metavar="{info,verify,reindex}")
    bag_sub.required = True
    info = bag_sub.add_parser("info", help="print a bag's summary, as ros2 bag info")
    info.add_argument("bag", metavar="BAG", help="bag directory or .mcap file")
    info.add_argument("-v", "--verbose", action="store_true",
                      help="also print each topic's type hash and offered QoS")
    info.set_defaults(func=bag_info)
    ver = bag_sub.add_parser("verify", help="check counts, schemas and that every message "
                                            "decodes")
    ver.add_argument("bag", metavar="BAG", help="bag directory or .mcap file")
    ver.set_defaults(func=bag_verify)
    rei = bag_sub.add_parser("reindex", help="rebuild metadata.yaml; recover a bag whose "
                                             "recorder was killed")
    rei.add_argument("bag", metavar="BAG", help="bag directory (or one .mcap file)")
    rei.add_argument("--no-backup", action="store_true",
                     help="do not keep the original of a recovered file as <file>.bak")
    rei.set_defaults(func=bag_reindex)
