"""``arm bag info|verify|reindex``: sub-commands for the ``arm`` CLI (``arm record`` is
:mod:`.record`).

``cli.py`` calls :func:`register` with its sub-parsers; each sub-command stores its handler as
``func`` (``args.func(args) -> int``). Bad input raises :class:`~arm_rostools.bags.BagError`
(one-line message naming the file and the problem): ``cli.py`` prints
``arm: error: <message>`` and exits 2. This module does not import rclpy, so ``arm bag ...``
works (and starts fast) without a ROS graph.
"""

from __future__ import annotations

import argparse
import sys

from ..bags import BagCorruptError, BagReader, format_info, reindex, verify
from ..bags.info import format_custom_data


def bag_info(args: argparse.Namespace, out=None) -> int:
    out = out or sys.stdout
    bag = BagReader(args.bag)
    out.write(format_info(bag))
    out.write(format_custom_data(bag.custom_metadata))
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
    """Add ``bag {info,verify,reindex}`` to an argparse sub-parsers object."""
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
