r"""The airframe's acceleration, on and off, at a run's frozen instants (issue 22 item 4).

A run whose stages read ``/airframe/acceleration`` solved every sample's activations in the
inertial field :math:`g - a` of the cockpit's vertical acceleration :math:`a_z`, and took
gravity's stiffness :math:`K_g` in the same field. Beside each recorded instant this computes
the cockpit standing still from the same recorded kinematics: the static optimisation without
the base acceleration (its own solve at the instant: the quadratic programme's optimum is
unique, so warm starting along the trace changes it only to the solver's tolerance), and the
impedance stage without the airframe fed those activations. What the run's report shows
(``<bag>/report``, "The airframe's motion").

Rows: the instant [s], :math:`a_z` [m/s²], the activations' sum with and without, the lever's
k [N m/rad] with and without (the thesis' K_θ: it changes through the activations only), and
the lowest stiffness of the full variant on the lever's free motions [N m/rad] with and without
(:mod:`arm_impedance.variants`: where :math:`K_g` enters).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arm_dynamics.stage import DynamicsStage
from arm_impedance.variants import VARIANTS
from arm_pipeline import topics as T
from arm_pipeline.codecs import airframe, kinematics
from arm_pipeline.codecs import dynamics as joint_state
from arm_pipeline.codecs import impedance as codec

from ..stages import PIPELINE, settings
from .errors import RunInputError
from .instants import (
    airframe_on,
    impedance_stage,
    offer_instant,
    recorded_instants,
    srs_gamma,
    tlam_level,
)

__all__ = ["COLUMNS", "AirframeRow", "compare"]

#: The columns of the comparison table.
COLUMNS = ("t_s", "airframe_acceleration_mps2", "activation_sum_with", "activation_sum_without",
           "k_lever_with_Nm_per_rad", "k_lever_without_Nm_per_rad", "k_lever_change",
           "full_lowest_stiffness_with_Nm_per_rad", "full_lowest_stiffness_without_Nm_per_rad")


@dataclass(frozen=True)
class AirframeRow:
    """One instant, with the airframe's acceleration and with the cockpit standing still."""

    t: float
    vertical: float
    activation_with: float
    activation_without: float
    k_with: float
    k_without: float
    full_lowest_with: float
    full_lowest_without: float

    def values(self) -> tuple[float, ...]:
        """In :data:`COLUMNS` order."""
        return (self.t, self.vertical, self.activation_with, self.activation_without,
                self.k_with, self.k_without, self.k_with / self.k_without - 1.0,
                self.full_lowest_with, self.full_lowest_without)


def compare(path: Path) -> list[AirframeRow]:
    """Every recorded instant of the run at ``path`` with and without the airframe's
    acceleration (module docstring); [] for a run whose stages did not read it.

    Raises:
        RunInputError: See :func:`.instants.recorded_instants`.
    """
    meta, instants = recorded_instants(path)
    if not airframe_on(path, meta):
        return []
    level, gamma = tlam_level(path, meta), srs_gamma(path, meta)
    moving = impedance_stage(meta, level, gamma)
    still = impedance_stage(meta, level, gamma, airframe=False)
    entry = next(e for e in PIPELINE.entries if e.stage_type is DynamicsStage)
    dynamics = entry.build(settings(meta["preset"], meta["cockpit"]))
    full = VARIANTS.index("full")
    out = []
    for instant in instants:
        stamp, kin, act, lever, air = instant
        offer_instant(moving, instant)
        with_it = moving.last_result
        k = kinematics.decode_arm(kin, dynamics.joints)
        solved = dynamics.optimisation.solve(k.q, k.qd, k.qdd)
        act0 = joint_state.encode_activations(stamp, dynamics.muscles, solved.activation,
                                              solved.force)
        lever0 = next(d for t, d in still.offer(T.JOINT_KINEMATICS, kin)
                      + still.offer(T.MUSCLE_ACTIVATIONS, act0) if t == T.IMPEDANCE_LEVER)
        without = still.last_result
        recorded = joint_state.decode(act, T.MUSCLE_ACTIVATIONS).position
        out.append(AirframeRow(
            stamp * 1e-9, airframe.decode(air)[1], float(np.sum(recorded)),
            float(np.sum(solved.activation)), codec.decode_lever(lever).stiffness,
            codec.decode_lever(lever0).stiffness,
            float(with_it.variants.lowest_stiffness[full]),
            float(without.variants.lowest_stiffness[full])))
    if out and not all(np.isfinite(r.values()).all() for r in out):
        raise RunInputError(f"{path}: a comparison value is not finite")
    return out
