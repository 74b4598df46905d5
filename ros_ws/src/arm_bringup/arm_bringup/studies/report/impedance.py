"""The run report's impedance figures: the lever's second-order model (thesis Fig. 43) under
the lever's position, the eigenvalues of the hand's 6x6 K and R, and the translational
stiffness ellipses.

Values at the frozen instants are drawn as markers, joined by lines only when the instants
are dense (:func:`.plots.instant_style`): each value holds at its instant, a line would
invent the values in between."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from arm_pipeline import topics as T

from ..results import FigureEntry, columns_text, figure, rendered
from .lever import percent
from .plots import instant_marks, instant_style, plotted, sig
from .run_data import RunData


def lever_at_instants(run: RunData) -> NDArray[np.float64]:
    """The lever angle above horizontal [rad] at each frozen instant (the lever sample of
    the instant's stamp; nan without a lever trace)."""
    imp = run.impedance
    assert imp is not None
    if run.lever is None or not len(run.lever.t):
        return np.full(len(imp.t), math.nan)
    return np.interp(imp.t, run.lever.t, run.lever.angle)


def lever_impedance_plot(run: RunData):
    """Thesis Fig. 43 under the lever: the lever position [% of travel] over the run with
    its value at each frozen instant, then the lever's k, r, natural frequency and damping
    ratio at the instants, every panel on the same time axis (a matplotlib Figure)."""
    imp = run.impedance
    assert imp is not None
    t = imp.t
    k, r = imp.lever_value("k_lever"), imp.lever_value("r_lever")
    wn, zeta = imp.lever_value("natural_frequency"), imp.lever_value("damping_ratio")
    style = instant_style(t)
    # one column: the same time is at the same place in every panel
    fig = figure(9.0, 10.0)
    lever_ax, *axes = fig.subplots(5, 1, sharex=True,
                                   gridspec_kw={"height_ratios": (1.3, 1, 1, 0.85, 0.85)})
    if run.lever is not None and len(run.lever.t):
        lever_ax.plot(*plotted(run.lever.t, percent(run.lever.angle)), color="0.45", lw=1.0,
                      label="lever position (every sample)")
        lever_ax.plot(t, percent(lever_at_instants(run)), marker="o", color="k", ms=5,
                      label="at the frozen instants", **style)
        lever_ax.legend(fontsize=7, loc="best")
    else:
        lever_ax.text(0.5, 0.5, f"no {T.COLLECTIVE} in the bag", ha="center",
                      transform=lever_ax.transAxes)
    lever_ax.set_ylabel("lever position\n[% of travel]", fontsize=9)
    for ax, values, label, colour in (
            (axes[0], k, "stiffness k\n[N m/rad]", "tab:blue"),
            (axes[1], r, "damping r\n[N m s/rad]", "tab:red"),
            (axes[2], wn / (2 * math.pi), "natural\nfrequency f_n [Hz]", "tab:green"),
            (axes[3], zeta, "damping\nratio ζ [-]", "tab:purple")):
        ax.plot(t, values, marker="o", color=colour, ms=5, lw=1.2, **style)
        ax.set_ylabel(label, fontsize=9)
        finite = values[np.isfinite(values)]
        if finite.size:
            ax.axhline(finite.mean(), color=colour, lw=0.8, ls="--", alpha=0.6)
        ax.yaxis.get_major_formatter().set_useOffset(False)
    for ax in (lever_ax, *axes):
        instant_marks(ax, run)
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=8)
    axes[-1].set_xlabel("sample time = frozen instant t [s]", fontsize=9)
    fig.suptitle("The lever's position and its intrinsic impedance at each frozen instant "
                 "(as thesis Fig. 43); dashed: mean", fontsize=10)
    fig.subplots_adjust(left=0.11, right=0.985, bottom=0.055, top=0.955, hspace=0.1)
    return fig


