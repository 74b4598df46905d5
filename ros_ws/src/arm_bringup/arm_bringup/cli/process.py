"""`arm import-log` and `arm process`: the batch path (no ROS graph)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .argtypes import fractions, names, non_negative_float, positive_int
from .log_options import add_log_arguments, log_columns


def register(subparsers) -> None:
    imp = subparsers.add_parser(
        "import-log", help="convert a collective log (CSV or MATLAB .mat) into a bag of "
                           "/inceptor/collective")
    imp.add_argument("log", type=Path, help="CSV or .mat log (format: docs/log_format.md)")
    imp.add_argument("-o", "--output", type=Path, required=True, help="bag directory to create")
    imp.add_argument("--rate", type=float, default=1000.0, help="resampling rate [Hz] (1000)")
    add_log_arguments(imp)
    imp.set_defaults(func=cmd_import_log)

    proc = subparsers.add_parser(
        "process", help="run every pipeline stage on logs or bags without ROS, write bags",
        description="One input and one parameter set: OUTPUT is the bag. Several inputs or "
                    "parameter values (comma-separated lists, or --sweep FILE): OUTPUT is a "
                    "folder with one bag per combination and results.csv, the key results of "
                    "every item; --jobs N local workers, or --cluster ADDRESS a Dask "
                    "scheduler. A failing item fails alone: the table says why, exit 1.")
    proc.add_argument("input", type=Path, nargs="+",
                      help="CSV logs or bags with /inceptor/collective")
    proc.add_argument("-o", "--output", type=Path, required=True,
                      help="bag directory (one item) or folder of bags (a sweep) to create")
    proc.add_argument("--preset", type=names, default=("collective_pilot",),
                      help="arm preset(s), comma-separated")
    proc.add_argument("--cockpit", type=names, default=("collective",),
                      help="cockpit name(s) or YAML file(s), comma-separated")
    proc.add_argument("--tlam", type=fractions, default=(0.0,), metavar="K[,K...]",
                      help="TLAM level(s): fractions of each instant's k_max in [0, 1]")
    proc.add_argument("--srs-gamma", type=non_negative_float, default=0.0, metavar="GAMMA",
                      help="add the short-range stiffness of the active fibres to every "
                           "published K and lever model, k = GAMMA F_active / L0 (23.4: Cui et "
                           "al. 2008; default 0: off, the thesis' intrinsic stiffness)")
    add_airframe_argument(proc)
    proc.add_argument("--sweep", type=Path, metavar="FILE",
                      help="YAML with presets, cockpits, tlam_levels lists (they replace the "
                           "options' values)")
    proc.add_argument("-j", "--jobs", type=positive_int, default=1,
                      help="local worker processes (default 1)")
    proc.add_argument("--cluster", metavar="ADDRESS",
                      help="run on the Dask distributed scheduler at ADDRESS (tcp://host:8786); "
                           "its workers must see OUTPUT and the inputs")
    proc.add_argument("--rate", type=float, default=1000.0, help="resampling rate of a CSV [Hz]")
    proc.add_argument("--report", dest="report", action="store_true", default=None,
                      help="write each bag's report, BAG/report/index.html (default: for a "
                           "single run only; a sweep always writes its comparison page, "
                           "OUT/report/index.html, unless --no-report)")
    proc.add_argument("--no-report", dest="report", action="store_false",
                      help="write no report")
    add_log_arguments(proc)
    proc.set_defaults(func=cmd_process)


def cmd_import_log(args: argparse.Namespace) -> int:
    from ..batch import import_to_bag

    out, count = import_to_bag(args.log, args.output, args.rate, columns=log_columns(args))
    print(f"wrote {out}: {count} samples on /inceptor/collective at {args.rate:g} Hz")
    return 0


def cmd_process(args: argparse.Namespace) -> int:
    from .. import sweep

    log_columns(args)  # a bad --column fails before any input is read
    spec = sweep.SweepSpec(args.preset, args.cockpit, args.tlam)
    if args.sweep is not None:
        spec = sweep.load_spec(args.sweep, spec)
    todo = sweep.items(args.input, spec)
    for item in todo:
        if not Path(item.input).exists():
            raise sweep.SweepError(f"{item.input}: no such file or bag")
    if len(todo) == 1 and args.cluster is None:
        return _process_one(todo[0], args)
    return _process_many(todo, args)


def _process_one(item, args: argparse.Namespace) -> int:
    import time

    from ..batch import process

    start = time.perf_counter()
    summary = process(item.input, args.output, item.preset, item.cockpit, args.rate,
                      parameters={"tlam_level": item.tlam_level, **run_options(args)},
                      columns=log_columns(args))
    elapsed = time.perf_counter() - start
    print(f"wrote {summary.output} in {elapsed:.1f} s")
    for topic, count in summary.counts.items():
        print(f"  {topic:<26} {count:>7} messages")
    for stage in summary.stages:
        print(f"  {stage.name}: {stage.summary()}")
    if args.report is not False:
        from ..studies.report.page import write_report

        print(f"  report: {write_report(summary.output)}")
    return 0


def _process_many(todo, args: argparse.Namespace) -> int:
    import sys
    import time

    from .. import sweep
    from ..progress import Progress

    where = f"the Dask cluster at {args.cluster}" if args.cluster else (
        f"{args.jobs} local worker{'s' if args.jobs > 1 else ''}")
    print(f"arm process: {len(todo)} runs on {where}, into {args.output}", flush=True)
    bar = Progress(len(todo), "arm process", sys.stdout, unit="runs")
    failed = 0

    def on_result(result) -> None:
        nonlocal failed
        failed += not result.ok
        bar.update(bar.done + 1, f"{failed} failed" if failed else "")

    start = time.perf_counter()
    try:
        results = sweep.run_sweep(todo, args.output, rate_hz=args.rate, jobs=args.jobs,
                                  cluster=args.cluster, columns=log_columns(args),
                                  report=bool(args.report), on_result=on_result,
                                  parameters=run_options(args))
    finally:
        bar.close()
    print(f"wrote {len(results) - failed} of {len(results)} runs and "
          f"{args.output / 'results.csv'} in {time.perf_counter() - start:.1f} s")
    print(sweep.table_text(results))
    if args.report is not False:
        from ..studies.report.sweep_report import write_sweep_report

        print(f"  comparison report: {write_sweep_report(args.output)}")
    return 1 if failed else 0


def add_airframe_argument(parser: argparse.ArgumentParser) -> None:
    """``--no-airframe``, shared by ``arm process`` and ``arm run``."""
    parser.add_argument("--no-airframe", dest="airframe", action="store_false",
                        help="compute as if the cockpit stood still, even when the log has the "
                             "airframe's motion (default: its vertical acceleration, on "
                             "/airframe/acceleration, is the dynamics' and impedance's base "
                             "acceleration)")


def run_options(args: argparse.Namespace) -> dict[str, float | bool]:
    """The stage options of ``arm process``/``arm run`` beyond the TLAM level, as run
    parameters (recorded in the bag's metadata): only those set, so a default run's metadata
    stays the thesis run's. The airframe's acceleration is on whenever the input has it
    (:func:`arm_bringup.inputs.with_airframe`); ``--no-airframe`` turns it off."""
    out: dict[str, float | bool] = {"srs_gamma": args.srs_gamma} if args.srs_gamma else {}
    if not getattr(args, "airframe", True):
        out["airframe_acceleration"] = False
    return out
