"""`arm import-log` and `arm process`: the batch path (no ROS graph)."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers) -> None:
    imp = subparsers.add_parser(
        "import-log", help="convert a collective log (CSV) into a bag of /inceptor/collective")
    imp.add_argument("log", type=Path, help="CSV log (format: docs/log_format.md)")
    imp.add_argument("-o", "--output", type=Path, required=True, help="bag directory to create")
    imp.add_argument("--rate", type=float, default=1000.0, help="resampling rate [Hz] (1000)")
    imp.set_defaults(func=cmd_import_log)

    proc = subparsers.add_parser(
        "process", help="run every pipeline stage on a log or bag without ROS, write a bag")
    proc.add_argument("input", type=Path, help="CSV log or bag with /inceptor/collective")
    proc.add_argument("-o", "--output", type=Path, required=True, help="bag directory to create")
    proc.add_argument("--preset", default="collective_pilot", help="arm preset")
    proc.add_argument("--cockpit", default="collective", help="cockpit name or YAML")
    proc.add_argument("--rate", type=float, default=1000.0, help="resampling rate of a CSV [Hz]")
    proc.set_defaults(func=cmd_process)


def cmd_import_log(args: argparse.Namespace) -> int:
    from ..batch import import_to_bag

    out, count = import_to_bag(args.log, args.output, args.rate)
    print(f"wrote {out}: {count} samples on /inceptor/collective at {args.rate:g} Hz")
    return 0


def cmd_process(args: argparse.Namespace) -> int:
    import time

    from ..batch import process

    start = time.perf_counter()
    summary = process(args.input, args.output, args.preset, args.cockpit, args.rate)
    elapsed = time.perf_counter() - start
    print(f"wrote {summary.output} in {elapsed:.1f} s")
    for topic, count in summary.counts.items():
        print(f"  {topic:<26} {count:>7} messages")
    for stage in summary.stages:
        print(f"  {stage.name}: {stage.summary()}")
    return 0
