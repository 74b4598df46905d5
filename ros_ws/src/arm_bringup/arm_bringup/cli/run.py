"""`arm run`: the live graph on a log or bag (default: the shipped sample)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .argtypes import domain_id, fraction, non_negative_float
from .log_options import add_log_arguments, log_columns
from .process import add_airframe_argument, run_options

DEFAULT_INPUT = Path("bags") / "liverpool_collective_sample.csv"


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "run", help="run the live graph (player -> every stage -> recorder) and record every topic")
    p.add_argument("input", nargs="?", type=Path, default=DEFAULT_INPUT,
                   help=f"CSV log or bag (default: {DEFAULT_INPUT}, the synthetic sample)")
    p.add_argument("-o", "--output", type=Path, help="bag directory to record "
                   "(default: runs/<input name>_<date-time>)")
    p.add_argument("-r", "--rate", type=float, default=1.0,
                   help="replay rate (1 = real time; large values replay unthrottled)")
    p.add_argument("--preset", default="collective_pilot", help="arm preset")
    p.add_argument("--cockpit", default="collective", help="cockpit name or YAML")
    p.add_argument("--tlam", type=fraction, default=0.0, metavar="K",
                   help="co-contraction along the torque-less activation mode, a fraction of "
                        "each frozen instant's k_max in [0, 1] (default 0: relaxed)")
    p.add_argument("--srs-gamma", type=non_negative_float, default=0.0, metavar="GAMMA",
                   help="add the short-range stiffness of the active fibres to every published "
                        "K and lever model (23.4: Cui et al. 2008; default 0: off, the thesis)")
    add_airframe_argument(p)
    p.add_argument("--foxglove", type=int, nargs="?", const=8765, metavar="PORT",
                   help="also serve every topic live to Foxglove/Lichtblick on "
                        "ws://localhost:PORT (default port 8765; docs/rostools/foxglove.md)")
    p.add_argument("--domain-id", type=domain_id, default=None, metavar="N",
                   help="ROS domain of the graph (default: $ROS_DOMAIN_ID when set, else a "
                        "free one; printed at the start, so viewers can join it)")
    p.add_argument("--no-report", dest="report", action="store_false",
                   help="do not write the report (default: RUN/report/index.html)")
    add_log_arguments(p)
    p.set_defaults(func=cmd_run)


def cmd_run(args: argparse.Namespace) -> int:
    from arm_rostools.ros_env import requested_domain

    from ..errors import ArmBringupError
    from ..live import run

    if not args.input.exists():
        raise ArmBringupError(f"{args.input}: no such file or bag")
    summary = run(args.input, args.output, rate=args.rate, preset=args.preset,
                  cockpit=args.cockpit, parameters={"tlam_level": args.tlam,
                                                    **run_options(args)},
                  columns=log_columns(args), foxglove_port=args.foxglove,
                  domain_id=requested_domain(args.domain_id))
    print(summary.text())
    if summary.problems:
        # exit at once: a failed run's report is one command away, not worth the wait
        if (summary.output / "metadata.yaml").exists():
            print(f"  report: not written for a failed run (arm report {summary.output})")
        return 1
    if args.report:
        from ..studies.report.page import write_report

        print(f"  report: {write_report(summary.output)}")
    return 0
