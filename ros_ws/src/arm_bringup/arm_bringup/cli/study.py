"""`arm study ...`: the thesis' validation studies.

`arm study max-moments --preset P [--side S] -o DIR` runs the maximum isometric joint moments
study (thesis 3.6.1), writes one CSV and one PNG per motion plus `summary.csv` into DIR, and
prints our peak moments next to the thesis' (71 / 82 / 107 / 73 N m).

`arm study stepper [--preset P] [--cockpit C] -o DIR` runs the stepper study (thesis 3.6.2,
Fig. 35, after Huang et al.): the handlebar driven +-8 deg at 1.25 Hz, IK, static optimisation;
prints the mean activations of deltoid anterior and posterior, biceps and triceps in the pull
and push phases and whether the thesis' phase order holds (a report: exit 0 either way), and
writes `stepper.csv` and `stepper.png` (activations over the normalised cycle, like Fig. 35).
An IK failure (unreachable grip, ...) ends as one line `arm: error: ...` and exit code 2.

`arm study bounce RUN_OR_LOG -o DIR` puts the identified arm in the collective-bounce loop of a
hover rotorcraft (issue 12, `arm_bringup.studies.bounce`): per frozen instant the biodynamic
feedthrough, the critical gearing and the bounce mode, beside Mayo's passive pilot; a run, a
sweep's folder of runs, or a log (processed first for `--preset` x `--tlam`, here: the sweep is
orchestration, above the studies).

`arm study stability RUN -o DIR` (issue 20, `arm_bringup.studies.stability`): per recorded
instant of a run, or of every run in a folder, the lever stiffness and the static stability on
the lever of every linearisation term (K_θ, + K_g, + G, all three), and the smallest torque-less
co-contraction that makes each stable; and every pilot model side by side (`--reflex KP,KD,TAU`
adds the delayed stretch reflex, `--seat-frequency`/`--seat-damping-ratio` change the seat-torso
path's body).

`arm study feedthrough RUN -o DIR [--time T]` (issue 20, `arm_bringup.studies.feedthrough`):
the nonlinear forward dynamics of the arm on a free lever at one recorded instant, shaken by a
small step and sines of cockpit vertical acceleration, beside its linearisation.

Each verb parses its arguments and calls the study (`arm_bringup.studies`): compute, then files.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from .argtypes import (
    checked,
    finite_float,
    fractions,
    names,
    non_negative_float,
    positive_float,
    positive_int,
    reflex_gains,
)
from .loop_options import add_loop_arguments, forward_path

#: The default log of the impedance studies (relative to the checkout, as ``arm run``'s).
DEFAULT_LOG = Path("bags") / "liverpool_collective_sample.csv"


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
    st = study_sub.add_parser(
        "stepper", help="muscle activations on the stepper handlebar (thesis 3.6.2, Fig. 35)",
        description="Drive the stepper handlebar sinusoidally (thesis 3.6.2, after Huang et "
                    "al.), solve the IK and the static optimisation, and report the activations "
                    "of deltoid anterior and posterior, biceps and triceps per phase (pull, "
                    "push) against the thesis' phase order; write stepper.csv and stepper.png.")
    st.add_argument("--preset", default="thesis_reference",
                    help="thesis_reference (default), collective_pilot, ectomorph or endomorph")
    st.add_argument("--cockpit", default="stepper",
                    help="cockpit name or YAML file (default: stepper; the arm's side is the "
                         "cockpit's)")
    st.add_argument("--amplitude-deg", type=positive_float, default=8.0, metavar="DEG",
                    help="handlebar amplitude either way [deg] (default: 8)")
    st.add_argument("--frequency", type=positive_float, default=1.25, metavar="HZ",
                    help="handlebar frequency [Hz] (default: 1.25)")
    st.add_argument("--cycles", type=_cycles, default=5, metavar="N",
                    help="cycles simulated, the first discarded as transient (default: 5)")
    st.add_argument("-o", "--output", type=Path, required=True, metavar="DIR",
                    help="output directory (created if missing)")
    st.set_defaults(func=cmd_stepper)
    tl = study_sub.add_parser(
        "tlam", help="torque-less activation modes at a frozen instant (thesis 4.3.4, "
                     "Figs. 44-45)",
        description="At one frozen instant of the log (default t = 27.5 s, the thesis'): the "
                    "minimal activation (static optimisation), the torque-less modes, "
                    "a = a_min + k V b for k from 0 to k_max, and the hand K, R and the lever's "
                    "k, r, natural frequency along k, beside the thesis' +30 % and x4; write "
                    "tlam_sweep.csv, tlam_modes.csv and tlam.png.")
    tl.add_argument("log", nargs="?", type=Path, default=DEFAULT_LOG,
                    help=f"CSV log or bag (default: {DEFAULT_LOG}, the synthetic sample)")
    tl.add_argument("--preset", default="collective_pilot",
                    help="collective_pilot (default), thesis_reference, ectomorph or endomorph")
    tl.add_argument("--time", type=finite_float, default=27.5, metavar="S",
                    help="the frozen instant [s] (default: 27.5, thesis Fig. 44)")
    tl.add_argument("--levels", type=_levels, default=11, metavar="N",
                    help="evenly spaced k/k_max in [0, 1] (default: 11)")
    tl.add_argument("-o", "--output", type=Path, required=True, metavar="DIR",
                    help="output directory (created if missing)")
    tl.set_defaults(func=cmd_tlam)
    bt = study_sub.add_parser(
        "body-types", help="ectomorph, mesomorph and endomorph on the same trace (thesis "
                           "4.3.5, Fig. 46)",
        description="The three pilots, each in its own seat, at every frozen instant (every 5 s "
                    "from 2.5 s): the lever's k and r and the hand's tr K and tr R, mean "
                    "differences against the mesomorph (collective_pilot) beside the thesis', "
                    "under the presets' peak forces (A) and the thesis' literal reading (B), "
                    "and the postures at 50 %; write body_types.csv, postures.csv and "
                    "body_types.png.")
    bt.add_argument("log", nargs="?", type=Path, default=DEFAULT_LOG,
                    help=f"CSV log or bag (default: {DEFAULT_LOG}, the synthetic sample)")
    bt.add_argument("-o", "--output", type=Path, required=True, metavar="DIR",
                    help="output directory (created if missing)")
    bt.set_defaults(func=cmd_body_types)
    bo = study_sub.add_parser(
        "bounce", help="the identified arm in the collective-bounce loop (critical gearing, "
                       "bounce mode, beside Mayo's passive pilot)",
        description="For every frozen instant of a run: the biodynamic feedthrough from cockpit "
                    "vertical acceleration to lever rotation, b/(m s^2 + r s + k), closed with a "
                    "hover rotorcraft (heave + rotor coning, Bo105 by default) through the "
                    "collective gearing: the critical gearing, the bounce mode at the nominal "
                    "gearing, root locus and frequency response; Mayo's mesomorph beside it. "
                    "RUN_OR_LOG is a run (bag directory), a folder of runs (an arm process "
                    "sweep: TLAM levels and body types side by side) or a log, processed first "
                    "into DIR/runs for --preset x --tlam. Writes bounce.csv, summary.csv, "
                    "pilots.csv, root_locus.csv, frequency_response.csv, sensitivity.csv (every "
                    "pilot variant with every combination of the loop's elements), coupled.csv "
                    "and coupled_modes.csv (the linear pilot in time at 0.9 and 1.1 G_crit), "
                    "nonlinear.csv and nonlinear_modes.csv (the nonlinear arm in the loop) and "
                    "their PNGs into DIR, and each run's rows into <run>/bounce/ for its "
                    "report.")
    bo.add_argument("input", type=Path, metavar="RUN_OR_LOG",
                    help="a run, a folder of runs, or a CSV/.mat log or input bag")
    bo.add_argument("-o", "--output", type=Path, required=True, metavar="DIR",
                    help="output directory (created if missing)")
    bo.add_argument("--gearing", type=positive_float, default=None, metavar="G",
                    help="nominal collective gearing [rad of blade pitch per rad of lever] "
                         "(default: 0.5)")
    bo.add_argument("--max-gearing", type=positive_float, default=None, metavar="G",
                    help="largest gearing searched for the loss of stability (default: 100)")
    bo.add_argument("--pilot-model", type=Path, action="append", default=[], metavar="FILE",
                    help="a published pilot model to add (YAML: name, numerator, denominator "
                         "in rad per m/s^2, source); repeatable")
    bo.add_argument("--preset", type=names, default=None,
                    help="with a log: arm preset(s), comma-separated (default collective_pilot)")
    bo.add_argument("--tlam", type=fractions, default=None, metavar="K[,K...]",
                    help="with a log: TLAM level(s) in [0, 1], comma-separated (default 0)")
    bo.add_argument("-j", "--jobs", type=positive_int, default=1,
                    help="with a log: local worker processes for its runs (default 1)")
    bo.add_argument("--no-airframe", dest="airframe", action="store_false",
                    help="with a log: process it as if the cockpit stood still (default: the "
                         "airframe's acceleration, when the log has it, is the stages' base "
                         "acceleration)")
    add_loop_arguments(bo)
    bo.add_argument("--reflex", type=reflex_gains, default=None, metavar="KP,KD,TAU",
                    help="add the arm with a delayed stretch reflex (length gain [-], velocity "
                         "gain [s], delay [s]) to the sensitivity table's pilots; no default")
    bo.set_defaults(func=cmd_bounce)
    sb = study_sub.add_parser(
        "stability", help="every linearisation term, the static stability on the lever and the "
                          "co-contraction that restores it",
        description="For every frozen instant of a run (or of every run in a folder): the "
                    "lever stiffness and the lowest eigenvalue of the stiffness reduced to the "
                    "free motions of the hand on the grip, with the joint stiffness K_theta "
                    "(the thesis), + K_g (gravity), + G (the moment arms' geometry) and all "
                    "three; and for each the smallest torque-less co-contraction (a fraction "
                    "of k_max) that makes it positive definite; and every pilot model at the "
                    "lever side by side (the variants, the short-range stiffness, the seat-torso "
                    "path, and the reflexes given with --reflex), beside Mayo's. Writes "
                    "stability.csv, stability_curves.csv, stability.png, side_by_side.csv, "
                    "side_by_side_responses.csv and side_by_side.png into DIR, and each run's "
                    "rows into <run>/stability/ for its report.")
    sb.add_argument("input", type=Path, metavar="RUN", help="a run, or a folder of runs")
    sb.add_argument("-o", "--output", type=Path, required=True, metavar="DIR",
                    help="output directory (created if missing)")
    sb.add_argument("--grid", type=_levels, default=None, metavar="N",
                    help="co-contraction levels scanned before the bisection (default 41)")
    sb.add_argument("--reflex", type=reflex_gains, action="append", default=[],
                    metavar="KP,KD,TAU",
                    help="add the pilot models with a delayed stretch reflex of length gain KP "
                         "[-], velocity gain KD [s] and delay TAU [s] to side_by_side.csv "
                         "(repeatable; no default: no published values are built in)")
    sb.add_argument("--seat-frequency", type=positive_float, default=None, metavar="HZ",
                    help="natural frequency of the seated body's vertical mode (default 5, "
                         "Fairley & Griffin 1989)")
    sb.add_argument("--seat-damping-ratio", type=non_negative_float, default=None,
                    metavar="ZETA", help="its damping ratio (default 0.475, the same source)")
    sb.set_defaults(func=cmd_stability)
    af = study_sub.add_parser(
        "airframe", help="a run's frozen instants with the airframe's acceleration and with the "
                         "cockpit standing still",
        description="For a run whose stages read /airframe/acceleration (a log with the "
                    "airframe's motion): at every recorded instant, the cockpit's vertical "
                    "acceleration, the activations' sum, the lever's k and the full variant's "
                    "lowest stiffness, with it and with the cockpit standing still (the static "
                    "optimisation and the impedance rebuilt without it). Writes "
                    "<run>/airframe/airframe.csv, which the run's report shows.")
    af.add_argument("run", type=Path, metavar="RUN", help="a run (bag directory)")
    af.set_defaults(func=cmd_airframe)
    fe = study_sub.add_parser(
        "feedthrough", help="the nonlinear forward dynamics on the lever against the "
                            "linearisation, at one instant",
        description="At one recorded instant of a run (--time, default the first): the arm held "
                    "at its posture and activations on a free lever (the lever's hardware from "
                    "the cockpit), simulated under a small step and sines of cockpit vertical "
                    "acceleration, beside the linear model with both free motions and the full "
                    "stiffness, and the condensed thesis-style feedthrough with K_theta. Writes "
                    "histories.csv, responses.csv and feedthrough_check.png into DIR.")
    fe.add_argument("input", type=Path, metavar="RUN", help="a run (bag directory)")
    fe.add_argument("-o", "--output", type=Path, required=True, metavar="DIR",
                    help="output directory (created if missing)")
    fe.add_argument("--time", type=finite_float, default=None, metavar="T",
                    help="the recorded instant [s] (default: the first)")
    fe.add_argument("--amplitude", type=positive_float, default=None, metavar="G",
                    help="amplitude of the step and the sines [g] (default 0.001)")
    fe.add_argument("--frequencies", type=_frequencies, default=None, metavar="F[,F...]",
                    help="sine frequencies [Hz] (default 0.5,1,2,4)")
    fe.add_argument("--duration", type=positive_float, default=None, metavar="S",
                    help="length of each run [s] (default 8)")
    fe.set_defaults(func=cmd_feedthrough)


_levels = checked(int, lambda v: v >= 2, "need at least 2 levels (k = 0 and k_max): {text}")


def _frequencies(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a list of numbers: {text}") from None
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"frequencies must be positive numbers: {text}")
    return values
_cycles = checked(int, lambda v: v >= 2, "need at least 2 cycles (the first is discarded): "
                                         "{text}")


def cmd_max_moments(args: argparse.Namespace) -> int:
    from arm_dynamics.max_moments import run_study
    from arm_model import ArmModel

    from ..studies.max_moments.files import format_summary, plot_study, write_results

    model = ArmModel.preset(args.preset, args.side)  # bad preset/side raise before any output
    study = run_study(model)
    csvs, rows = write_results(study, args.output)
    pngs = plot_study(study, args.output)
    print(f"Maximum isometric joint moments (thesis 3.6.1), preset {study.preset}, "
          f"{study.side} arm; sweep 7 deg/s, agonist group a = 1, others a = 0, no gravity")
    print(format_summary(rows))
    print(f"wrote {len(csvs)} CSV and {len(pngs)} PNG files to {args.output}")
    return 0


def cmd_stepper(args: argparse.Namespace) -> int:
    from arm_dynamics import stepper
    from arm_ik.cockpit import load_cockpit
    from arm_ik.tracker import LeverIK
    from arm_model import ArmModel

    from ..errors import ParameterError
    from ..studies.stepper import files

    cockpit = load_cockpit(args.cockpit)  # bad cockpit/preset raise before any output
    ik = LeverIK(ArmModel.preset(args.preset, cockpit.side), cockpit)
    try:
        drive = stepper.StepperDrive(amplitude=math.radians(args.amplitude_deg),
                                     frequency=args.frequency, cycles=args.cycles)
    except ValueError as exc:
        raise ParameterError(str(exc)) from None
    result = stepper.run_study(ik, drive)  # an IK failure raises (one line, exit 2)
    out = Path(args.output)
    files.write_study(result, out)
    print(files.describe(result))
    print(files.format_table(result))
    print(files.describe_health(result))
    print(f"wrote stepper.csv and stepper.png to {out}")
    return 0


def cmd_tlam(args: argparse.Namespace) -> int:
    from arm_model import ArmModel

    from ..studies.tlam import compute, files
    from ..studies.trace import describe_source, load_trace

    ArmModel.preset(args.preset, "left")  # a bad preset fails before the log is read
    trace = load_trace(args.log)
    study = compute.run_tlam(trace, args.preset, args.time, args.levels,
                             describe_source(args.log, trace))
    paths = files.write_tlam(study, args.output)
    print(files.format_tlam_table(study))
    print(f"wrote {', '.join(p.name for p in paths)} to {args.output}")
    return 0


def cmd_body_types(args: argparse.Namespace) -> int:
    from ..studies.body_types import compute, files
    from ..studies.trace import describe_source, load_trace

    trace = load_trace(args.log)
    result = compute.run_body_types(trace, describe_source(args.log, trace))
    paths = files.write_body_types(result, args.output, trace)
    print(files.format_body_types_table(result))
    print(f"wrote {', '.join(p.name for p in paths)} to {args.output}")
    return 0


def cmd_bounce(args: argparse.Namespace) -> int:
    from arm_coupling.loop import MAX_GEARING
    from arm_coupling.rotorcraft import load_rotorcraft

    from ..studies.bounce import compute, files, inputs
    from ..studies.errors import BounceStudyError
    from ..studies.report.page import write_report
    from ..studies.report.sweep_report import write_sweep_report
    from ..studies.results import INDEX, is_sweep, report_dir, sweep_report_dir

    # everything that can be refused is checked before any processing
    rotorcraft = load_rotorcraft(args.rotorcraft)
    pilots = [inputs.load_pilot_model(p) for p in args.pilot_model]
    gearing = compute.NOMINAL_GEARING if args.gearing is None else args.gearing
    top = MAX_GEARING if args.max_gearing is None else args.max_gearing
    if top <= gearing:
        raise BounceStudyError(f"--max-gearing {top:g} must exceed the nominal gearing "
                               f"{gearing:g}")
    from arm_impedance.reflex import ReflexGains

    path = forward_path(args)
    reflex = None if args.reflex is None else ReflexGains(*args.reflex)
    runs = _bounce_runs(args)
    study = compute.run_study(runs, rotorcraft, gearing, top, pilots, args.inflow, path, reflex)
    table = files.study_sensitivity(study)
    nonlinear = files.nonlinear_coupled(study)
    paths = files.write_study(study, args.output, table, nonlinear)
    print(files.format_table(study))
    print(files.format_sensitivity(table))
    print(files.format_nonlinear(nonlinear))
    print(f"wrote {', '.join(p.name for p in paths)} to {args.output}")
    # existing reports show the study from now on: each run's, and a sweep folder's page
    for run in study.runs:
        index = report_dir(run.path) / INDEX
        if index.exists():
            write_report(run.path)
            print(f"updated the report {index}")
    if is_sweep(args.input) and (sweep_report_dir(args.input) / INDEX).exists():
        print(f"updated the sweep report {write_sweep_report(args.input)}")
    return 0


def cmd_airframe(args: argparse.Namespace) -> int:
    from arm_rostools.atomic import write_text_atomic

    from ..studies import airframe
    from ..studies.errors import RunInputError
    from ..studies.report.page import write_report
    from ..studies.results import INDEX, airframe_csv, number, report_dir, rows_text

    rows = airframe.compare(args.run)
    if not rows:
        raise RunInputError(f"{args.run}: its stages did not read the airframe's acceleration "
                            "(a log without the airframe's motion, or --no-airframe)")
    path = airframe_csv(args.run)
    write_text_atomic(path, rows_text(airframe.COLUMNS,
                                      [[number(v) for v in r.values()] for r in rows]))
    print(f"{'t [s]':>7} {'a_z [m/s2]':>11} {'k with':>9} {'k without':>10} {'change':>9} "
          f"{'full lowest with/without [N m/rad]':>36}")
    for r in rows:
        print(f"{r.t:7.2f} {r.vertical:11.4f} {r.k_with:9.4f} {r.k_without:10.4f} "
              f"{100 * (r.k_with / r.k_without - 1):8.4f}% {r.full_lowest_with:17.4f} / "
              f"{r.full_lowest_without:.4f}")
    print(f"wrote {path}")
    if (report_dir(args.run) / INDEX).exists():
        write_report(args.run)
        print(f"updated the report {report_dir(args.run) / INDEX}")
    return 0


def cmd_stability(args: argparse.Namespace) -> int:
    from arm_impedance.reflex import ReflexGains
    from arm_impedance.seat import SeatBody
    from arm_impedance.stabilise import DEFAULT_GRID

    from ..studies.instants import find_runs
    from ..studies.report.page import write_report
    from ..studies.results import INDEX, report_dir
    from ..studies.stability import compute, files

    seat = SeatBody()
    if args.seat_frequency is not None or args.seat_damping_ratio is not None:
        seat = SeatBody(seat.natural_frequency_hz if args.seat_frequency is None
                        else args.seat_frequency,
                        seat.damping_ratio if args.seat_damping_ratio is None
                        else args.seat_damping_ratio, "given on the command line")
    runs = compute.run_study(find_runs(args.input),
                             DEFAULT_GRID if args.grid is None else args.grid,
                             [ReflexGains(*r) for r in args.reflex], seat)
    paths = files.write_study(runs, args.output)
    print(files.format_table(runs))
    print(f"wrote {', '.join(p.name for p in paths)} to {args.output}")
    for run in runs:
        index = report_dir(run.path) / INDEX
        if index.exists():
            write_report(run.path)
            print(f"updated the report {index}")
    return 0


def cmd_feedthrough(args: argparse.Namespace) -> int:
    from ..studies.feedthrough import compute, files
    from ..studies.instants import find_runs

    runs = find_runs(args.input)
    if len(runs) != 1:
        from ..studies.errors import StudyError

        raise StudyError(f"{args.input}: a folder of {len(runs)} runs: give one run")
    study = compute.run_study(
        runs[0], args.time, compute.AMPLITUDE_G if args.amplitude is None else args.amplitude,
        compute.FREQUENCIES if args.frequencies is None else args.frequencies,
        compute.DURATION_S if args.duration is None else args.duration)
    paths = files.write_study(study, args.output)
    print(files.format_table(study))
    print(f"wrote {', '.join(p.name for p in paths)} to {args.output}")
    return 0


def _bounce_runs(args: argparse.Namespace) -> list[Path]:
    """The runs ``arm study bounce`` studies: those at ``args.input``
    (:func:`arm_bringup.studies.instants.find_runs`), or, for a log or an input bag, the
    runs of ``arm process`` for ``--preset`` x ``--tlam`` written into ``OUTPUT/runs``.

    Raises:
        BounceStudyError: No such input; --preset/--tlam with runs; a run that failed.
        arm_bringup.sweep.SweepError: ``OUTPUT/runs`` exists and is not empty.
    """
    from .. import sweep
    from ..studies.bounce.inputs import needs_processing
    from ..studies.errors import BounceStudyError
    from ..studies.instants import find_runs

    p = Path(args.input)
    if needs_processing(p):
        spec = sweep.SweepSpec(tuple(args.preset or ("collective_pilot",)), ("collective",),
                               tuple(args.tlam or (0.0,)))
        results = sweep.run_sweep(sweep.items([p], spec), Path(args.output) / "runs",
                                  jobs=args.jobs,
                                  parameters=None if args.airframe else {
                                      "airframe_acceleration": False})
        failed = [r for r in results if not r.ok]
        if failed:
            raise BounceStudyError(f"{p}: {len(failed)} of {len(results)} runs failed, first: "
                                   f"{failed[0].error}")
        return [Path(r.bag) for r in results]
    if args.preset is not None or args.tlam is not None or not args.airframe:
        raise BounceStudyError(f"{p}: --preset, --tlam and --no-airframe apply to a log; a run "
                               "was recorded with its own (give a log, or a folder of runs of "
                               "arm process)")
    return find_runs(p)
