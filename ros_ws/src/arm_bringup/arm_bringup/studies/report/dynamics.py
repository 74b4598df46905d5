"""The run report's inverse-dynamics figures: joint torques (thesis Fig. 40), the most
active shoulder and forearm muscles (Figs. 41-42) and every muscle's mean activation."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from arm_pipeline import topics as T

from ..results import FigureEntry, columns_text, figure, rendered
from .csv_text import columns_csv
from .plots import instant_marks, plotted, readable, series_grid, sig
from .run_data import RunData

#: Muscles shown per group in the activation figures (thesis Figs. 41-42: the most active).
TOP_MUSCLES = 5


def muscle_table(names: Sequence[str]) -> tuple[list[str], list[str]]:
    """(thesis label, group "shoulder"/"forearm") of each muscle name: the model's table
    (origin on the trunk = shoulder, thesis Fig. 41; else elbow and forearm, Fig. 42); a name
    the table does not know keeps its name and is grouped with the forearm."""
    from arm_model.data import load_muscles

    table = load_muscles()
    by_name = {n: (i, lab, o) for i, (n, lab, o) in enumerate(zip(table.names, table.labels,
                                                                   table.origin))}
    labels, groups = [], []
    for n in names:
        i, lab, origin = by_name.get(n, (None, readable(n), ""))
        labels.append(f"{i + 1}. {lab}" if i is not None else lab)
        groups.append("shoulder" if origin == "trunk" else "forearm")
    return labels, groups


def joint_torques_figure(run: RunData) -> FigureEntry:
    """Thesis Fig. 40: joint torques c [N m], with the reserve torques where non-zero."""
    tq = run.torques
    assert tq is not None
    rs = run.reserves
    extra = None
    if rs is not None and rs.names == tq.names and len(rs.t) == len(tq.t) \
            and np.array_equal(rs.t, tq.t):
        extra = rs.values
    fig = series_grid(tq.t, tq.names, tq.values, "torque [N m]",
                       "Joint torques c = M q'' + h + g (as thesis Fig. 40)", run, "tab:purple",
                       extra, "reserve torque")
    png, size = rendered(fig)
    cols, header = [tq.t, *tq.values.T], ["t [s]", *[f"{n} torque [N m]" for n in tq.names]]
    if extra is not None:
        cols += list(extra.T)
        header += [f"{n} reserve [N m]" for n in tq.names]
    text = columns_csv(header, cols)
    reserve_note = ("Dashed red: the reserve actuators' torque, the part the muscles cannot "
                    "produce, drawn where it exceeds 1e-3 N m." if extra is not None else
                    "The bag has no reserve torques aligned with these samples.")
    return FigureEntry(
        "joint_torques", "Joint torques",
        f"Joint torques of the inverse dynamics ({T.JOINT_TORQUES}) [N m], the torque the "
        "muscles (and reserves) produce, positive in the joint's positive direction; gravity "
        f"only as external load. {reserve_note} CSV: every sample.", png, size,
        {"joint_torques": text})


def ranked(run: RunData) -> tuple[NDArray[np.float64], list[str], list[str]]:
    """Each muscle's mean activation over the run (m,), its thesis label and its group."""
    act = run.activations
    assert act is not None
    labels, groups = muscle_table(act.names)
    return act.activation.mean(axis=0), labels, groups


