r"""The TLAM study (thesis 4.3.4, Figs. 44-45): ``arm study tlam``'s numbers, no files.

:func:`run_tlam` tracks the log up to the instant (the thesis' t = 27.5 s by default;
:mod:`..trace`), solves the static optimisation there (a_min) and calls :func:`tlam_study`,
which runs :func:`arm_impedance.tlam.sweep`: the 18 torque-less activation modes V
(A V = 0, A = ∂c_m/∂a, 7x25), the smallest b with V b ≥ 1, the sweep
:math:`a(k) = a_{min} + k V b` for k from 0 to k_max (the first muscle saturates) and the hand
K, R (6x6, grip point, world frame) and the lever's k, r, m, natural frequency and damping
ratio along k. Its "mean stiffness" is the core's tr K(k)/tr K(0) (docs/decisions.md, TLAM
core); the lever's k(k)/k(0) is set beside it, since the thesis calls k(5,5), r(5,5) the
relevant terms for the collective (4.3.3). The thesis states "+30 %" stiffness and "4 times"
damping "upon the activation of the TLAMs to the maximum values here considered" without
giving k: :func:`crossing` finds the k at which ours reaches each figure, and the other ratio
there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_dynamics.optimisation import StaticOptimisation
from arm_ik.cockpit import load_cockpit
from arm_impedance.errors import ImpedanceError
from arm_impedance.tlam import DEFAULT_LEVELS, TorquelessSweep, sweep
from arm_model import ArmModel

from ...logs import CollectiveTrace
from ..errors import StudyError
from ..thesis import MESOMORPH, THESIS_TLAM_TIME_S
from ..trace import COCKPIT, row_at, track

#: How many null-space columns the modes CSV shows scaled to max 1 (Fig. 44 shows three).
SHOWN_MODES = 3


@dataclass(frozen=True)
class TlamStudy:
    """The TLAM sweep at one frozen instant of a log, and where it came from.

    Attributes:
        preset, side: The pilot.
        t: The frozen instant [s].
        lever_angle: The lever angle there [rad] (above horizontal).
        muscle_names: The 25 muscles, in the model's order.
        sweep: :func:`arm_impedance.tlam.sweep` (A, V, b, k_max, a(k), K and R along k,
            the lever's k, r, m, ω_n, ζ).
        source: Free text naming the log and the processing (CSV comment lines).
    """

    preset: str
    side: str
    t: float
    lever_angle: float
    muscle_names: tuple[str, ...]
    sweep: TorquelessSweep
    source: str = ""

    def shown_modes(self, count: int = SHOWN_MODES) -> NDArray[np.float64]:
        """The first ``count`` null-space columns of V (25, count), each scaled so that its
        largest-magnitude component is +1, as thesis Fig. 44 shows its three TLAMs. The SVD's
        basis of the null space is one of many (any rotation of it is as valid): these columns
        illustrate, they are not unique; d = V b (:attr:`direction`) is."""
        v = self.sweep.modes.null_space[:, :count]
        peak = v[np.argmax(np.abs(v), axis=0), np.arange(v.shape[1])]
        return v / peak

    @property
    def direction(self) -> NDArray[np.float64]:
        """d = V b (25,), the activation change per unit k (every entry ≥ 1)."""
        return self.sweep.combination.direction


def tlam_study(model: ArmModel, t: float, lever_angle: float, q: ArrayLike, qd: ArrayLike,
               minimal_activation: ArrayLike, lever_twist: ArrayLike,
               levels: int = DEFAULT_LEVELS, source: str = "") -> TlamStudy:
    """The TLAM study at one frozen instant.

    Args:
        model: The arm placed in its (seated) cockpit.
        t: The instant [s]; lever_angle: the lever angle there [rad].
        q, qd: Joint angles [rad] and rates [rad/s] (7,) at t (from the IK).
        minimal_activation: a_min (25,) at t (the static optimisation's).
        lever_twist: g (6,) [m/rad; rad/rad], world frame: the grip twist per unit lever
            rotation at ``lever_angle``.
        levels: Evenly spaced k/k_max in [0, 1] (≥ 2).
        source: Provenance text for the CSVs.

    Raises:
        ImpedanceInputError, TorquelessModeInfeasibleError, SingularLinearisationError: from
            :func:`arm_impedance.tlam.sweep`.
    """
    result = sweep(model, q, qd, minimal_activation, lever_twist, levels)
    return TlamStudy(model.name, model.side, float(t), float(lever_angle),
                     tuple(model.muscle_names), result, source)


def crossing(k: ArrayLike, gain: ArrayLike, target: float) -> float:
    """The smallest k [activation units] at which ``gain(k)`` (n,) first reaches ``target``,
    by linear interpolation between the two levels around it; nan if it never does."""
    ks, g = np.asarray(k, dtype=float), np.asarray(gain, dtype=float)
    above = np.flatnonzero(g >= target)
    if above.size == 0:
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(ks[0])
    return float(ks[i - 1] + (target - g[i - 1]) * (ks[i] - ks[i - 1]) / (g[i] - g[i - 1]))


def interpolate(k: ArrayLike, values: ArrayLike, at: float) -> float:
    """``values(k)`` (n,) linearly interpolated at k = ``at`` (nan stays nan)."""
    if not math.isfinite(at):
        return math.nan
    return float(np.interp(at, np.asarray(k, dtype=float), np.asarray(values, dtype=float)))


def run_tlam(trace: CollectiveTrace, preset: str = MESOMORPH,
             time: float = THESIS_TLAM_TIME_S, levels: int = 11, source: str = ""
             ) -> TlamStudy:
    """The TLAM study of ``preset`` at ``time`` [s] of ``trace`` (module docstring), with
    ``levels`` evenly spaced k/k_max in [0, 1]; ``source`` names the log (CSV comments).

    Raises:
        StudyError: ``time`` outside the log or off its grid, a reserve torque at the instant
            (no a_min to sweep from), no torque-less combination.
    """
    base = load_cockpit(COCKPIT)
    model = ArmModel.preset(preset, base.side)  # an unknown preset fails before any work
    try:
        row = row_at(trace.t, float(time))
        tracked = track(model, base, trace, row)
        so = StaticOptimisation(tracked.model)
        a = so.solve_many(tracked.q[row:row + 1], tracked.qd[row:row + 1],
                          tracked.qdd[row:row + 1])
        if a.reserve.max() > 1e-6:
            raise StudyError(f"t = {trace.t[row]:g} s: the muscles cannot hold the posture "
                             f"(reserve torque {a.reserve.max():.3g} N m): no a_min to sweep from")
        angle = float(tracked.angle[row])
        return tlam_study(tracked.model, float(trace.t[row]), angle, tracked.q[row],
                               tracked.qd[row], a.activation[0],
                               tracked.cockpit.grip_twist(angle, 1.0), levels, source)
    except ImpedanceError as exc:
        raise StudyError(str(exc)) from None