def lever_impedance_figure(run: RunData) -> FigureEntry:
    """Thesis Fig. 43: the lever's k, r, natural frequency and damping ratio at the
    instants, under the lever's position on the same time axis."""
    imp = run.impedance
    assert imp is not None
    t = imp.t
    k, r, m = (imp.lever_value(n) for n in ("k_lever", "r_lever", "m_lever"))
    wn, zeta = imp.lever_value("natural_frequency"), imp.lever_value("damping_ratio")
    png, size = rendered(lever_impedance_plot(run))
    angle = lever_at_instants(run)
    text = columns_text(["t [s]", "k_lever [N m/rad]", "r_lever [N m s/rad]", "m_lever [kg m^2]",
                         "natural_frequency [rad/s]", "natural_frequency [Hz]",
                         "damping_ratio [-]", "lever angle [rad]", "lever position [% of travel]"],
                        [t, k, r, m, wn, wn / (2 * math.pi), zeta, angle, percent(angle)])
    joined = "joined by lines (instants this dense sample the lever's motion)" \
        if instant_style(t)["ls"] != "None" else "markers only (nothing is known between them)"
    return FigureEntry(
        "lever_impedance", "Lever impedance",
        f"Top: the lever position in percent of its travel about the 50 % reference "
        f"({T.COLLECTIVE}, every sample; black: its value at each frozen instant; orange: the "
        "instants, marked in every panel). Below, on the same time axis, the lever's "
        f"second-order model at each frozen instant ({T.IMPEDANCE_LEVER}), {joined}: "
        "stiffness k [N m/rad] and damping r [N m s/rad] about the lever pivot, natural "
        "frequency f_n = sqrt(k/m)/(2π) [Hz] and damping ratio ζ = r/(2 sqrt(k m)) with m "
        "the arm's effective inertia at the lever [kg m²] (in the CSV, with the lever angle "
        "and position at each instant). Dashed: the mean.", png, size,
        {"lever_impedance": text})


def _eigenvalues(mats: NDArray[np.float64]) -> NDArray[np.float64]:
    """Ascending eigenvalues of the symmetric parts (k, 6) (NaN rows for NaN matrices)."""
    out = np.full(mats.shape[:2], math.nan)
    ok = np.all(np.isfinite(mats), axis=(1, 2))
    if ok.any():
        m = mats[ok]
        out[ok] = np.linalg.eigvalsh(0.5 * (m + np.swapaxes(m, 1, 2)))
    return out


def _matrix_columns(prefix: str, mats: NDArray[np.float64] | None, unit_rows: Sequence[str]
                    ) -> tuple[list[str], list[NDArray[np.float64]]]:
    axes = ("x", "y", "z", "rx", "ry", "rz")
    if mats is None:
        return [], []
    header, cols = [], []
    for i in range(6):
        for j in range(6):
            header.append(f"{prefix}[{axes[i]},{axes[j]}] [{unit_rows[i][j]}]")
            cols.append(mats[:, i, j])
    return header, cols


#: Units of K (rows wrench, columns displacement) and R (columns twist rate) entries.
K_UNITS = [["N/m"] * 3 + ["N/rad"] * 3] * 3 + [["N m/m"] * 3 + ["N m/rad"] * 3] * 3
R_UNITS = [["N s/m"] * 3 + ["N s/rad"] * 3] * 3 + [["N m s/m"] * 3 + ["N m s/rad"] * 3] * 3


#: Markers of the eigenvalues λ1..λ6 (told apart without their colour).
EIGEN_MARKERS = ("o", "s", "^", "v", "D", "P")


