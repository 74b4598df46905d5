"""The bounce study's figures: ``root_locus.png``, ``critical_gearing.png``,
``feedthrough.png``."""

from __future__ import annotations

import math

import numpy as np

from arm_coupling.loop import BounceLoop

from ..results import figure
from .compute import FREQUENCIES, G0, MAYO_MESOMORPH, Study, reference_instant
from .nonlinear import GUST_MPS as GUST


def root_locus_figure(study: Study, gearings: np.ndarray, loci: dict[str, np.ndarray]):
    """Closed-loop roots over the gearing (:func:`root_locus`), the arm's and Mayo's dynamics
    at its gain, at the reference instant; the nominal and critical gearings marked."""
    run, inst = reference_instant(study)
    fig = figure(10.0, 4.6, layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, (key, roots), res, title in zip(axes, loci.items(), (inst.arm, inst.mayo),
                                            ("identified arm", "Mayo's dynamics, our gain")):
        colours = np.log10(np.repeat(gearings[:, None], roots.shape[1], axis=1))
        sc = ax.scatter(roots.real.ravel(), roots.imag.ravel() / (2 * np.pi), c=colours.ravel(),
                        s=4, cmap="viridis")
        nominal = res.roots
        ax.plot(nominal.real, nominal.imag / (2 * np.pi), "k+", ms=9,
                label=f"G = {study.nominal_gearing:g} (nominal)")
        if res.critical_gearing is not None:
            crit = BounceLoop(study.rotorcraft, inst.pilot(key)).eigenvalues(
                res.critical_gearing)
            ax.plot(crit.real, crit.imag / (2 * np.pi), "rx", ms=8,
                    label=f"G = {res.critical_gearing:.3g} (critical)")
        ax.axvline(0.0, color="0.4", lw=0.8)
        ax.set_xlim(-40, 10)
        ax.set_ylim(0, 12)
        ax.set_xlabel("real part [1/s]")
        ax.set_ylabel("frequency [Hz]")
        ax.set_title(f"{title}, {run.label}, t = {inst.t:.1f} s", fontsize=9)
        ax.legend(fontsize=7, loc="upper left")
    fig.colorbar(sc, ax=axes, label="log10 gearing [rad/rad]")
    return fig


def critical_gearing_figure(study: Study):
    """Critical gearing over time per run (solid: the arm; dashed: Mayo's dynamics at its
    gain), the nominal gearing as a line; and the bounce damping at the nominal gearing."""
    fig = figure(9.0, 6.0, layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    for k, run in enumerate(study.runs):
        colour = f"C{k % 10}"
        t = [i.t for i in run.instants]
        top.plot(t, [np.nan if i.arm.critical_gearing is None else i.arm.critical_gearing
                     for i in run.instants], "o-", color=colour, ms=3, label=run.label)
        top.plot(t, [np.nan if i.mayo.critical_gearing is None else i.mayo.critical_gearing
                     for i in run.instants], "--", color=colour, lw=1)
        bottom.plot(t, [i.arm.bounce_damping_ratio for i in run.instants], "o-", color=colour,
                    ms=3)
        bottom.plot(t, [i.mayo.bounce_damping_ratio for i in run.instants], "--", color=colour,
                    lw=1)
    top.axhline(study.nominal_gearing, color="k", lw=0.8, label="nominal gearing")
    top.set_yscale("log")
    top.set_ylabel("critical gearing [rad/rad]")
    top.set_title(f"{study.rotorcraft.name}: solid the identified arm, dashed Mayo's mesomorph "
                  "dynamics at the arm's static gain", fontsize=9)
    top.legend(fontsize=7)
    bottom.axhline(0.0, color="k", lw=0.8)
    bottom.set_ylabel(f"bounce damping ratio at G = {study.nominal_gearing:g}")
    bottom.set_xlabel("t [s]")
    return fig


def feedthrough_figure(study: Study, responses: dict[str, np.ndarray]):
    """|H| [deg/g] and phase of the feedthrough at every instant of every run, Mayo's at the
    first run's median gain, and the open loop G_nom P H at the reference instant
    (:func:`frequency_responses`)."""
    f = FREQUENCIES
    fig = figure(9.0, 8.6, layout="constrained")
    mag, phase, loop = fig.subplots(3, 1, sharex=True)
    scale = math.degrees(1.0) * G0
    for k, run in enumerate(study.runs):
        for j, inst in enumerate(run.instants):
            h = inst.feedthrough.response(f)
            kw = {"label": run.label} if j == 0 else {}
            mag.loglog(f, np.abs(h) * scale, color=f"C{k % 10}", lw=0.7, **kw)
            phase.semilogx(f, np.degrees(np.unwrap(np.angle(h))), color=f"C{k % 10}", lw=0.7)
    gains = [i.feedthrough.static_gain for i in study.runs[0].instants]
    mayo = MAYO_MESOMORPH.scaled(float(np.median(gains))).response(f)
    mag.loglog(f, np.abs(mayo) * scale, "k--", lw=1.2, label="Mayo mesomorph at our gain")
    phase.semilogx(f, np.degrees(np.unwrap(np.angle(mayo))), "k--", lw=1.2)
    for pilot, _ in study.pilots:
        h = pilot.response(f)
        mag.loglog(f, np.abs(h) * scale, ":", lw=1.2, label=pilot.name)
        phase.semilogx(f, np.degrees(np.unwrap(np.angle(h))), ":", lw=1.2)
    mag.set_ylabel("|lever / cockpit acc.| [deg/g]")
    mag.legend(fontsize=7)
    phase.set_ylabel("phase [deg]")
    mag.set_title("Biodynamic feedthrough: cockpit vertical acceleration to lever rotation "
                  "(lever up, acceleration up positive)", fontsize=9)
    run, inst = reference_instant(study)
    loop.loglog(f, np.abs(responses["loop_arm"]), color="C0", label="identified arm")
    loop.loglog(f, np.abs(responses["loop_mayo"]), "k--", label="Mayo's dynamics at our gain")
    loop.axhline(1.0, color="0.5", lw=0.8)
    for key, style in (("loop_arm", "C0o"), ("loop_mayo", "ko")):
        h = responses[key]
        # where the open loop's phase passes 0 (mod 360): the candidates for instability
        ph = np.angle(h)
        cross = np.flatnonzero((np.sign(ph[:-1]) != np.sign(ph[1:])) & (np.abs(ph[:-1]) < 1.5))
        loop.plot(f[cross], np.abs(h[cross]), style, ms=5, mfc="none")
    loop.set_ylabel(f"|G P H| at G = {study.nominal_gearing:g}")
    loop.set_xlabel("frequency [Hz]")
    loop.set_title(f"open loop at {run.label}, t = {inst.t:.1f} s (circles: phase 0; unstable "
                   "where such a point lies above 1)", fontsize=9)
    loop.legend(fontsize=7)
    return fig



def coupled_figure(study, runs):
    """The coupled simulation (:func:`.compute.coupled`): the lever angle [deg] and the heave
    velocity [m/s] after a 1 m/s heave gust, below and past the critical gearing."""
    fig = figure(9.0, 5.0)
    ax, ax2 = fig.subplots(2, 1, sharex=True)
    for c in runs:
        label = (f"G = {c.gearing:.3g} ({c.factor:g} G_crit): root {c.root.real:+.3g} "
                 f"± {c.root.imag:.3g}i 1/s, measured {c.measured[0]:+.3g} ± "
                 f"{c.measured[1]:.3g}i")
        ax.plot(c.t, np.degrees(c.lever_angle), lw=0.8, label=label)
        ax2.plot(c.t, c.heave_velocity, lw=0.8)
    ax.set_ylabel("lever angle [deg]")
    ax2.set_ylabel("heave velocity w [m/s]")
    ax2.set_xlabel("time after a 1 m/s heave gust [s]")
    ax.legend(fontsize=7)
    for a in (ax, ax2):
        a.grid(True, alpha=0.3)
    fig.suptitle(f"The arm and the {study.rotorcraft.name} coupled in time "
                 f"(loop elements: {study.elements})", fontsize=9)
    fig.tight_layout()
    return fig


def nonlinear_figure(study, result):
    """The nonlinear arm in the loop (:func:`.nonlinear.nonlinear_coupled`): the lever angle
    [deg] and the heave velocity [m/s] of the nonlinear arm (solid) and of its linearisation
    (dashed) after a small heave gust, below and past the linear loop's G_crit."""
    fig = figure(9.0, 5.0)
    ax, ax2 = fig.subplots(2, 1, sharex=True)
    for c in result.runs:
        t = c.nonlinear.t
        line, = ax.plot(t, np.degrees(c.nonlinear.lever_angle), lw=0.8,
                        label=f"G = {c.gearing:.3g} ({c.factor:g} G_crit), nonlinear arm: "
                        f"measured {c.measured_nonlinear[0]:+.3g} ± "
                        f"{c.measured_nonlinear[1]:.3g}i 1/s")
        ax.plot(t, np.degrees(c.linear_lever_angle), "--", lw=0.8, color=line.get_color(),
                label=f"its linearisation: measured {c.measured_linear[0]:+.3g} ± "
                f"{c.measured_linear[1]:.3g}i (root {c.root.real:+.3g} ± {c.root.imag:.3g}i)")
        ax2.plot(t, c.nonlinear.heave_velocity, lw=0.8, color=line.get_color())
        ax2.plot(t, c.linear_heave_velocity, "--", lw=0.8, color=line.get_color())
    ax.set_ylabel("lever angle [deg]")
    ax2.set_ylabel("heave velocity w [m/s]")
    ax2.set_xlabel(f"time after a {GUST:g} m/s heave gust [s]")
    ax.legend(fontsize=6)
    for a in (ax, ax2):
        a.grid(True, alpha=0.3)
    fig.suptitle(f"The nonlinear arm ({result.run}, t = {result.t:.1f} s, frozen activations) "
                 f"and the {study.rotorcraft.name}\nloop elements: {study.elements}",
                 fontsize=9)
    fig.tight_layout()
    return fig
