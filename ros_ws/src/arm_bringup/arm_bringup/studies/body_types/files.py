"""The body-type study's files and printed table: ``body_types.csv``, ``postures.csv``,
``body_types.png`` (thesis Fig. 46) and the differences against the mesomorph beside the
thesis'."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from arm_rostools.atomic import write_bytes_atomic, write_text_atomic

from ...logs import CollectiveTrace
from ..results import figure, number, png, rows_text
from ..thesis import BODY_TYPE_NAMES, MESOMORPH, THESIS_BODY_TYPE_DIFFERENCES
from ..tlam.files import HAND_AXES
from .compute import READING_A, READING_B, READINGS, BodyTypeStudy


def body_types_columns() -> list[str]:
    """Header of ``body_types.csv``: one row per reading, pilot and frozen instant."""
    cols = ["reading", "preset", "body_type", "t", "lever_angle_deg", "lever_k_Nm_per_rad",
            "lever_r_Nms_per_rad", "lever_m_kgm2", "lever_natural_frequency_hz",
            "lever_damping_ratio", "trace_K", "trace_R", "activation_sum", "activation_max",
            "reserve_max_Nm", "grip_error_m", "peak_force_scale", "seat_scale"]
    cols += [f"K_{a}{a}" for a in HAND_AXES] + [f"R_{a}{a}" for a in HAND_AXES]
    return cols


def body_types_csv_text(studies: Sequence[BodyTypeStudy]) -> str:
    """``body_types.csv``: per reading, pilot and instant the lever's k [N m/rad], r
    [N m s/rad], m [kg m²], natural frequency [Hz], damping ratio, the hand's tr K, tr R and
    diagonals (grip point, world frame), the activations' sum and maximum, and the checks (the
    largest reserve [N m] and grip error [m] of the pilot's instants)."""
    what = ("body types (thesis 4.3.5, Fig. 46): the same lever trace, each pilot in its own "
            "seat (arm_ik.cockpit.LeverCockpit.seated); readings: "
            + "; ".join(f"{k}: {v}" for k, v in READINGS.items()))
    rows = []
    for study in studies:
        for p in study.pilots:
            tr, imp = p.trace, p.impedance
            lever, hand = imp.lever, imp.hand
            for i in range(len(tr.t)):
                row = [tr.t[i], math.degrees(tr.lever_angle[i]), lever.stiffness[i],
                       lever.damping[i], lever.inertia[i],
                       lever.natural_frequency[i] / (2 * math.pi), lever.damping_ratio[i],
                       np.trace(hand.stiffness[i]), np.trace(hand.damping[i]),
                       tr.activation[i].sum(), tr.activation[i].max(), tr.reserve,
                       tr.grip_error, tr.peak_force_scale, tr.seat_scale]
                row += list(np.diag(hand.stiffness[i])) + list(np.diag(hand.damping[i]))
                rows.append([study.reading, tr.preset,
                             BODY_TYPE_NAMES.get(tr.preset, tr.preset)]
                            + [number(x) for x in row])
    return rows_text(body_types_columns(), rows, (what, *[s.source for s in studies[:1]]))


def postures_csv_text(study: BodyTypeStudy) -> str:
    """``postures.csv``: each pilot's joint angles [deg] at the 50 % lever position, seated
    (the study's) and in the cockpit as built (empty where out of reach), and the seat."""
    names = study.pilots[0].trace.model.joint_names
    what = ("postures at the 50 % lever position (IK energy minimum from the IK stage's nominal "
            "guess); seated = the seat moved for the pilot, unseated = the cockpit as built; "
            "angles in deg")
    header = (["preset", "body_type", "seat", "seat_scale", "seat_shift_x_m", "seat_shift_y_m",
               "seat_shift_z_m"] + [f"{n}_deg" for n in names])
    rows = []
    for p in study.pilots:
        tr = p.trace
        for seat, q in (("seated", tr.posture_50), ("unseated", tr.posture_50_unseated)):
            scale, shift = (tr.seat_scale, tr.seat_shift) if seat == "seated" else \
                (1.0, np.zeros(3))
            angles = [""] * len(names) if q is None else [number(x) for x in np.degrees(q)]
            rows.append([tr.preset, BODY_TYPE_NAMES.get(tr.preset, tr.preset), seat,
                         number(scale)] + [number(x) for x in shift] + angles)
    return rows_text(header, rows, (what,))


