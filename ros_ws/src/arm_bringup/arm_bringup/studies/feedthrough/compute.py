"""The feedthrough study's numbers, no files (package docstring)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from arm_dynamics.errors import DynamicsError
from arm_dynamics.forward import hold, simulate
from arm_impedance.constrained import ConstrainedLever, constrained_lever
from arm_impedance.feedthrough import Feedthrough, feedthrough
from arm_impedance.linearisation import linearise
from arm_impedance.variants import variants

from ..errors import StudyError
from ..instants import impedance_stage, instant_posture, recorded_instants, tlam_level

G = 9.81
#: Defaults: the sine frequencies [Hz], the amplitude [g] and each run's duration [s].
FREQUENCIES = (0.5, 1.0, 2.0, 4.0)
AMPLITUDE_G = 0.001
DURATION_S = 8.0
#: Time step of the written histories [s].
STEP_S = 2e-3


@dataclass(frozen=True)
class Run:
    """One input: its name, the frequency [Hz] (0 for the step), the times [s], the cockpit
    acceleration [m/s²] and the lever angle [rad] of the nonlinear and linear runs."""

    name: str
    frequency: float
    t: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    nonlinear: NDArray[np.float64]
    linear: NDArray[np.float64]

    @property
    def deviation(self) -> float:
        """max |φ_nonlinear - φ_linear| / max |φ_linear| over the run."""
        return float(np.abs(self.nonlinear - self.linear).max() / np.abs(self.linear).max())

    def fitted(self, which: str) -> complex:
        """Φ/A over the last whole second: the gain and phase of ``which`` ("nonlinear" or
        "linear") fitted by least squares (sines only)."""
        w = 2 * np.pi * self.frequency
        last = self.t > self.t[-1] - 1.0
        basis = np.column_stack([np.sin(w * self.t[last]), np.cos(w * self.t[last])])
        amp = np.abs(self.acceleration).max()
        c = np.linalg.lstsq(basis, getattr(self, which)[last], rcond=None)[0]
        return complex(c[0], c[1]) / amp


@dataclass(frozen=True)
class FeedthroughStudy:
    """The instant, its linear models and the runs."""

    path: Path
    t: float
    amplitude: float
    linear: ConstrainedLever
    condensed: Feedthrough
    stable: bool
    runs: list[Run]


def _instant(path: Path, time_s: float | None):
    meta, instants = recorded_instants(path)
    stage = impedance_stage(meta, tlam_level(path, meta))
    stamps = np.array([s for s, *_ in instants]) / 1e9
    if time_s is None:
        pick = 0
    else:
        pick = int(np.argmin(np.abs(stamps - time_s)))
        if abs(stamps[pick] - time_s) > 1e-6:
            raise StudyError(f"{path}: no recorded instant at {time_s:g} s (the instants: "
                             + ", ".join(f"{s:g}" for s in stamps) + " s)")
    kin, act = instants[pick][1:3]
    q, a = instant_posture(stage, kin, act)
    return stage, float(stamps[pick]), q, a


def run_study(path: Path, time_s: float | None = None, amplitude_g: float = AMPLITUDE_G,
              frequencies: Sequence[float] = FREQUENCIES, duration: float = DURATION_S
              ) -> FeedthroughStudy:
    """The instant of the run at ``path`` at ``time_s`` (default: its first recorded one),
    shaken by a step and sines of ``amplitude_g`` [g] (package docstring).

    Raises:
        RunInputError: See :func:`..instants.recorded_instants`.
        StudyError: No instant at ``time_s``; a simulation that fails.
    """
    stage, t, q, a = _instant(path, time_s)
    c = stage.config
    hw = stage.hardware
    model, g = stage.model, stage.lever_twist(q)
    rest = linearise(model, q, np.zeros(7), a, g)
    full = variants(rest, hw.stiffness, hw.inertia)
    lin = constrained_lever(model, rest, full.joint_stiffness[3], hardware=hw)
    condensed = feedthrough(model, rest, hardware=hw)
    sim = hold(model, q, a, c.lever_pivot_m, c.lever_axis,
               (hw.inertia, hw.damping, hw.stiffness))
    amplitude = amplitude_g * G
    inputs = [("step", 0.0, lambda s: amplitude)] + [
        (f"sine_{f:g}hz", float(f), lambda s, f=f: amplitude * np.sin(2 * np.pi * f * s))
        for f in frequencies]
    runs = []
    for name, f, acc in inputs:
        try:
            out = simulate(sim, duration, acc, step=STEP_S)
        except DynamicsError as exc:
            raise StudyError(f"{path}: at {t:g} s, {name}: {exc}") from None
        runs.append(Run(name, f, out.t, np.array([acc(s) for s in out.t]), out.lever_angle,
                        lin.simulate(out.t, acc)))
    return FeedthroughStudy(path, t, amplitude_g, lin, condensed,
                            bool(lin.poles().real.max() < 0.0), runs)
