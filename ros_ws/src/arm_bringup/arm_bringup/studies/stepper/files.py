"""The stepper study's files and printed table (thesis 3.6.2, Fig. 35): ``stepper.csv`` (the
retained samples), ``stepper.png`` (activations over the normalised cycle, laid out like
Fig. 35) and the per-phase table. The numbers are :func:`arm_dynamics.stepper.run_study`'s."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from arm_dynamics.optimisation import STATUS_NAMES
from arm_dynamics.stepper import (
    BY_POSITION,
    PULL,
    PUSH,
    REPORTED_MUSCLES,
    SPLITS,
    PhaseCheck,
    StepperResult,
)
from arm_rostools.atomic import write_text_atomic

from ..results import figure, number, read_columns, read_columns_text, rows_text, write_png


def format_table(result: StepperResult) -> str:
    """The per-phase table: each bundle and its heads, mean activation in the pull and push
    phases, the phase the thesis expects, the one observed, where the bundle peaks, and
    whether the order holds; then the same verdicts with the cycle split by position."""
    head = (f"{'bundle / muscle':<26} {'pull':>7} {'push':>7} {'expected':>9} "
            f"{'observed':>9} {'peak at':>8} {'holds':>6}")
    lines = [head, "-" * len(head)]
    for c in result.checks:
        lines.append(_row(c, f"{100 * c.peak_fraction:>7.1f}%"))
        if len(c.bundle.muscles) > 1:
            for m in c.bundle.muscles:
                h = c.head_means[m]
                lines.append(f"  {m:<24} {h[PULL]:>7.4f} {h[PUSH]:>7.4f}")
    lines.append("expected order (thesis 3.6.2): pull = deltoid anterior + triceps, "
                 "push = biceps + deltoid posterior: " + _verdict(result.checks))
    lines.append(f"split by handlebar position instead ({SPLITS[BY_POSITION]}):")
    for c in result.checks_by(BY_POSITION):
        lines.append(_row(c, ""))
    lines.append("expected order, split by position: " + _verdict(result.checks_by(BY_POSITION)))
    return "\n".join(lines)


def _row(c: PhaseCheck, peak: str) -> str:
    return (f"{c.bundle.label:<26} {c.means[PULL]:>7.4f} {c.means[PUSH]:>7.4f} "
            f"{c.bundle.expected:>9} {c.observed:>9} {peak:>8} {'yes' if c.holds else 'no':>6}")


def _verdict(checks: tuple[PhaseCheck, ...]) -> str:
    held = sum(c.holds for c in checks)
    return (f"{'holds' if held == len(checks) else 'does not hold'} "
            f"({held} of {len(checks)} bundles)")


def describe(result: StepperResult) -> str:
    """The study's heading: subject, drive, what the numbers are."""
    d = result.drive
    x = result.grip[:, 0]
    retained = d.cycles - d.transient_cycles
    return (f"Stepper (thesis 3.6.2, Fig. 35, after Huang et al.): preset {result.preset}, "
            f"{result.side} arm, cockpit {result.cockpit}\n"
            f"handlebar +-{math.degrees(d.amplitude):g} deg at {d.frequency:g} Hz (grip x "
            f"{x.min():.3f} .. {x.max():.3f} m), {d.cycles} cycles at "
            f"{1.0 / d.dt:g} Hz, first {d.transient_cycles} discarded, {retained} averaged; "
            "gravity, no handle force\n"
            "mean activation per phase (pull: first half of the cycle, hand toward the body; "
            "push: second half); bundles = mean of their heads; peak at = % of the cycle from "
            "the front turning point")


def describe_health(result: StepperResult) -> str:
    """Reserves, QP status and IK residuals in one line."""
    statuses = ", ".join(f"{int(np.sum(result.status == code))} {name}"
                         for code, name in STATUS_NAMES.items()
                         if np.any(result.status == code))
    res = result.ik_residual.max(axis=0)
    return (f"reserves max |r| = {result.reserve_max.max():.3g} N m; QP: {statuses} "
            f"(of {result.status.size}); IK residuals max {res[0]:.1e} / {res[1]:.1e} / "
            f"{res[2]:.1e} (position / velocity / acceleration level)")


def csv_columns() -> list[str]:
    """Column names of ``stepper.csv``."""
    return (["time_s", "cycle", "cycle_fraction", "handlebar_angle_deg", "grip_x_m", "phase"]
            + [f"{m}_activation" for m in REPORTED_MUSCLES] + ["reserve_max_Nm"])


def csv_text(result: StepperResult) -> str:
    """CSV text of the retained samples: time [s], cycle index, position in the cycle (0..1),
    handlebar angle [deg], grip x [m], phase (pull/push), the reported muscles' activations,
    max |reserve| [N m]."""
    acts = [result.muscle(m) for m in REPORTED_MUSCLES]
    angle_deg = np.degrees(result.angle)
    phase = result.phase
    reserve = result.reserve_max
    rows = ([number(result.t[k]), str(int(result.cycle[k])), number(result.fraction[k]),
             number(angle_deg[k]), number(result.grip[k, 0]), str(phase[k])]
            + [number(a[k]) for a in acts] + [number(reserve[k])] for k in range(result.t.size))
    return rows_text(csv_columns(), rows)