def activation_figure(run: RunData, group: str) -> FigureEntry | None:
    """Thesis Figs. 41 (shoulder) / 42 (forearm): the :data:`TOP_MUSCLES` most active
    muscles of ``group`` by mean activation; None when the group has no muscle."""
    act = run.activations
    assert act is not None
    mean, labels, groups = ranked(run)
    members = [i for i, g in enumerate(groups) if g == group]
    if not members:
        return None
    top = sorted(members, key=lambda i: -mean[i])[:TOP_MUSCLES]
    fig = figure(9.5, 4.6)
    ax = fig.add_subplot(1, 1, 1)
    for i in top:
        ax.plot(*plotted(act.t, act.activation[:, i]), lw=1.2,
                label=f"{labels[i]} (mean {sig(mean[i])})")
    instant_marks(ax, run)
    ax.set_xlabel("sample time t [s]")
    ax.set_ylabel("activation a [-]")
    thesis = "Fig. 41" if group == "shoulder" else "Fig. 42"
    where = "shoulder (origin on the trunk)" if group == "shoulder" else \
        "elbow and forearm (origin on the humerus or ulna)"
    short = "shoulder" if group == "shoulder" else "elbow and forearm"
    ax.set_title(f"Most active {short} muscles (as thesis {thesis})", fontsize=10)
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    fig.subplots_adjust(left=0.07, right=0.655, bottom=0.11, top=0.92)
    fig.legend(*ax.get_legend_handles_labels(), fontsize=8, loc="upper left",
               bbox_to_anchor=(0.665, 0.92), frameon=False)
    png, size = rendered(fig)
    names = [act.names[i] for i in top]
    text = columns_csv(["t [s]", *[f"{n} activation [-]" for n in names],
                        *[f"{n} force [N]" for n in names]],
                       [act.t, *act.activation[:, top].T, *act.force[:, top].T])
    return FigureEntry(
        f"activations_{group}", f"Activations: {group}",
        f"Activation a in [0, 1] of the {len(top)} most active muscles (by mean activation "
        f"over the run) of the {where}, from the static optimisation ({T.MUSCLE_ACTIVATIONS}); "
        "numbers as in thesis Tables 5-6. CSV: every sample, activation and force [N] of the "
        "muscles shown.", png, size, {f"activations_{group}": text})


def muscles_mean_figure(run: RunData) -> FigureEntry:
    """Mean and peak activation of every muscle (bars), in the thesis order."""
    act = run.activations
    assert act is not None
    mean, labels, groups = ranked(run)
    peak = act.activation.max(axis=0)
    idx = np.arange(1, len(mean) + 1)
    fig = figure(10.0, 4.8)
    ax = fig.add_subplot(1, 1, 1)
    colours = ["tab:blue" if g == "shoulder" else "tab:orange" for g in groups]
    ax.bar(idx, mean, color=colours, width=0.7)
    ax.plot(idx, peak, "_", color="k", ms=12, mew=1.5, label="peak over the run")
    ax.set_xticks(idx)
    ax.set_xticklabels([f"{i} {readable(n)}" for i, n in zip(idx, act.names)], rotation=60,
                       ha="right", fontsize=7)
    ax.set_ylabel("activation a [-]")
    from matplotlib.patches import Patch
    ax.legend(handles=[Patch(color="tab:blue", label="mean, shoulder muscles"),
                       Patch(color="tab:orange", label="mean, elbow and forearm muscles"),
                       *ax.get_legend_handles_labels()[0]], fontsize=8, loc="upper right")
    ax.set_title("Mean activation of each muscle over the run (thesis order, Tables 5-6)",
                 fontsize=10)
    ax.grid(True, axis="y", alpha=0.3)
    fig.subplots_adjust(left=0.07, right=0.99, bottom=0.38, top=0.93)
    png, size = rendered(fig)
    text = columns_text(["number", "muscle", "label", "group", "mean activation [-]",
                     "peak activation [-]", "mean force [N]", "peak force [N]"],
                    [[int(i) for i in idx], list(act.names), labels, groups, mean, peak,
                     act.force.mean(axis=0), act.force.max(axis=0)])
    return FigureEntry(
        "muscles_mean", "All muscles",
        "Mean activation over every sample of each of the 25 muscles (bars; blue: shoulder, "
        "orange: elbow and forearm) and its peak (black tick), dimensionless. CSV: mean and "
        "peak activation and force [N] per muscle.", png, size, {"muscles_mean": text})

