"""The run report's impedance figures: the lever's second-order model (thesis Fig. 43), the
eigenvalues of the hand's 6x6 K and R, and the translational stiffness ellipses."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from arm_pipeline import topics as T

from ..results import FigureEntry, columns_text, figure, rendered
from .run_data import RunData


def lever_impedance_figure(run: RunData) -> FigureEntry:
    """Thesis Fig. 43: the lever's k, r, natural frequency and damping ratio at the
    instants."""
    imp = run.impedance
    assert imp is not None
    t = imp.t
    k, r, m = (imp.lever_value(n) for n in ("k_lever", "r_lever", "m_lever"))
    wn, zeta = imp.lever_value("natural_frequency"), imp.lever_value("damping_ratio")
    fig = figure(9.0, 6.0)
    axes = fig.subplots(2, 2, sharex=True).ravel()
    for ax, values, label, colour in (
            (axes[0], k, "stiffness k [N m/rad]", "tab:blue"),
            (axes[1], r, "damping r [N m s/rad]", "tab:red"),
            (axes[2], wn / (2 * math.pi), "natural frequency f_n [Hz]", "tab:green"),
            (axes[3], zeta, "damping ratio ζ [-]", "tab:purple")):
        ax.plot(t, values, "o-", color=colour, ms=4, lw=1.2)
        ax.set_ylabel(label, fontsize=9)
        ax.grid(True, alpha=0.3)
        finite = values[np.isfinite(values)]
        if finite.size:
            ax.axhline(finite.mean(), color=colour, lw=0.8, ls="--", alpha=0.6)
        ax.yaxis.get_major_formatter().set_useOffset(False)
    for ax in axes[2:]:
        ax.set_xlabel("frozen instant t [s]")
    fig.suptitle("Intrinsic impedance at the lever (as thesis Fig. 43); dashed: mean",
                 fontsize=10)
    fig.tight_layout()
    png, size = rendered(fig)
    text = columns_text(["t [s]", "k_lever [N m/rad]", "r_lever [N m s/rad]", "m_lever [kg m^2]",
                     "natural_frequency [rad/s]", "natural_frequency [Hz]",
                     "damping_ratio [-]"], [t, k, r, m, wn, wn / (2 * math.pi), zeta])
    return FigureEntry(
        "lever_impedance", "Lever impedance",
        f"The lever's second-order model at each frozen instant ({T.IMPEDANCE_LEVER}): "
        "stiffness k [N m/rad] and damping r [N m s/rad] about the lever pivot, natural "
        "frequency f_n = sqrt(k/m)/(2π) [Hz] and damping ratio ζ = r/(2 sqrt(k m)) with m "
        "the arm's effective inertia at the lever [kg m²] (in the CSV). Dashed: the mean.",
        png, size, {"lever_impedance": text})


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


def eigenvalues_figure(run: RunData) -> FigureEntry:
    """The eigenvalues of the hand's 6x6 K and R (symmetric parts) at each instant."""
    imp = run.impedance
    assert imp is not None
    fig = figure(9.0, 4.6, layout="constrained")
    axes = fig.subplots(1, 2, sharex=True)
    header, cols = ["t [s]"], [imp.t]
    for ax, mats, name, unit in ((axes[0], imp.stiffness, "K", "SI: N/m, N/rad, N m/rad"),
                                 (axes[1], imp.damping, "R", "SI: N s/m, N m s/rad")):
        if mats is None:
            ax.text(0.5, 0.5, f"no {name} in the bag", ha="center", transform=ax.transAxes)
            continue
        ev = _eigenvalues(mats)
        for j in range(6)[::-1]:
            ax.plot(imp.t, ev[:, j], "o-", ms=3, lw=1.0, label=f"λ{j + 1}")
        finite = ev[np.isfinite(ev)]
        if finite.size and finite.min() > 0:
            ax.set_yscale("log")
        else:
            ax.set_yscale("symlog", linthresh=1e-3)
        ax.set_title(f"eigenvalues of {name} ({unit})", fontsize=9)
        ax.set_xlabel("frozen instant t [s]")
        ax.grid(True, which="both", alpha=0.3)
        header += [f"{name} eigenvalue {j + 1} [SI]" for j in range(6)]
        cols += list(ev.T)
    axes[0].set_ylabel("eigenvalue (ascending λ1 .. λ6)")
    fig.suptitle("The hand's 6x6 stiffness K and damping R at the grip point, cockpit frame",
                 fontsize=10)
    handles, labels = max((a.get_legend_handles_labels() for a in axes), key=lambda h: len(h[0]))
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=6, fontsize=8)
    png, size = rendered(fig)
    kh, kc = _matrix_columns("K", imp.stiffness, K_UNITS)
    rh, rc = _matrix_columns("R", imp.damping, R_UNITS)
    matrices = columns_text(["t [s]", *kh, *rh], [imp.t, *kc, *rc])
    return FigureEntry(
        "impedance_eigenvalues", "6x6 impedance: eigenvalues",
        f"Ascending eigenvalues λ1..λ6 of the symmetric parts of the hand's 6x6 stiffness K "
        f"({T.IMPEDANCE_STIFFNESS}) and damping R ({T.IMPEDANCE_DAMPING}) at the grip point in "
        "the cockpit frame, at each frozen instant (logarithmic axis; symmetric-log when one "
        "is not positive). The matrices mix units (translations m, rotations rad), so the "
        "eigenvalues are in SI of mixed units, as thesis eqs. 4.20-4.21 print them. "
        "impedance_matrices.csv: the 36 entries of K and of R at each instant, row = wrench "
        "component [Fx Fy Fz Mx My Mz], column = displacement [x y z rx ry rz].", png, size,
        {"impedance_eigenvalues": columns_text(header, cols), "impedance_matrices": matrices})


