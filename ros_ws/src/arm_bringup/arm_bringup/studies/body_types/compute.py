r"""The body-type study (thesis 4.3.5, Fig. 46): ``arm study body-types``' numbers, no files.

:func:`run_body_types` tracks each pilot on the same log (ectomorph, mesomorph =
``collective_pilot``, endomorph; each in its own seat, :mod:`..trace`), solves the static
optimisation at the frozen instants and :func:`body_type_study` linearises them
(:func:`arm_impedance.linearisation.linearise`) and compares the time means against the
mesomorph's:

.. math::

    \Delta_k = \frac{\overline{k_{lever}}^{\,pilot}}{\overline{k_{lever}}^{\,meso}} - 1,
    \qquad \overline{x} = \frac1n \sum_{i=1}^{n} x(t_i),

likewise for r_lever (the thesis' endomorph +10 % / +6 %, ectomorph −5 % / −3 %), and the same
ratio of time means for the hand's tr K and tr R beside it (docs/decisions.md).

**Peak-force readings.** The presets scale the table's F0 by m/80 kg for every pilot (reading A,
``arm_model.anthropometry``); the thesis states the scaling only for the two extra pilots, with
the Table 14 pilot as the base (reading B: F0 = table F0 · m/m_meso, the mesomorph unscaled).
:func:`reading_b_model` builds a pilot under reading B; since both readings are the table's F0
times m over a constant, B = A · 80/70 for every pilot (uniformly 8/7 stronger muscles), so the
*relative* body-type differences change only through the muscle law's nonlinearity and the
static optimisation (a smaller a for the same torque), while the magnitudes change more.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from arm_dynamics.optimisation import StaticOptimisation
from arm_ik.cockpit import LeverCockpit, load_cockpit
from arm_ik.errors import IKError
from arm_ik.stage import NOMINAL_GUESS
from arm_ik.tracker import LeverIK
from arm_impedance.errors import ImpedanceError, ImpedanceInputError
from arm_impedance.linearisation import Impedance, linearise
from arm_model import ArmModel

from ...logs import CollectiveTrace
from ..errors import StudyError
from ..thesis import BODY_TYPES, MESOMORPH
from ..trace import COCKPIT, frozen_rows, grip_error, lever_twists, track

#: Peak-force readings: what the presets do, and the thesis' words read literally.
READING_A = "A"


READING_B = "B"


READINGS = {READING_A: "F0 = table F0 x m / 80 kg for every pilot (the presets)",
            READING_B: "F0 = table F0 x m / 70 kg, the Table 14 pilot unscaled (thesis 4.3.5)"}


def reading_b_model(model: ArmModel, reference_mass: float) -> ArmModel:
    """The same pilot (unplaced, same side) with reading B's peak forces: the table's F0
    (``model.params.muscles.peak_force``, thesis Table 3's 80 kg subject) times
    m / ``reference_mass`` [kg] (the Table 14 pilot's 70 kg), instead of the presets' m / 80 kg.

    Raises:
        ImpedanceInputError: ``reference_mass`` not positive.
    """
    if not (math.isfinite(reference_mass) and reference_mass > 0.0):
        raise ImpedanceInputError(f"reference mass must be positive, got {reference_mass}")
    p = model.params
    forces = p.muscles.peak_force * p.preset.body_mass / float(reference_mass)
    return ArmModel(replace(p, peak_force=forces), model.side)


@dataclass(frozen=True)
class PilotTrace:
    """One pilot on the trace at the frozen instants (n of them), as the caller computed it.

    Attributes:
        preset: The preset name.
        model: The arm placed in the pilot's seated cockpit (its F0 is the reading's).
        t: Frozen instants [s] (n,).
        lever_angle: Lever angles [rad] (n,).
        q, qd: Joint angles [rad] and rates [rad/s] (n, 7) from the IK.
        activation: Static-optimisation activations (n, 25).
        lever_twist: Grip twist per unit lever rotation [m/rad; rad/rad] (n, 6), world frame.
        reserve: Largest reserve torque of the static optimisation at the instants [N m].
        grip_error: Largest distance between the model's grip and the lever's grip at the
            instants [m] (the hand holds the grip: rounding level).
        posture_50: The IK's posture at the 50 % lever position in the seated cockpit [rad] (7,).
        posture_50_unseated: The same in the cockpit as built (seat not moved) [rad] (7,), or
            None when the grip is out of reach there.
        seat_scale: Reach over the mesomorph's (the seat rule's scale).
        seat_shift: How far the seat moved [m] (3,), world frame (shoulder relative to lever).
        peak_force_scale: This pilot's F0 over the table's (m/80 or m/70).
    """

    preset: str
    model: ArmModel
    t: NDArray[np.float64]
    lever_angle: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    activation: NDArray[np.float64]
    lever_twist: NDArray[np.float64]
    reserve: float
    grip_error: float
    posture_50: NDArray[np.float64]
    posture_50_unseated: NDArray[np.float64] | None
    seat_scale: float
    seat_shift: NDArray[np.float64]
    peak_force_scale: float


@dataclass(frozen=True)
class PilotImpedance:
    """A pilot's trace and its linearisation at every frozen instant."""

    trace: PilotTrace
    impedance: Impedance

    @property
    def lever_stiffness(self) -> NDArray[np.float64]:
        """k_lever(t_i) [N m/rad] (n,)."""
        return np.asarray(self.impedance.lever.stiffness)

    @property
    def lever_damping(self) -> NDArray[np.float64]:
        """r_lever(t_i) [N m s/rad] (n,)."""
        return np.asarray(self.impedance.lever.damping)

    @property
    def trace_stiffness(self) -> NDArray[np.float64]:
        """tr K(t_i) of the hand (n,) (N/m and N m/rad summed)."""
        return np.trace(self.impedance.hand.stiffness, axis1=1, axis2=2)

    @property
    def trace_damping(self) -> NDArray[np.float64]:
        """tr R(t_i) of the hand (n,)."""
        return np.trace(self.impedance.hand.damping, axis1=1, axis2=2)

    def measure(self, name: str) -> NDArray[np.float64]:
        """One of :data:`MEASURES` per instant (n,)."""
        return getattr(self, MEASURES[name])


