"""`arm study ...`: the thesis' validation studies.

`arm study max-moments --preset P [--side S] -o DIR` runs the maximum isometric joint moments
study (thesis 3.6.1), writes one CSV and one PNG per motion plus `summary.csv` into DIR, and
prints our peak moments next to the thesis' (71 / 82 / 107 / 73 N m).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from arm_model import ArmModel


def register(subparsers) -> None:
    """Add the `study` subcommand (and its own subcommands) to ``subparsers``."""
    study = subparsers.add_parser("study", help="validation studies of the thesis (3.6)")
    study_sub = study.add_subparsers(dest="study_command", required=True, metavar="STUDY")
    mm = study_sub.add_parser(
        "max-moments", help="maximum isometric joint moments (thesis 3.6.1)",
        description="Sweep the six joint motions of thesis 3.6.1 at 7 deg/s with each agonist "
                    "group at full activation (no gravity); write CSVs, PNGs and a summary.")
    mm.add_argument("--preset", required=True,
                    help="thesis_reference, collective_pilot, ectomorph or endomorph")
    mm.add_argument("--side", default="right", help="left or right (default: right; joint "
                    "moments are the same for both sides)")
    mm.add_argument("-o", "--output", type=Path, required=True, metavar="DIR",
                    help="output directory (created if missing)")
    mm.set_defaults(func=cmd_max_moments)


def cmd_max_moments(args: argparse.Namespace) -> int:
    from arm_dynamics.max_moments import format_summary, run_study

    from ..reports.max_moments_plot import plot_study, write_results

    model = ArmModel.preset(args.preset, args.side)  # bad preset/side raise before any output
    study = run_study(model)
    csvs, rows = write_results(study, args.output)
    pngs = plot_study(study, args.output)
    print(f"Maximum isometric joint moments (thesis 3.6.1), preset {study.preset}, "
          f"{study.side} arm; sweep 7 deg/s, agonist group a = 1, others a = 0, no gravity")
    print(format_summary(rows))
    print(f"wrote {len(csvs)} CSV and {len(pngs)} PNG files to {args.output}")
    return 0