def eigenvalues_figure(run: RunData) -> FigureEntry:
    """The eigenvalues of the hand's 6x6 K and R (symmetric parts) at each instant."""
    imp = run.impedance
    assert imp is not None
    fig = figure(9.0, 4.6)
    axes = fig.subplots(1, 2, sharex=True)
    style = instant_style(imp.t)
    header, cols = ["t [s]"], [imp.t]
    for ax, mats, name, unit in ((axes[0], imp.stiffness, "K", "SI: N/m, N/rad, N m/rad"),
                                 (axes[1], imp.damping, "R", "SI: N s/m, N m s/rad")):
        if mats is None:
            ax.text(0.5, 0.5, f"no {name} in the bag", ha="center", transform=ax.transAxes)
            continue
        ev = _eigenvalues(mats)
        for j in range(6)[::-1]:
            ax.plot(imp.t, ev[:, j], marker=EIGEN_MARKERS[j], ms=4, lw=1.0, label=f"λ{j + 1}",
                    **style)
        finite = ev[np.isfinite(ev)]
        if finite.size and finite.min() > 0:
            ax.set_yscale("log")
        else:
            ax.set_yscale("symlog", linthresh=1e-3)
        ax.set_title(f"eigenvalues of {name} ({unit})", fontsize=9)
        ax.set_xlabel("frozen instant t [s]")
        ax.grid(True, alpha=0.3)
        header += [f"{name} eigenvalue {j + 1} [SI]" for j in range(6)]
        cols += list(ev.T)
    axes[0].set_ylabel("eigenvalue (ascending λ1 .. λ6)")
    fig.suptitle("The hand's 6x6 stiffness K and damping R at the grip point, cockpit frame",
                 fontsize=10)
    handles, labels = max((a.get_legend_handles_labels() for a in axes), key=lambda h: len(h[0]))
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=6, fontsize=8)
    fig.subplots_adjust(left=0.09, right=0.985, bottom=0.2, top=0.87, wspace=0.22)
    png, size = rendered(fig)
    kh, kc = _matrix_columns("K", imp.stiffness, K_UNITS)
    rh, rc = _matrix_columns("R", imp.damping, R_UNITS)
    matrices = columns_text(["t [s]", *kh, *rh], [imp.t, *kc, *rc])
    return FigureEntry(
        "impedance_eigenvalues", "6x6 impedance: eigenvalues",
        f"Ascending eigenvalues λ1..λ6 of the symmetric parts of the hand's 6x6 stiffness K "
        f"({T.IMPEDANCE_STIFFNESS}) and damping R ({T.IMPEDANCE_DAMPING}) at the grip point in "
        "the cockpit frame, at each frozen instant (markers; logarithmic axis, symmetric-log "
        "when one "
        "is not positive). The matrices mix units (translations m, rotations rad), so the "
        "eigenvalues are in SI of mixed units, as thesis eqs. 4.20-4.21 print them. "
        "impedance_matrices.csv: the 36 entries of K and of R at each instant, row = wrench "
        "component [Fx Fy Fz Mx My Mz], column = displacement [x y z rx ry rz].", png, size,
        {"impedance_eigenvalues": columns_text(header, cols), "impedance_matrices": matrices})


#: The three projections of the ellipsoid: (axis indices, labels).
PLANES = (((0, 2), ("x (forward)", "z (up)")), ((0, 1), ("x (forward)", "y (left)")),
          ((1, 2), ("y (left)", "z (up)")))
#: What each projection is called.
PLANE_NAMES = ("x-z (sagittal)", "x-y (horizontal)", "y-z (frontal)")
#: At most this many instants are drawn in the ellipse figure (evenly chosen; CSV: all): at
#: 11 in, 12 side by side are each still about 0.8 in wide.
MAX_ELLIPSES = 12
#: Gap between neighbouring ellipses, as a fraction of the widest one's half-width.
GAP = 0.35


def _projected_ellipse(ktt: NDArray[np.float64], plane: tuple[int, int]
                       ) -> NDArray[np.float64]:
    """Outline (2, 100) of the projection onto ``plane`` of the ellipsoid {K_tt d : |d| = 1}
    [N/m]: the ellipse with shape matrix P K Kᵀ Pᵀ (P selects the two axes)."""
    p = ktt[list(plane), :]
    shape = p @ p.T
    w, v = np.linalg.eigh(shape)
    s = np.linspace(0.0, 2 * math.pi, 100)
    return v @ (np.sqrt(np.clip(w, 0.0, None))[:, None] * np.vstack([np.cos(s), np.sin(s)]))