#: The compared measures: name -> PilotImpedance property.
MEASURES = {"lever_k": "lever_stiffness", "lever_r": "lever_damping",
            "trace_K": "trace_stiffness", "trace_R": "trace_damping"}


@dataclass(frozen=True)
class BodyTypeStudy:
    """The pilots under one peak-force reading, linearised at the same frozen instants.

    Attributes:
        reading: :data:`READING_A` or :data:`READING_B`.
        pilots: One per pilot, in :data:`BODY_TYPES` order when all three are given.
        reference: The preset the differences are taken against (the mesomorph).
        source: Provenance text for the CSVs.
    """

    reading: str
    pilots: tuple[PilotImpedance, ...]
    reference: str = MESOMORPH
    source: str = ""

    def pilot(self, preset: str) -> PilotImpedance:
        for p in self.pilots:
            if p.trace.preset == preset:
                return p
        raise KeyError(preset)

    def difference(self, preset: str, measure: str) -> float:
        """mean_t(measure of ``preset``) / mean_t(measure of the reference) − 1 (a fraction)."""
        ref = self.pilot(self.reference).measure(measure).mean()
        return float(self.pilot(preset).measure(measure).mean() / ref - 1.0)


def body_type_study(traces: Sequence[PilotTrace], reading: str = READING_A,
                    reference: str = MESOMORPH, source: str = "") -> BodyTypeStudy:
    """Linearise every pilot at its frozen instants (one compiled batch each).

    Raises:
        ImpedanceInputError: No trace, the reference missing, instants that differ between
            pilots, an unknown reading, or bad arrays (from :func:`linearise`).
        SingularLinearisationError: From :func:`linearise`.
    """
    if reading not in READINGS:
        raise ImpedanceInputError(f"unknown peak-force reading {reading!r} (A or B)")
    if not traces:
        raise ImpedanceInputError("no pilot to compare")
    if reference not in [p.preset for p in traces]:
        raise ImpedanceInputError(f"the reference pilot {reference!r} is not among the traces")
    t0 = np.asarray(traces[0].t)
    pilots = []
    for p in traces:
        if np.shape(p.t) != t0.shape or not np.array_equal(p.t, t0):
            raise ImpedanceInputError("every pilot must be frozen at the same instants")
        pilots.append(PilotImpedance(p, linearise(p.model, p.q, p.qd, p.activation,
                                                  p.lever_twist)))
    return BodyTypeStudy(reading, tuple(pilots), reference, source)


def posture_at_50(model: ArmModel, cockpit: LeverCockpit) -> NDArray[np.float64] | None:
    """The IK's posture at the 50 % lever position [rad] (7,), None if the grip is out of
    reach (the ectomorph in the cockpit as built)."""
    try:
        return LeverIK(model, cockpit).initial_posture(cockpit.reference_angle, NOMINAL_GUESS)
    except IKError:
        return None


def pilot_trace(model: ArmModel, base: LeverCockpit, trace: CollectiveTrace,
                rows: NDArray[np.int64]) -> PilotTrace:
    """One pilot at the frozen ``rows`` of ``trace``: IK (to the last row), static
    optimisation at the rows, lever twists, checks and postures at 50 %."""
    tracked = track(model, base, trace, int(rows[-1]))
    so = StaticOptimisation(tracked.model)
    sol = so.solve_many(tracked.q[rows], tracked.qd[rows], tracked.qdd[rows])
    cockpit = tracked.cockpit
    p = model.params
    table = p.muscles.peak_force
    return PilotTrace(
        preset=model.name, model=tracked.model, t=np.asarray(trace.t[rows], dtype=float),
        lever_angle=tracked.angle[rows], q=tracked.q[rows], qd=tracked.qd[rows],
        activation=sol.activation, lever_twist=lever_twists(cockpit, tracked.angle[rows]),
        reserve=float(np.abs(sol.reserve).max()), grip_error=grip_error(tracked, rows),
        posture_50=posture_at_50(model, cockpit),
        posture_50_unseated=posture_at_50(model, base), seat_scale=float(cockpit.seat_scale),
        seat_shift=np.asarray(base.pivot - cockpit.pivot, dtype=float),
        peak_force_scale=float(np.median(p.peak_force / table)))


def run_body_types(trace: CollectiveTrace, source: str = ""
                   ) -> tuple[BodyTypeStudy, BodyTypeStudy]:
    """The three pilots at every frozen instant of ``trace`` under the presets' peak forces
    (reading A) and under reading B (the Table 14 pilot unscaled, the others by m/70 kg):
    (study A, study B). Reading B is its own IK too (the passive muscles' energy, in the IK's
    cost, scales with F0)."""
    base = load_cockpit(COCKPIT)
    try:
        rows = frozen_rows(trace.t)
        models = [ArmModel.preset(name, base.side) for name in BODY_TYPES]
        reference_mass = models[BODY_TYPES.index(MESOMORPH)].params.preset.body_mass
        out = []
        for reading, pilots in ((READING_A, models),
                                (READING_B, [reading_b_model(m, reference_mass)
                                                  for m in models])):
            traces = [pilot_trace(m, base, trace, rows) for m in pilots]
            out.append(body_type_study(traces, reading, MESOMORPH, source))
        return out[0], out[1]
    except ImpedanceError as exc:
        raise StudyError(str(exc)) from None

