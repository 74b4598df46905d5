"""`arm report RUN_DIR [-o DIR]`: the HTML report of one run, from its bag alone, or the
comparison page of an `arm process` sweep folder (its results.csv and bags)."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(subparsers) -> None:
    rep = subparsers.add_parser(
        "report", help="HTML page with figures and CSVs of a run, from its bag (docs/report.md)")
    rep.add_argument("run_dir", type=Path, metavar="RUN_DIR",
                     help="bag of the run (directory as `arm run`/`arm process` write it, or "
                          "an .mcap file), or a sweep folder of `arm process` (results.csv)")
    rep.add_argument("-o", "--output", type=Path, default=None, metavar="DIR",
                     help="folder to write index.html, the PNGs and the CSVs into "
                          "(default: RUN_DIR/report)")
    rep.set_defaults(func=cmd_report)


def written_line(index: Path, seconds: float) -> str:
    """What ``arm report`` prints once the page is written: the page, how many figures and
    CSVs it links and their size, and the time it took."""
    from ..studies.report.page import report_files

    pngs, csvs = report_files(index)
    size = sum(p.stat().st_size for p in (index, *pngs, *csvs) if p.is_file())
    return (f"wrote {index}: {len(pngs)} figure{'s' * (len(pngs) != 1)} (PNG) and "
            f"{len(csvs)} CSV{'s' * (len(csvs) != 1)}, {size / 1e6:.1f} MB in all, in "
            f"{seconds:.1f} s")


def cmd_report(args: argparse.Namespace) -> int:
    import time

    from ..studies.report.page import write_report
    from ..studies.report.sweep_report import write_sweep_report
    from ..studies.results import is_sweep

    start = time.perf_counter()
    writer = write_sweep_report if is_sweep(args.run_dir) else write_report
    index = writer(args.run_dir, args.output)
    print(written_line(index, time.perf_counter() - start))
    return 0
