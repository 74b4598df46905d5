"""The run report's figure of every linearisation term (``/arm/impedance/variants``, issue 20):
the lever stiffness with K_θ (the thesis), K_θ + K_g, K_θ + G and K_θ + G + K_g at each
instant, and the static stability of the arm on the lever, with the instants whose full
stiffness is not positive flagged."""

from __future__ import annotations

from arm_pipeline import topics as T
from arm_pipeline.codecs.impedance import VARIANT_ROWS

from ..results import FigureEntry, columns_text, figure, rendered
from .plots import instant_style
from .run_data import RunData

#: How each variant is named on the page and in the CSV's headers.
LABELS = {"intrinsic": "K_θ (thesis)", "gravity": "K_θ + K_g", "geometric": "K_θ + G",
          "full": "K_θ + G + K_g (full)"}
COLOURS = {"intrinsic": "tab:blue", "gravity": "tab:green", "geometric": "tab:orange",
           "full": "black"}
#: Each variant's marker (its values are drawn at the frozen instants as markers).
MARKERS = {"intrinsic": "o", "gravity": "s", "geometric": "^", "full": "D"}


def unstable_times(run: RunData) -> list[float]:
    """The instants [s] whose full static stiffness is not positive on the lever's free
    motions (empty without the variant tables)."""
    imp = run.impedance
    if imp is None or imp.variants is None:
        return []
    lowest = imp.variant_value("full", "lowest_stiffness")
    return [float(t) for t, v in zip(imp.t, lowest, strict=True) if not v > 0.0]


def terms_figure(run: RunData) -> FigureEntry:
    """Lever k per variant and the lowest eigenvalue of each variant's reduced stiffness."""
    imp = run.impedance
    assert imp is not None and imp.variants is not None
    t = imp.t
    style = instant_style(t)
    fig = figure(9.0, 6.5)
    top, bottom = fig.subplots(2, 1, sharex=True)
    for variant in VARIANT_ROWS:
        for ax, name in ((top, "k_lever"), (bottom, "lowest_stiffness")):
            ax.plot(t, imp.variant_value(variant, name), marker=MARKERS[variant], ms=4,
                    lw=1.2, color=COLOURS[variant], label=LABELS[variant], **style)
    flagged = unstable_times(run)
    if flagged:
        low = imp.variant_value("full", "lowest_stiffness")
        bad = ~(low > 0.0)
        bottom.plot(t[bad], low[bad], marker="o", ls="None", ms=9, mfc="none", mec="tab:red",
                    mew=1.5, label="not statically stable (full)")
    for ax, label in ((top, "lever stiffness k [N m/rad]"),
                      (bottom, "lowest eigenvalue of the\nreduced stiffness [N m/rad]")):
        ax.axhline(0.0, color="0.4", lw=0.8)
        ax.set_ylabel(label, fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    bottom.set_xlabel("frozen instant t [s]")
    fig.suptitle("Every linearisation term: the lever stiffness and the static stability on "
                 "the lever", fontsize=10)
    fig.subplots_adjust(left=0.1, right=0.985, bottom=0.08, top=0.93, hspace=0.08)
    png, size = rendered(fig)
    header, columns = ["t [s]"], [t]
    for name, unit in (("k_lever", "N m/rad"), ("natural_frequency", "rad/s"),
                       ("lowest_stiffness", "N m/rad"), ("lowest_omega_squared", "1/s^2")):
        for variant in VARIANT_ROWS:
            header.append(f"{name}_{variant} [{unit}]")
            columns.append(imp.variant_value(variant, name))
    header.append("statically_stable_full")
    columns.append((imp.variant_value("full", "lowest_stiffness") > 0.0).astype(float))
    text = columns_text(header, columns)
    verdict = (f"The full static stiffness is not positive on the lever at {len(flagged)} of "
               f"{len(t)} instants (circled: t = "
               + ", ".join(f"{x:g}" for x in flagged) + " s)." if flagged else
               f"The full static stiffness is positive on the lever at all {len(t)} instants.")
    return FigureEntry(
        "linearisation_terms", "Every linearisation term and the stability on the lever",
        f"From {T.IMPEDANCE_VARIANTS}. Top: the lever stiffness k = gᵀKg with the hand "
        "stiffness K = (J A⁻¹ Jᵀ)⁻¹ of four joint stiffnesses A: the muscles' intrinsic K_θ "
        "(the thesis, what the other figures show), with gravity's stiffness K_g = ∂g/∂q, with "
        "the moment arms' geometric term G = Σ F ∂²l/∂q², and with both. Bottom: the lowest "
        "eigenvalue of each stiffness reduced to the two free motions of the hand on the grip "
        "(the lever's rotation and the arm's self-motion), in radians of every coordinate; "
        "below zero the frozen arm is not statically stable on the lever. " + verdict,
        png, size, {"linearisation_terms": text})