#: The three projections of the ellipsoid: (axis indices, labels).
PLANES = (((0, 2), ("x (forward)", "z (up)")), ((0, 1), ("x (forward)", "y (left)")),
          ((1, 2), ("y (left)", "z (up)")))
#: At most this many instants are drawn in the ellipse figure (evenly chosen; CSV: all).
MAX_ELLIPSES = 24


def _projected_ellipse(ktt: NDArray[np.float64], plane: tuple[int, int]
                       ) -> NDArray[np.float64]:
    """Outline (2, 100) of the projection onto ``plane`` of the ellipsoid {K_tt d : |d| = 1}
    [N/m]: the ellipse with shape matrix P K Kᵀ Pᵀ (P selects the two axes)."""
    p = ktt[list(plane), :]
    shape = p @ p.T
    w, v = np.linalg.eigh(shape)
    s = np.linspace(0.0, 2 * math.pi, 100)
    return v @ (np.sqrt(np.clip(w, 0.0, None))[:, None] * np.vstack([np.cos(s), np.sin(s)]))


def ellipses_figure(run: RunData) -> FigureEntry | None:
    """The translational stiffness ellipsoid at each instant, projected in x-z, x-y, y-z."""
    imp = run.impedance
    assert imp is not None
    if imp.stiffness is None:
        return None
    ok = np.flatnonzero(np.all(np.isfinite(imp.stiffness), axis=(1, 2)))
    if not ok.size:
        return None
    shown = ok if ok.size <= MAX_ELLIPSES else \
        ok[np.unique(np.linspace(0, ok.size - 1, MAX_ELLIPSES).round().astype(int))]
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    lo, hi = float(imp.t[ok].min()), float(imp.t[ok].max())
    norm = Normalize(lo, hi if hi > lo else lo + 1.0)
    cmap = colormaps["viridis"]
    fig = figure(11.0, 4.0, layout="constrained")
    axes = fig.subplots(1, 3)
    reach = 0.0
    for ax, (plane, labels) in zip(axes, PLANES):
        for i in shown:
            xy = _projected_ellipse(imp.stiffness[i, :3, :3], plane)
            ax.plot(xy[0], xy[1], color=cmap(norm(imp.t[i])), lw=1.0)
            reach = max(reach, float(np.abs(xy).max()))
        ax.set_xlabel(f"force along {labels[0]} [N/m]", fontsize=8)
        ax.set_ylabel(f"force along {labels[1]} [N/m]", fontsize=8)
        ax.set_title(f"projection on {labels[0][0]}-{labels[1][0]}", fontsize=9)
        ax.set_aspect("equal", adjustable="box")
        ax.axhline(0.0, color="0.8", lw=0.6)
        ax.axvline(0.0, color="0.8", lw=0.6)
        ax.tick_params(labelsize=8)
        ax.grid(True, alpha=0.3)
    lim = 1.08 * reach if reach > 0 else 1.0
    for ax in axes:
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=list(axes), shrink=0.85,
                       pad=0.02)
    bar.set_label("frozen instant t [s]", fontsize=8)
    fig.suptitle("Translational stiffness at the grip: the ellipsoid {K_tt d : |d| = 1 m} "
                 "projected on the cockpit planes", fontsize=10)
    png, size = rendered(fig)
    ktt = imp.stiffness[:, :3, :3]
    sym = 0.5 * (ktt + np.swapaxes(ktt, 1, 2))
    ev = np.full((len(imp.t), 3), math.nan)
    vec = np.full((len(imp.t), 3), math.nan)
    if ok.size:
        w, v = np.linalg.eigh(sym[ok])
        ev[ok] = w
        vec[ok] = v[:, :, 2] * np.sign(v[:, 2:3, 2] + (v[:, 2:3, 2] == 0))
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
        "instant: the ellipsoid of restoring forces {K_tt d : |d| = 1 m} projected on the "
        "cockpit's x-z (sagittal), x-y and y-z planes, coloured by the instant's time; the "
        f"longer an axis, the stiffer the hand in that direction [N/m].{note} CSV: K_tt, the "
        "eigenvalues of its symmetric part [N/m] and the stiffest direction (unit vector, "
        "z component made non-negative).", png, size,
        {"stiffness_ellipses": columns_text(header, cols)})

