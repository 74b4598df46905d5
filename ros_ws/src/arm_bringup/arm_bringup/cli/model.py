"""`arm model ...` and `arm urdf`: describe a preset and export its URDF."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

# numpy and the model (numba, scipy) are imported by the handlers: building the `arm` parser
# must not pay for them
if TYPE_CHECKING:
    from arm_model import ArmModel

#: The arm hanging alongside the body (thesis 3.6.1.1): q2 = +90 deg, everything else 0.
HANGING_DEG = (0.0, 90.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def _add_model_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--preset", default="collective_pilot",
                   help="thesis_reference, collective_pilot, ectomorph or endomorph "
                        "(default: collective_pilot)")
    p.add_argument("--side", default="left", help="left or right (default: left)")
    p.add_argument("--model-data", type=Path, metavar="DIR",
                   help="folder with edited copies of the model YAML files (segments, "
                        "geometry, muscles, joints); missing ones are the shipped data")


def register(subparsers) -> None:
    model = subparsers.add_parser("model", help="describe the arm model")
    model_sub = model.add_subparsers(dest="model_command", required=True, metavar="COMMAND")
    info = model_sub.add_parser("info", help="bodies, joints and muscles of a preset")
    _add_model_args(info)
    info.set_defaults(func=cmd_model_info)

    posture = model_sub.add_parser(
        "posture", help="the IK posture holding a cockpit's grip (joint angles, muscle l/L0)")
    _add_model_args(posture)
    posture.add_argument("--cockpit", default="collective",
                         help="cockpit name (collective, stepper) or YAML file")
    posture.add_argument("--percent", type=float, default=0.0,
                         help="lever position in percent of travel from the reference (default 0)")
    posture.set_defaults(func=cmd_model_posture, side=None)

    urdf = subparsers.add_parser("urdf", help="write the URDF of a preset")
    _add_model_args(urdf)
    urdf.add_argument("-o", "--output", type=Path, help="output file (default: stdout)")
    urdf.set_defaults(func=cmd_urdf)


def describe(model: ArmModel) -> str:
    """Human-readable summary of a model: bodies, joints, muscles (l/L0 in two postures)."""
    import numpy as np

    from arm_model.model import BODY_NAMES

    p = model.params
    preset = p.preset
    lines = [
        f"Model {preset.name}, {model.side} arm: {preset.description}",
        f"  source: {preset.source}; stature {preset.stature:.2f} m, body mass "
        f"{preset.body_mass:g} kg",
        "",
        "Bodies (body frames: x along the bone, z up at q = 0; CoM in the body frame)",
        f"  {'body':<8} {'length mm':>9} {'mass kg':>8} {'Jxx':>8} {'Jyy':>8} {'Jzz':>8}"
        f"  {'CoM x,y,z mm':<20}",
        f"  {'':<8} {'':>9} {'':>8} {'[kg m^2 x 1e-3 about the CoM]':>26}",
    ]
    lengths = (p.humerus_length, p.forearm_length, p.forearm_length, p.hand_length)
    side_y = -1.0 if model.side == "left" else 1.0
    for k, body in enumerate(BODY_NAMES[1:]):
        j = p.inertia[k] * 1e3
        com = p.com[k] * 1e3 * np.array([1.0, side_y, 1.0]) + 0.0  # no "-0.0"
        lines.append(f"  {body:<8} {lengths[k] * 1e3:>9.1f} {p.mass[k]:>8.3f} {j[0]:>8.4f} "
                     f"{j[1]:>8.4f} {j[2]:>8.4f}  {com[0]:.1f}, {com[1]:.1f}, {com[2]:.1f}")
    grip = p.grip * 1e3 * np.array([1.0, side_y, 1.0]) + 0.0
    lines += [f"  grip point (hand frame): {grip[0]:.1f}, {grip[1]:.1f}, {grip[2]:.1f} mm; "
              f"forearm axis offset d = {p.axis_offset * 1e3:.2f} mm", "",
              "Joints (q = 0: every bone anterior, palm up)",
              f"  {'#':>2} {'name':<27} {'range deg':>14}  positive direction / axis"]
    for i, name in enumerate(model.joint_names):
        lo, hi = np.degrees(model.joint_limits[i])
        lines.append(f"  {i + 1:>2} {name:<27} {lo:>6.0f} .. {hi:<5.0f}  "
                     f"{p.joints.positive[i]} / {p.joints.axes[i]}")
    ref = model.muscle_lengths(np.zeros(7)) / model.optimal_lengths
    hang = model.muscle_lengths(np.radians(HANGING_DEG)) / model.optimal_lengths
    lines += ["", "Muscles (thesis Tables 5-6 order; l/L0 at q = 0 and with the arm hanging, "
                  "q2 = +90 deg)",
              f"  {'#':>2} {'name':<31} {'origin -> insertion':<19} {'L0 mm':>7} {'F0 N':>8}"
              f" {'l/L0 ref':>9} {'l/L0 hang':>9}"]
    for i, name in enumerate(model.muscle_names):
        path = f"{p.muscles.origin[i]} -> {p.muscles.insertion[i]}"
        lines.append(f"  {i + 1:>2} {name:<31} {path:<19} {p.optimal_length[i] * 1e3:>7.1f} "
                     f"{p.peak_force[i]:>8.1f} {ref[i]:>9.3f} {hang[i]:>9.3f}")
    return "\n".join(lines)


def cmd_model_info(args: argparse.Namespace) -> int:
    from arm_model import ArmModel

    print(describe(ArmModel.preset(args.preset, args.side, data_dir=args.model_data)))
    return 0


def initial_posture(preset: str, cockpit_name: str, percent: float = 0.0,
                    data_dir: Path | None = None):
    """(model placed in the cockpit, cockpit, posture q) at ``percent`` of lever travel."""
    from arm_ik.cockpit import load_cockpit
    from arm_ik.stage import NOMINAL_GUESS
    from arm_ik.tracker import LeverIK
    from arm_model import ArmModel

    cockpit = load_cockpit(cockpit_name)
    model = ArmModel.preset(preset, cockpit.side, data_dir=data_dir)
    cockpit = cockpit.seated(model)
    ik = LeverIK(model, cockpit)
    q = ik.initial_posture(cockpit.angle_from_percent(percent), NOMINAL_GUESS)
    return ik.model, cockpit, q


def describe_posture(model: ArmModel, cockpit, q, percent: float) -> str:
    import numpy as np

    grip, _ = model.hand_pose(q)
    lines = [f"Posture of {model.name} ({model.side} arm) holding the {cockpit.name} grip at "
             f"{percent:+g} % of travel (lever "
             f"{np.degrees(cockpit.angle_from_percent(percent)):.2f}"
             f" deg), the minimum of the ergonomic springs plus the muscles' passive energy",
             f"  grip point {grip[0]:+.4f} {grip[1]:+.4f} {grip[2]:+.4f} m from the shoulder; "
             f"pivot {cockpit.pivot[0]:+.3f} {cockpit.pivot[1]:+.3f} {cockpit.pivot[2]:+.3f} m"
             + (f" (seat adjusted: reach x{cockpit.seat_scale:.4f} of {cockpit.seat_reference})"
                if cockpit.seat_scale != 1.0 else ""),
             "", f"  {'joint':<27} {'q deg':>8}   range"]
    for i, name in enumerate(model.joint_names):
        lo, hi = np.degrees(model.joint_limits[i])
        lines.append(f"  {name:<27} {np.degrees(q[i]):>8.2f}   {lo:.0f} .. {hi:.0f}")
    ratio = model.muscle_lengths(q) / model.optimal_lengths
    lines += ["", f"  {'#':>2} {'muscle':<31} {'l/L0':>6}"]
    for i, name in enumerate(model.muscle_names):
        lines.append(f"  {i + 1:>2} {name:<31} {ratio[i]:>6.3f}")
    return "\n".join(lines)


def cmd_model_posture(args: argparse.Namespace) -> int:
    model, cockpit, q = initial_posture(args.preset, args.cockpit, args.percent, args.model_data)
    print(describe_posture(model, cockpit, q, args.percent))
    return 0


def cmd_urdf(args: argparse.Namespace) -> int:
    from arm_model import ArmModel

    text = ArmModel.preset(args.preset, args.side, data_dir=args.model_data).to_urdf()
    if args.output is None:
        sys.stdout.write(text)
        return 0
    from arm_rostools.atomic import write_text_atomic

    write_text_atomic(args.output, text)
    print(f"wrote {args.output}", file=sys.stderr)
    return 0
