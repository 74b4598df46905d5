"""The TLAM study's files and printed table: ``tlam_sweep.csv``, ``tlam_modes.csv``,
``tlam.png`` (thesis Figs. 44-45 side by side) and the thesis' figures beside ours.

CSV files: ``#`` comment lines (what and where from), one header, then the rows
(:func:`arm_bringup.studies.results.rows_text`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from arm_rostools.atomic import write_bytes_atomic, write_text_atomic

from ..results import figure, number, png, rows_text
from ..thesis import THESIS_TLAM_DAMPING_GAIN, THESIS_TLAM_STIFFNESS_GAIN
from .compute import TlamStudy, crossing, interpolate

#: Labels of the hand's 6 coordinates [x y z θx θy θz] (world frame).
HAND_AXES = ("x", "y", "z", "rx", "ry", "rz")


def tlam_sweep_columns() -> list[str]:
    """Header of ``tlam_sweep.csv``: one row per level."""
    cols = ["level", "k", "k_over_kmax", "activation_min", "activation_max",
            "activation_sum", "torque_change_Nm", "trace_K", "trace_R", "mean_stiffness_gain",
            "mean_damping_gain", "joint_trace_K_Nm_per_rad", "joint_trace_R_Nms_per_rad",
            "lever_k_Nm_per_rad", "lever_r_Nms_per_rad", "lever_m_kgm2",
            "lever_natural_frequency_hz", "lever_damping_ratio", "lever_k_gain",
            "lever_r_gain"]
    cols += [f"K_{a}{b}" for a in HAND_AXES for b in HAND_AXES]
    cols += [f"R_{a}{b}" for a in HAND_AXES for b in HAND_AXES]
    return cols


def tlam_sweep_csv_text(study: TlamStudy) -> str:
    """``tlam_sweep.csv``: per level k (k = 0 first) the activations' range, the torque
    change, tr K and tr R of the hand (mixed units: N/m and N m/rad on the diagonal) and their
    ratios to k = 0, the joint traces, the lever's k [N m/rad], r [N m s/rad], m [kg m²],
    natural frequency [Hz], damping ratio and ratios, and the full hand K and R row by row
    (K_xy = K[x, y]; blocks [N/m, N/rad; N m/m, N m/rad] and the same times s)."""
    s = study.sweep
    hand, lever, joint = s.impedance.hand, s.impedance.lever, s.impedance.joint
    what = (f"TLAM sweep (thesis 4.3.4, Fig. 45): preset {study.preset}, {study.side} arm, "
            f"t = {study.t:.6g} s, lever angle {math.degrees(study.lever_angle):.6g} deg; "
            f"a(k) = a_min + k V b, k_max = {s.k_max:.17g} (muscle "
            f"{study.muscle_names[s.saturating_muscle]} saturates); hand matrices at the grip "
            f"point, world frame [x y z rx ry rz]; SI units")
    rows = []
    for i in range(len(s.k)):
        row = [i, s.k[i], s.levels[i], s.activations[i].min(), s.activations[i].max(),
               s.activations[i].sum(), s.torque_change[i], np.trace(hand.stiffness[i]),
               np.trace(hand.damping[i]), s.mean_stiffness_gain[i], s.mean_damping_gain[i],
               np.trace(joint.stiffness[i]), np.trace(joint.damping[i]), lever.stiffness[i],
               lever.damping[i], lever.inertia[i], lever.natural_frequency[i] / (2 * math.pi),
               lever.damping_ratio[i], s.lever_stiffness_gain[i], s.lever_damping_gain[i]]
        row += list(hand.stiffness[i].ravel()) + list(hand.damping[i].ravel())
        rows.append([row[0]] + [number(x) for x in row[1:]])
    return rows_text(tlam_sweep_columns(), rows, (what, study.source))


def tlam_modes_csv_text(study: TlamStudy) -> str:
    """``tlam_modes.csv``: per muscle a_min, d = V b, a(k_max), the bound's multiplier, and
    the first :data:`SHOWN_MODES` null-space columns scaled to max 1 (Fig. 44)."""
    s = study.sweep
    modes = study.shown_modes()
    what = (f"TLAMs at t = {study.t:.6g} s (thesis Fig. 44): preset {study.preset}; mode_i = "
            f"null-space column i of A (7x25, rank {s.modes.rank}, "
            f"{s.modes.null_space.shape[1]} modes) scaled to max 1 (the SVD's basis, one of "
            "many); direction = V b, the smallest with V b >= 1")
    header = (["index", "muscle", "activation_min", "direction", "activation_at_kmax",
               "multiplier"] + [f"mode_{j + 1}" for j in range(modes.shape[1])])
    rows = [[m + 1, name, number(s.minimal_activation[m]), number(s.combination.direction[m]),
             number(s.activations[-1, m]), number(s.combination.multipliers[m])]
            + [number(x) for x in modes[m]] for m, name in enumerate(study.muscle_names)]
    return rows_text(header, rows, (what, study.source))


def write_tlam(study: TlamStudy, out: str | Path) -> list[Path]:
    """tlam_sweep.csv, tlam_modes.csv and tlam.png in ``out`` (written atomically)."""
    out = Path(out)
    paths = [out / "tlam_sweep.csv", out / "tlam_modes.csv", out / "tlam.png"]
    write_text_atomic(paths[0], tlam_sweep_csv_text(study))
    write_text_atomic(paths[1], tlam_modes_csv_text(study))
    write_bytes_atomic(paths[2], png(tlam_figure(study)))
    return paths


def tlam_figure(study: TlamStudy):
    """Figs. 44-45 side by side: three TLAMs scaled to max 1 (the SVD's basis) and d = V b;
    a_min and a(k_max) per muscle; the hand's tr K, tr R and the lever's k, r against k with
    the thesis' +30 % and x4; the lever's k, r and natural frequency."""
    s = study.sweep
    fig = figure(11.0, 10.5)
    grid = fig.add_gridspec(3, 2, height_ratios=(1.0, 1.0, 1.1))
    idx = np.arange(1, len(study.muscle_names) + 1)

    ax = fig.add_subplot(grid[0, :])
    modes = study.shown_modes()
    width = 0.8 / (modes.shape[1] + 1)
    for j in range(modes.shape[1]):
        ax.bar(idx + (j - modes.shape[1] / 2) * width, modes[:, j], width,
               label=f"null-space column {j + 1} (scaled to max 1)")
    d = study.direction
    ax.bar(idx + (modes.shape[1] / 2) * width, d / d.max(), width, color="k",
           label="d = V b (scaled to max 1): the sweep's direction")
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_xticks(idx)
    ax.set_xlim(0.3, idx[-1] + 0.7)
    ax.set_ylabel("component")
    ax.set_title(f"Torque-less activation modes at t = {study.t:g} s (as thesis Fig. 44; the "
                 "SVD's basis of the 18-dim null space is one of many)", fontsize=9)
    ax.legend(fontsize=7, ncol=2, loc="lower left")
    ax.grid(True, axis="y", alpha=0.3)

    ax = fig.add_subplot(grid[1, :])
    ax.bar(idx - 0.2, s.minimal_activation, 0.4, label="a_min (static optimisation)")
    ax.bar(idx + 0.2, s.activations[-1], 0.4, label=f"a(k_max), k_max = {s.k_max:.3f}")
    ax.set_xticks(idx)
    ax.set_xticklabels([f"{i}\n{n.replace('_', ' ')[:10]}" for i, n in
                        zip(idx, study.muscle_names)], fontsize=5.5, rotation=90)
    ax.set_xlim(0.3, idx[-1] + 0.7)
    ax.set_ylim(0.0, 1.05)
    ax.set_ylabel("activation")
    ax.set_title(f"activations: {study.muscle_names[s.saturating_muscle].replace('_', ' ')} "
                 f"saturates at k_max; joint torques unchanged to {s.torque_change.max():.0e} "
                 "N m", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, axis="y", alpha=0.3)

    ax = fig.add_subplot(grid[2, 0])
    ax.plot(s.k, s.mean_stiffness_gain, "o-", color="tab:red", label="hand tr K(k)/tr K(0)")
    ax.plot(s.k, s.mean_damping_gain, "o-", color="tab:blue", label="hand tr R(k)/tr R(0)")
    ax.plot(s.k, s.lever_stiffness_gain, "s--", color="tab:red", alpha=0.6, ms=4,
            label="lever k(k)/k(0)")
    ax.plot(s.k, s.lever_damping_gain, "s--", color="tab:blue", alpha=0.6, ms=4,
            label="lever r(k)/r(0)")
    ax.axhline(THESIS_TLAM_STIFFNESS_GAIN, color="tab:red", ls=":", lw=1.2,
               label="thesis: stiffness up to +30 %")
    ax.axhline(THESIS_TLAM_DAMPING_GAIN, color="tab:blue", ls=":", lw=1.2,
               label="thesis: damping up to x4")
    ax.set_xlabel("k (least activation increase of any muscle)")
    ax.set_ylabel("ratio to k = 0")
    ax.set_title("impedance growth along the sweep (as thesis Fig. 45)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)

    lever = s.impedance.lever
    ax = fig.add_subplot(grid[2, 1])
    ax.plot(s.k, lever.stiffness, "o-", color="tab:red", label="k_lever [N m/rad]")
    ax.plot(s.k, lever.damping, "o-", color="tab:blue", label="r_lever [N m s/rad]")
    ax.set_xlabel("k")
    ax.set_ylabel("lever stiffness, damping")
    twin = ax.twinx()
    twin.plot(s.k, np.asarray(lever.natural_frequency) / (2 * math.pi), "^-", color="0.3",
              ms=4, label="natural frequency [Hz]")
    twin.set_ylabel("natural frequency [Hz]")
    ax.set_title("the lever's second-order model along k", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    twin.legend(fontsize=7, loc="lower right")
    ax.grid(True, alpha=0.3)
    fig.suptitle(f"TLAM study (thesis 4.3.4): preset {study.preset}, {study.side} arm, t = "
                 f"{study.t:g} s, lever {math.degrees(study.lever_angle):.2f} deg; hand matrices "
                 "at the grip point, world frame", fontsize=10)
    fig.tight_layout()
    return fig


def format_tlam_table(study: TlamStudy) -> str:
    """The printed report: the instant, the modes, the sweep per level and the thesis'
    figures beside ours (see the module docstring)."""
    s = study.sweep
    hand, lever = s.impedance.hand, s.impedance.lever
    names = study.muscle_names
    d = s.combination.direction
    lines = [
        f"TLAM study (thesis 4.3.4, Figs. 44-45): preset {study.preset}, {study.side} arm, "
        f"t = {study.t:.4g} s, lever {math.degrees(study.lever_angle):.3f} deg; gravity only",
        f"A = dc/da: 7x25, rank {s.modes.rank}, sigma {s.modes.singular_values[0]:.3g} .. "
        f"{s.modes.singular_values[-1]:.3g} N m; {s.modes.null_space.shape[1]} torque-less "
        f"modes; b = argmin |b|^2/2 s.t. V b >= 1: |b| = "
        f"{np.linalg.norm(s.combination.coefficients):.3f}, d = V b in [{d.min():.3f}, "
        f"{d.max():.3f}] ({int(s.combination.at_margin.sum())} muscles at the margin; largest: "
        f"{names[int(np.argmax(d))]})",
        f"a_min in [{s.minimal_activation.min():.4f}, {s.minimal_activation.max():.4f}] "
        f"(largest: {names[int(np.argmax(s.minimal_activation))]}); k_max = {s.k_max:.4f} "
        f"({names[s.saturating_muscle]} reaches a = 1); joint torques unchanged to "
        f"{s.torque_change.max():.1e} N m; a(k) within [{s.activations.min():.4f}, "
        f"{s.activations.max():.6f}]",
        "",
        "   k     k/kmax  tr K      K gain  tr R     R gain  k_lever  r_lever   k_lev  r_lev  "
        "f_n    zeta",
        "                 [N/m..]         [N s/m..]         [N m/rad][N m s/rad] gain   gain  "
        "[Hz]",
    ]
    for i in range(len(s.k)):
        lines.append(
            f"  {s.k[i]:6.4f}  {s.levels[i]:4.2f}  {np.trace(hand.stiffness[i]):8.2f}  "
            f"{s.mean_stiffness_gain[i]:5.3f}  {np.trace(hand.damping[i]):7.3f}  "
            f"{s.mean_damping_gain[i]:6.2f}  {lever.stiffness[i]:7.3f}  {lever.damping[i]:7.4f}"
            f"  {s.lever_stiffness_gain[i]:6.3f} {s.lever_damping_gain[i]:6.2f}  "
            f"{lever.natural_frequency[i] / (2 * math.pi):5.2f}  {lever.damping_ratio[i]:5.3f}")
    lines += ["", *tlam_comparison_lines(study)]
    return "\n".join(lines)


def tlam_comparison_lines(study: TlamStudy) -> list[str]:
    """The thesis' TLAM figures beside ours (part of :func:`format_tlam_table`)."""
    s = study.sweep
    k = s.k
    ks = crossing(k, s.mean_stiffness_gain, THESIS_TLAM_STIFFNESS_GAIN)
    kr = crossing(k, s.mean_damping_gain, THESIS_TLAM_DAMPING_GAIN)
    ls = crossing(k, s.lever_stiffness_gain, THESIS_TLAM_STIFFNESS_GAIN)
    lr = crossing(k, s.lever_damping_gain, THESIS_TLAM_DAMPING_GAIN)

    def at(value_k: float) -> str:
        return "never" if not math.isfinite(value_k) else \
            f"k = {value_k:.4f} ({value_k / s.k_max:.2f} k_max)"

    return [
        "thesis (4.3.4) vs ours; the thesis gives both figures 'upon the activation of the "
        "TLAMs to the maximum values here considered' (its k range is not stated):",
        f"  mean stiffness: thesis up to +30 %  | ours tr K x{s.mean_stiffness_gain[-1]:.2f} "
        f"(+{100 * (s.mean_stiffness_gain[-1] - 1):.0f} %) at k_max; +30 % at {at(ks)}; lever "
        f"k x{s.lever_stiffness_gain[-1]:.2f} at k_max, +30 % at {at(ls)}",
        f"  mean damping:   thesis up to x4     | ours tr R x{s.mean_damping_gain[-1]:.2f} at "
        f"k_max; x4 at {at(kr)}; lever r x{s.lever_damping_gain[-1]:.2f} at k_max, x4 at "
        f"{at(lr)}",
        f"  the thesis' pair at one k: where our tr K is +30 % our tr R is "
        f"x{interpolate(k, s.mean_damping_gain, ks):.2f}; where our tr R is x4 our tr K is "
        f"+{100 * (interpolate(k, s.mean_stiffness_gain, kr) - 1):.0f} % (lever: r "
        f"x{interpolate(k, s.lever_damping_gain, ls):.2f} at k +30 %)",
    ]