def write_body_types(studies: Sequence[BodyTypeStudy], out: str | Path,
                     trace: CollectiveTrace | None = None) -> list[Path]:
    """body_types.csv, postures.csv and body_types.png in ``out`` (written atomically);
    ``trace`` draws the whole lever trace behind the frozen instants."""
    out = Path(out)
    paths = [out / "body_types.csv", out / "postures.csv", out / "body_types.png"]
    write_text_atomic(paths[0], body_types_csv_text(studies))
    write_text_atomic(paths[1], postures_csv_text(studies[0]))
    write_bytes_atomic(paths[2], png(body_types_figure(studies, trace)))
    return paths


_PILOT_COLOURS = {"ectomorph": "tab:green", MESOMORPH: "tab:blue", "endomorph": "tab:red"}


_READING_STYLES = {READING_A: "-", READING_B: "--"}


def body_types_figure(studies: Sequence[BodyTypeStudy], trace: CollectiveTrace | None = None):
    """Fig. 46: the lever's k and r and the hand's tr K and tr R at the frozen instants per
    pilot (reading A solid, B dashed), the lever angle (the whole ``trace`` if given), and
    the postures at 50 %."""
    fig = figure(11.0, 12.0)
    grid = fig.add_gridspec(4, 2, height_ratios=(0.7, 1.0, 1.0, 1.1))
    first = studies[0]
    t = first.pilots[0].trace.t
    ax = fig.add_subplot(grid[0, :])
    if trace is not None:
        ax.plot(trace.t, np.degrees(trace.angle), color="0.5", lw=0.8, label="lever angle")
    ax.plot(t, np.degrees(first.pilots[0].trace.lever_angle), "o", color="k",
            label="frozen instants")
    ax.set_ylabel("lever [deg]")
    ax.set_xlabel("t [s]")
    ax.set_title("the lever trace and the frozen instants (every 5 s from 2.5 s)", fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    ax.grid(True, alpha=0.3)
    panels = (("lever_k", "lever stiffness k_lever [N m/rad]", grid[1, 0]),
              ("lever_r", "lever damping r_lever [N m s/rad]", grid[1, 1]),
              ("trace_K", "hand tr K [N/m + N m/rad]", grid[2, 0]),
              ("trace_R", "hand tr R [N s/m + N m s/rad]", grid[2, 1]))
    for measure, label, cell in panels:
        ax = fig.add_subplot(cell)
        for study in studies:
            for p in study.pilots:
                name = p.trace.preset
                diff = "" if name == study.reference else \
                    f" {100 * study.difference(name, measure):+.1f} %"
                ax.plot(p.trace.t, p.measure(measure), _READING_STYLES.get(study.reading, ":"),
                        marker="o", ms=3, color=_PILOT_COLOURS.get(name, "k"),
                        label=f"{BODY_TYPE_NAMES.get(name, name)} ({study.reading})"
                              f"{diff}")
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("t [s]")
        low, high = ax.get_ylim()
        ax.set_ylim(low, high + 0.45 * (high - low))  # room for the legend above the curves
        ax.legend(fontsize=6.5, ncol=2, loc="upper center")
        ax.grid(True, alpha=0.3)
    ax = fig.add_subplot(grid[3, :])
    names = first.pilots[0].trace.model.joint_names
    x = np.arange(len(names))
    width = 0.8 / (2 * len(first.pilots))
    j = 0
    for p in first.pilots:
        colour = _PILOT_COLOURS.get(p.trace.preset, "k")
        for seat, q, hatch in (("seated", p.trace.posture_50, None),
                               ("as built", p.trace.posture_50_unseated, "//")):
            label = f"{BODY_TYPE_NAMES.get(p.trace.preset)} {seat}"
            if q is None:
                label += " (out of reach)"
                q = np.full(len(names), np.nan)
            ax.bar(x + (j - len(first.pilots)) * width + width / 2, np.degrees(q), width,
                   color=colour, alpha=1.0 if hatch is None else 0.45, hatch=hatch,
                   label=label)
            j += 1
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_xticks(x)
    ax.set_xticklabels([n.replace("_", " ") for n in names], fontsize=7)
    ax.set_ylabel("joint angle [deg]")
    ax.set_title("postures at 50 % lever: seated (the seat moved per pilot) and in the cockpit "
                 "as built", fontsize=9)
    ax.legend(fontsize=6.5, ncol=3)
    ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle("Body types (thesis 4.3.5, Fig. 46) on the same lever trace: A = the presets' "
                 "F0 (m/80 kg), B = the Table 14 pilot's F0 unscaled, others m/70 kg",
                 fontsize=10)
    fig.tight_layout()
    return fig


def format_body_types_table(studies: Sequence[BodyTypeStudy]) -> str:
    """The printed report: per reading the time means and differences against the mesomorph
    beside the thesis', then the postures at 50 %."""
    first = studies[0]
    n = len(first.pilots[0].trace.t)
    t = first.pilots[0].trace.t
    lines = [f"Body types (thesis 4.3.5, Fig. 46): {n} frozen instants t = {t[0]:g}, "
             f"{t[1] if n > 1 else t[0]:g}, ..., {t[-1]:g} s; each pilot in its own seat; "
             "gravity only, no TLAM (as the thesis)"]
    for study in studies:
        ref = study.pilot(study.reference)
        heads = ("mean k_lever", "mean r_lever", "mean tr K", "mean tr R")
        units = ("[N m/rad]", "[N m s/rad]", "[N/m..]", "[N s/m..]")
        lines += ["", f"reading {study.reading}: {READINGS[study.reading]}",
                  "  " + "pilot".ljust(30) + f" {'F0/tbl':>6}"
                  + "".join(f"  {h:>12}" for h in heads)
                  + "".join(f"  {h:>9}" for h in ("d k_lever", "d r_lever", "d tr K", "d tr R"))
                  + "   thesis dK / dR",
                  "  " + " " * 37 + "".join(f"  {u:>12}" for u in units)]
        for p in study.pilots:
            tr = p.trace
            body = BODY_TYPE_NAMES.get(tr.preset, "?")
            name = tr.preset if body == tr.preset else f"{tr.preset} ({body})"
            if tr.preset == study.reference:
                diffs = "  (reference)"
                thesis = ""
            else:
                diffs = "".join(f"  {100 * study.difference(tr.preset, m):+7.1f} %"
                                for m in ("lever_k", "lever_r", "trace_K", "trace_R"))
                th = THESIS_BODY_TYPE_DIFFERENCES.get(tr.preset)
                thesis = "" if th is None else f"   {100 * th[0]:+.0f} % / {100 * th[1]:+.0f} %"
            lines.append(f"  {name:<30s} {tr.peak_force_scale:6.3f}  "
                         f"{p.lever_stiffness.mean():12.3f}  {p.lever_damping.mean():12.4f}  "
                         f"{p.trace_stiffness.mean():12.2f}  {p.trace_damping.mean():12.3f}"
                         f"{diffs}{thesis}")
        lines.append(f"  checks: largest reserve {max(p.trace.reserve for p in study.pilots):.1e}"
                     f" N m, largest grip error {max(p.trace.grip_error for p in study.pilots):.1e}"
                     f" m; mesomorph mean lever natural frequency "
                     f"{np.mean(ref.impedance.lever.natural_frequency) / (2 * math.pi):.2f} Hz")
    lines += ["", *posture_lines(first)]
    return "\n".join(lines)


def posture_lines(study: BodyTypeStudy) -> list[str]:
    """Joint angles at 50 % per pilot, seated and as built (part of the printed report): one
    row per joint, one column per pilot and seat, and the largest difference to the
    mesomorph's seated posture."""
    names = study.pilots[0].trace.model.joint_names
    ref = study.pilot(study.reference).trace.posture_50
    columns = []
    for p in study.pilots:
        label = BODY_TYPE_NAMES.get(p.trace.preset, p.trace.preset)
        columns.append((f"{label} seated", p.trace.posture_50))
        columns.append((f"{label} as built", p.trace.posture_50_unseated))
    width = max(len(c[0]) for c in columns) + 2
    head = "  " + "joint [deg]".ljust(28) + "".join(c[0].rjust(width) for c in columns)
    lines = ["postures at 50 % lever (seated: the seat moved so that the grip, seen from the "
             "shoulder, scales with the reach; as built: the cockpit's seat, for the "
             "mesomorph):", head]
    for j, name in enumerate(names):
        cells = "".join(("-" if q is None else f"{math.degrees(q[j]):.1f}").rjust(width)
                        for _, q in columns)
        lines.append("  " + name.ljust(28) + cells)
    cells = "".join(("out of reach" if q is None else
                     f"{np.degrees(np.abs(q - ref)).max():.1f}").rjust(width)
                    for _, q in columns)
    lines.append("  " + "max |q - q_meso seated|".ljust(28) + cells)
    scales = "".join((f"{p.trace.seat_scale:.3f}".rjust(width) + "1.000".rjust(width))
                     for p in study.pilots)
    lines.append("  " + "seat scale (reach / meso)".ljust(28) + scales)
    return lines