def read_csv(path: str | Path) -> dict[str, NDArray]:
    """Read ``stepper.csv`` back (:func:`read_csv_text` of the file)."""
    return _typed(read_columns(path))


def read_csv_text(text: str) -> dict[str, NDArray]:
    """Parse :func:`csv_text`: column name -> values (``phase`` as strings, ``cycle`` as
    integers, the rest as floats)."""
    return _typed(read_columns_text(text))


def _typed(columns: dict[str, NDArray]) -> dict[str, NDArray]:
    columns["cycle"] = columns["cycle"].astype(np.int64)
    return columns


_HEAD_STYLES = ("-", "--")

_BUNDLE_COLOURS = {"deltoid_anterior": "tab:red", "deltoid_posterior": "tab:blue",
                   "biceps": "tab:green", "triceps": "tab:purple"}



def stepper_figure(result: StepperResult):
    """The figure of the stepper study, laid out like thesis Fig. 35: one panel per Huang
    bundle (its heads and their mean) over the normalised cycle, the pull half shaded, the
    phase the thesis expects in each title; the handlebar angle and grip x on top. Drawn on
    matplotlib's Agg canvas through the object-oriented API (no pyplot, no screen)."""
    fig = figure(9.0, 8.0, dpi=120)
    grid = fig.add_gridspec(3, 2, height_ratios=(0.8, 1.5, 1.5))
    x = 100.0 * result.cycle_grid
    top = fig.add_subplot(grid[0, :])
    top.plot(x, result.cycle_mean(math.degrees(1.0) * result.angle), color="0.2", lw=1.5,
             label="handlebar angle [deg]")
    top.set_ylabel("handlebar [deg]")
    twin = top.twinx()
    twin.plot(x, 1e3 * result.cycle_mean(result.grip[:, 0]), color="tab:orange", lw=1.2,
              ls="--", label="grip x [mm]")
    twin.set_ylabel("grip x [mm]", color="tab:orange")
    top.set_title("handlebar: pull (hand toward the body) then push (hand forward)",
                  fontsize=9)
    top.axvspan(0.0, 50.0, color="0.92", zorder=0)
    for mid in (25.0, 75.0):
        top.axvline(mid, color="0.5", ls=":", lw=1.0)
        top.text(mid, 0.03, " mid position", transform=top.get_xaxis_transform(),
                 fontsize=7, color="0.4", va="bottom")
    top.set_xlim(0.0, 100.0)
    top.grid(True, alpha=0.3)
    for centre, name in ((12.5, "pull"), (62.5, "push")):
        top.text(centre, 0.5, name, transform=top.get_xaxis_transform(), ha="center",
                 va="center", fontsize=9, color="0.35")
    top.legend(loc="upper left", fontsize=7)
    twin.legend(loc="upper right", fontsize=7)
    peak = max(float(result.cycle_mean(result.muscle(m)).max())
               for m in REPORTED_MUSCLES)
    ylim = max(0.02, 1.1 * peak)
    for k, check in enumerate(result.checks):
        b = check.bundle
        ax = fig.add_subplot(grid[1 + k // 2, k % 2])
        ax.axvspan(0.0, 50.0, color="0.92", zorder=0)
        colour = _BUNDLE_COLOURS.get(b.key, "k")
        if len(b.muscles) > 1:
            for m, style in zip(b.muscles, _HEAD_STYLES):
                ax.plot(x, result.cycle_mean(result.muscle(m)), color=colour, lw=1.0,
                        ls=style, alpha=0.7, label=m.replace("_", " "))
        ax.plot(x, result.cycle_mean(result.bundle_activation(b.key)), color=colour, lw=2.2,
                label=f"{b.label}" + (" (mean of heads)" if len(b.muscles) > 1 else ""))
        ax.set_xlim(0.0, 100.0)
        ax.set_ylim(0.0, ylim)
        ax.grid(True, alpha=0.3)
        verdict = "holds" if check.holds else "does not hold"
        ax.set_title(f"{b.label}: pull {check.means[PULL]:.3f}, push "
                     f"{check.means[PUSH]:.3f}\nthesis: {b.expected}; observed: "
                     f"{check.observed} ({verdict})", fontsize=9)
        ax.legend(fontsize=7, loc="best")
        if k // 2 == 1:
            ax.set_xlabel("% of the handlebar cycle (from the front turning point)")
        if k % 2 == 0:
            ax.set_ylabel("activation")
    d = result.drive
    fig.suptitle(f"Stepper (thesis 3.6.2, Fig. 35, after Huang et al.): preset {result.preset}, "
                 f"{result.side} arm\n+-{math.degrees(d.amplitude):g} deg at {d.frequency:g} Hz, "
                 f"mean of {d.cycles - d.transient_cycles} cycles; gravity, no handle force; "
                 "model activations only (Huang's EMG is not available as data)", fontsize=9)
    fig.tight_layout()
    return fig


def write_stepper_png(result: StepperResult, path: str | Path) -> Path:
    """Render :func:`stepper_figure` to PNG and write it atomically."""
    return write_png(stepper_figure(result), path)



def write_study(result: StepperResult, out: str | Path) -> list[Path]:
    """``stepper.csv`` and ``stepper.png`` in ``out`` (written atomically)."""
    out = Path(out)
    write_text_atomic(out / "stepper.csv", csv_text(result))
    return [out / "stepper.csv", write_stepper_png(result, out / "stepper.png")]