def _nice(x: float) -> float:
    """The largest of 1, 2, 5 x 10^k not above ``x`` > 0 (a scale bar's length)."""
    e = 10.0 ** math.floor(math.log10(x))
    return max(m * e for m in (1.0, 2.0, 5.0) if m * e <= x)


def _stiffness_eigen(imp, ok: NDArray[np.int64]
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Eigenvalues (k, 3) ascending of sym(K_tt) [N/m] and the stiffest direction (k, 3),
    z component made non-negative (NaN rows where K is not finite)."""
    ktt = imp.stiffness[:, :3, :3]
    sym = 0.5 * (ktt + np.swapaxes(ktt, 1, 2))
    ev = np.full((len(imp.t), 3), math.nan)
    vec = np.full((len(imp.t), 3), math.nan)
    if ok.size:
        w, v = np.linalg.eigh(sym[ok])
        ev[ok] = w
        vec[ok] = v[:, :, 2] * np.sign(v[:, 2:3, 2] + (v[:, 2:3, 2] == 0))
    return ev, vec


def _shown(imp) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """(every instant with a finite K, the ones drawn: at most :data:`MAX_ELLIPSES`,
    evenly chosen)."""
    ok = np.flatnonzero(np.all(np.isfinite(imp.stiffness), axis=(1, 2)))
    shown = ok if ok.size <= MAX_ELLIPSES else \
        ok[np.unique(np.linspace(0, ok.size - 1, MAX_ELLIPSES).round().astype(int))]
    return ok, shown


def ellipses_plot(run: RunData):
    """The translational stiffness ellipses, one row per cockpit plane, the instants side by
    side at one scale (the scale bar at each row's left), each labelled with its time, and a
    legend per instant with the eigenvalues of sym(K_tt); (Figure, the scale bar [N/m],
    the instants drawn), or None without a finite K."""
    imp = run.impedance
    assert imp is not None
    if imp.stiffness is None:
        return None
    ok, shown = _shown(imp)
    if not shown.size:
        return None
    from matplotlib import colormaps
    from matplotlib.patches import Patch

    outlines = [[_projected_ellipse(imp.stiffness[i, :3, :3], plane) for i in shown]
                for plane, _ in PLANES]
    half_w = max(float(np.abs(xy[0]).max()) for row in outlines for xy in row) or 1.0
    half_h = max(float(np.abs(xy[1]).max()) for row in outlines for xy in row) or 1.0
    pitch = (2.0 + GAP) * half_w
    slots = len(shown) + 1  # the first: the scale bar and the axes' directions
    bar = _nice(0.9 * min(pitch, 2.0 * half_h))
    width, left, right = 11.0, 0.01, 0.99
    # each row as tall as one scale for x and y makes it, within limits
    row_h = min(2.2, max(0.9, width * (right - left) * 2.6 * half_h / (slots * pitch)))
    legend_h = 0.3 + 0.2 * math.ceil(len(shown) / 3)
    title_h = 0.3
    height = 0.45 + 3 * (row_h + title_h) + legend_h
    fig = figure(width, height)
    ev, _ = _stiffness_eigen(imp, ok)
    colours = colormaps["viridis"](np.linspace(0.0, 0.9, len(shown)))
    for row, ((_, labels), name) in enumerate(zip(PLANES, PLANE_NAMES)):
        bottom = (legend_h + (2 - row) * (row_h + title_h)) / height
        ax = fig.add_axes((left, bottom, right - left, row_h / height))
        for slot, (i, xy) in enumerate(zip(shown, outlines[row]), start=1):
            cx = slot * pitch
            ax.fill(xy[0] + cx, xy[1], color=colours[slot - 1], alpha=0.35, lw=0)
            ax.plot(xy[0] + cx, xy[1], color=colours[slot - 1], lw=1.3)
            ax.text(cx, -1.08 * half_h, f"{sig(imp.t[i])} s", ha="center", va="top",
                    fontsize=7)
        ax.plot([-bar / 2, bar / 2], [-0.55 * half_h] * 2, color="k", lw=2.5,
                solid_capstyle="butt")
        ax.text(0.0, -0.62 * half_h, f"{sig(bar)} N/m", ha="center", va="top", fontsize=7)
        for (dx, dy), axis_name in (((1.0, 0.0), labels[0]), ((0.0, 1.0), labels[1])):
            ax.annotate("", xy=(0.35 * pitch * dx - 0.15 * pitch, 0.1 * half_h + 0.7 * half_h
                                * dy), xytext=(-0.15 * pitch, 0.1 * half_h),
                        arrowprops={"arrowstyle": "->", "lw": 0.9})
            ax.text(0.35 * pitch * dx - 0.15 * pitch + 0.02 * pitch * (dx == 0),
                    0.1 * half_h + 0.75 * half_h * dy, axis_name.split()[0], fontsize=7,
                    ha="left", va="bottom" if dy else "center")
        ax.set_xlim(-0.5 * pitch, (slots - 0.5) * pitch)
        ax.set_ylim(-1.3 * half_h, 1.1 * half_h)
        ax.set_aspect("equal", adjustable="box", anchor="W")
        ax.axis("off")
        ax.set_title(f"projection on {name}: {labels[0]} to the right, {labels[1]} up",
                     fontsize=9, loc="left")
    handles = [Patch(facecolor=colours[k], edgecolor=colours[k], alpha=0.6,
                     label=f"t = {sig(imp.t[i])} s: {sig(ev[i, 0])}, {sig(ev[i, 1])}, "
                           f"{sig(ev[i, 2])} N/m") for k, i in enumerate(shown)]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=7, frameon=False,
               title="each instant: the eigenvalues of sym(K_tt), ascending", title_fontsize=8)
    fig.suptitle("Translational stiffness at the grip: the ellipse {K_tt d : |d| = 1 m} "
                 f"projected on each cockpit plane, every instant at one scale "
                 f"(bar: {sig(bar)} N/m)", fontsize=10)
    return fig, bar, shown


def ellipses_figure(run: RunData) -> FigureEntry | None:
    """The translational stiffness ellipse of each instant, projected on x-z, x-y and y-z
    (:func:`ellipses_plot`); None without a finite K."""
    imp = run.impedance
    assert imp is not None
    drawn = ellipses_plot(run)
    if drawn is None:
        return None
    fig, bar, shown = drawn
    png, size = rendered(fig)
    ok, _ = _shown(imp)
    ktt = imp.stiffness[:, :3, :3]
    ev, vec = _stiffness_eigen(imp, ok)
    names = ("x", "y", "z")
    header = ["t [s]", *[f"K[{a},{b}] [N/m]" for a in names for b in names],
              *[f"eigenvalue {j + 1} of sym(K_tt) [N/m]" for j in range(3)],
              *[f"stiffest direction {a} [-]" for a in names]]
    cols = [imp.t, *[ktt[:, i, j] for i in range(3) for j in range(3)], *ev.T, *vec.T]
    note = "" if len(shown) == len(ok) else \
        f" {len(shown)} of the {len(ok)} instants are drawn (evenly spaced); the CSV has all."
    return FigureEntry(
        "stiffness_ellipses", "Stiffness ellipses",
        "The translational block K_tt (3x3, N/m) of the hand's stiffness at each frozen "
        "instant: the ellipse of restoring forces {K_tt d : |d| = 1 m} projected on the "
        "cockpit's x-z (sagittal), x-y and y-z planes, one row per plane, the instants side "
        "by side (labelled with their time) and all at one scale, so their sizes compare: "
        f"the bar at each row's left is {sig(bar)} N/m. The longer an axis, the stiffer the "
        "hand in that direction. The ellipses are thin because the hand is much stiffer "
        "along one direction than across it: the legend gives each instant's three "
        f"principal stiffnesses [N/m].{note} CSV: K_tt, the eigenvalues of its symmetric "
        "part [N/m] and the stiffest direction (unit vector, z component made "
        "non-negative).", png, size, {"stiffness_ellipses": columns_text(header, cols)})
