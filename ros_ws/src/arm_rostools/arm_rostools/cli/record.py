"""``arm record``: record topics to a rosbag2-compatible MCAP bag, like ``ros2 bag record``.

The verb owns the recorder's command line and calls the library,
:func:`arm_rostools.record.node.record`, with plain values. ``cli.py`` calls :func:`register`
with its sub-parsers; the handler is stored as ``func`` (``args.func(args) -> int``).
:func:`main` is the same command on its own: the ``arm_recorder`` console script and ``python
-m arm_rostools.record`` (the recorder node of a graph). Bad input raises
:class:`~arm_rostools.bags.BagError` (one line naming the bag directory and the problem; the
front end prints it and exits 2). rclpy is imported only when a recording starts, so building
the ``arm`` parser stays fast. Behaviour: ``docs/rostools/recorder.md``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ..bags import BagError
from ..bags.mcap_io import DEFAULT_CHUNK_SIZE

#: The program name of the recorder on its own (its errors start with it).
PROG = "arm_recorder"
DESCRIPTION = "Record topics to a rosbag2 (Jazzy) MCAP bag directory until SIGINT/SIGTERM."


def add_record_arguments(parser: argparse.ArgumentParser) -> None:
    """The recorder's arguments (``arm record``, ``arm_recorder``, ``python -m
    arm_rostools.record``)."""
    parser.add_argument("topics", nargs="*", metavar="TOPIC", help="topics to record")
    parser.add_argument("-a", "--all", action="store_true", dest="all_topics",
                        help="record every topic (the graph is polled; new topics are added)")
    parser.add_argument("-e", "--regex", default=None, metavar="R",
                        help="record topics whose whole name matches this regular expression")
    parser.add_argument("-x", "--exclude-regex", default=None, metavar="R",
                        help="do not record topics whose whole name matches this expression")
    parser.add_argument("--include-hidden-topics", action="store_true",
                        help="with --all, also record hidden topics (a name part starting "
                             "with _); a listed name or --regex match is always recorded")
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
    parser.add_argument("--custom-data-file", default=None, metavar="FILE",
                        help="custom_data entries from a YAML mapping of strings (values may "
                             "span lines); --custom-data entries override them")


def run_record_args(args: argparse.Namespace, exit_process: bool = False) -> int:
    """Record with parsed :func:`add_record_arguments` until SIGINT/SIGTERM; returns 0
    (``exit_process``: see :func:`arm_rostools.record.node.record`)."""
    custom = custom_metadata(args.output, args.custom_data_file, args.custom_data)
    from ..record.node import record  # imports rclpy

    record(args.output, topics=args.topics, regex=args.regex, all_topics=args.all_topics,
           use_sim_time=args.use_sim_time, max_bag_duration_s=args.max_bag_duration,
           max_bag_size_bytes=args.max_bag_size, chunk_size=args.chunk_size,
           exclude_regex=args.exclude_regex, include_hidden=args.include_hidden_topics,
           custom_metadata=custom, exit_process=exit_process)
    return 0


def custom_metadata(output: str, path: str | None, items: Sequence[str]) -> dict[str, str]:
    """The bag's custom_data: the entries of the YAML file ``path`` (if any), then the
    ``KEY=VALUE`` ``items``, which override them. Refusals are :class:`BagError` (one line)."""
    custom = _custom_data_file(output, path) if path else {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise BagError(output, f"--custom-data '{item}' is not KEY=VALUE")
        custom[key] = value
    return custom


def _custom_data_file(output: str, path: str) -> dict[str, str]:
    import yaml

    try:
        with open(path) as fh:
            doc = yaml.safe_load(fh)
    except (OSError, yaml.YAMLError) as exc:
        raise BagError(output, f"--custom-data-file {path}: cannot read: {exc}") from None
    if not isinstance(doc, dict) or not all(isinstance(k, str) and isinstance(v, str)
                                            for k, v in doc.items()):
        raise BagError(output, f"--custom-data-file {path}: not a mapping of strings")
    return dict(doc)


def register(subparsers) -> None:
    """Add ``record`` to an argparse sub-parsers object."""
    rec = subparsers.add_parser(
        "record", help="record topics to a rosbag2-compatible MCAP bag (like ros2 bag record)",
        description=DESCRIPTION)
    add_record_arguments(rec)
    rec.set_defaults(func=run_record_args)


def main(argv: Sequence[str] | None = None, *, exit_process: bool = False) -> int:
    """The recorder on its own: ``arm_recorder [TOPICS...] [--all] [--regex R] -o DIR ...``
    (``argv`` None: ``sys.argv[1:]``). Bad input is one line ``arm_recorder: error: ...`` and
    exit status 2 (``exit_process``: see :func:`arm_rostools.record.node.record`)."""
    parser = argparse.ArgumentParser(prog=PROG, description=DESCRIPTION[:-1]
                                     + ", like `ros2 bag record`.")
    add_record_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run_record_args(args, exit_process=exit_process)
    except BagError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
