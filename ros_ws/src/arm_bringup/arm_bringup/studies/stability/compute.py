"""The stability study's numbers, no files: at every recorded instant of a run, the static
stability of each linearisation term (:mod:`arm_impedance.variants`) and the smallest
torque-less co-contraction that makes the full one positive (:mod:`arm_impedance.stabilise`).

Each instant is rebuilt as the bounce study rebuilds it (:mod:`..instants`): the impedance stage
with the run's settings, fed the recorded kinematics and activations, must reproduce the
recorded lever message byte for byte. The recorded activations are the static optimisation's
a_min (the dynamics stage publishes those at every TLAM level), which the co-contraction
starts from.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arm_impedance.constrained import constrained_lever
from arm_impedance.errors import ImpedanceError
from arm_impedance.feedthrough import feedthrough
from arm_impedance.linearisation import linearise
from arm_impedance.reflex import ReflexGains, joint_reflex
from arm_impedance.seat import FAIRLEY_GRIFFIN, SeatBody
from arm_impedance.short_range import GAMMA, short_range_stiffness
from arm_impedance.stabilise import (
    DEFAULT_GRID,
    StabilisingLevel,
    stabilising_level,
    stabilising_levels,
)
from arm_impedance.variants import VARIANTS, Variants, variants
from arm_pipeline import topics as T
from arm_pipeline.codecs import dynamics as joint_state
from arm_pipeline.codecs import kinematics

from ..errors import StudyError
from ..instants import (
    impedance_stage,
    offer_instant,
    recorded_instants,
    srs_gamma,
    tlam_level,
)


@dataclass(frozen=True)
class LeverRow:
    """One pilot model of one instant at the lever (a line of ``side_by_side.csv``).

    Attributes:
        stiffness: The lever's static stiffness [N m/rad]: gᵀKg of the joint stiffness, plus
            the hardware's spring and the reflex's k_r.
        natural_frequency_hz, damping_ratio: The lever mode's (nan when the lever stiffness is
            not positive; with a reflex, the root of the delayed characteristic equation).
        static_gain: H(0) [rad per m/s² of upward cockpit acceleration].
        peak_frequency_hz, peak_gain: Where |H(2πi f)| is largest on :data:`PEAK_GRID_HZ` and
            that |H| [rad per m/s²] (nan when not ``damped``).
        stable: The joint stiffness (plus the reflex's, at s = 0) reduced to the lever's free
            motions is positive definite (:mod:`arm_impedance.variants`).
        damped: Every root of the lever model (its Padé form with a reflex) has a negative real
            part.
        reflex: The reflex's gains, or None.
        seat: Whether the seat-torso path is on.
        constrained_static_gain, constrained_peak_frequency_hz, constrained_peak_gain,
            constrained_damped: The same from the linear model with both free motions kept
            (:mod:`arm_impedance.constrained`), which the lever form condenses.
        response, constrained_response: H(2πi f) [rad per m/s²] of the two on
            :data:`PEAK_GRID_HZ` (nan where the model is not damped: no steady state).
    """

    stiffness: float
    natural_frequency_hz: float
    damping_ratio: float
    static_gain: float
    peak_frequency_hz: float
    peak_gain: float
    stable: bool
    damped: bool
    reflex: ReflexGains | None
    seat: bool
    constrained_static_gain: float
    constrained_peak_frequency_hz: float
    constrained_peak_gain: float
    constrained_damped: bool
    response: np.ndarray
    constrained_response: np.ndarray


#: The frequencies [Hz] searched for the feedthrough's peak.
PEAK_GRID_HZ = np.round(np.arange(0.05, 20.0 + 1e-9, 0.01), 2)


@dataclass(frozen=True)
class InstantStability:
    """One frozen instant: t [s], every variant at a_min, and the stabilising level of each
    variant in ``levels`` (:data:`~arm_impedance.variants.VARIANTS` order); the same with the
    short-range stiffness of the active fibres added (:mod:`arm_impedance.short_range`, γ =
    :data:`~arm_impedance.short_range.GAMMA`): ``srs_variants`` and the full variant's
    ``srs_level``; and every pilot model at the lever side by side (``rows``, in
    :func:`side_by_side_names` order)."""

    t: float
    variants: Variants
    levels: tuple[StabilisingLevel, ...]
    srs_variants: Variants
    srs_level: StabilisingLevel
    rows: tuple[tuple[str, LeverRow], ...]

    def side_by_side(self) -> tuple[tuple[str, LeverRow], ...]:
        """(name, :class:`LeverRow`) per pilot model."""
        return self.rows

    def level(self, variant: str) -> StabilisingLevel:
        return self.levels[VARIANTS.index(variant)]


#: The joint stiffnesses set side by side without a reflex: the four variants, K_θ and the
#: full one with the short-range stiffness added, and K_θ and the full one with the seat.
SIDE_BY_SIDE = (*VARIANTS, "intrinsic+srs", "full+srs", "intrinsic+seat", "full+seat")
#: The rows added per set of reflex gains.
REFLEX_ROWS = ("intrinsic+reflex", "full+reflex", "full+srs+reflex", "full+srs+reflex+seat")


def side_by_side_names(reflexes: Sequence[ReflexGains] = ()) -> tuple[str, ...]:
    """The row names of one instant: :data:`SIDE_BY_SIDE`, then :data:`REFLEX_ROWS` once per
    set of gains."""
    return (*SIDE_BY_SIDE, *(name for _ in reflexes for name in REFLEX_ROWS))


def _row(stage, relaxed, matrices: dict[str, np.ndarray], name: str,
         reflex: ReflexGains | None, seat: SeatBody) -> LeverRow:
    """The :class:`LeverRow` of the pilot model ``name`` (its parts joined by '+')."""
    parts = name.split("+")
    a_joint = matrices["srs" if "srs" in parts else "plain"][VARIANTS.index(parts[0])]
    on_seat = "seat" in parts
    reflex = reflex if "reflex" in parts else None
    ft = feedthrough(stage.model, relaxed, joint_stiffness=a_joint, hardware=stage.hardware,
                     reflex=reflex, seat=seat if on_seat else None)
    extra = None
    k = ft.stiffness
    if reflex is not None:
        extra = joint_reflex(stage.model, relaxed.joint, reflex).stiffness
        k += ft.reflex.stiffness
    static = variants(relaxed, stage.hardware.stiffness, stage.hardware.inertia,
                      extra=(a_joint - relaxed.joint.stiffness
                             + (0.0 if extra is None else extra)))
    lin = constrained_lever(stage.model, relaxed, a_joint, hardware=stage.hardware,
                            reflex=reflex, seat=seat if on_seat else None)
    damped = bool(np.all(ft.poles.real < 0.0))
    lin_damped = bool(np.all(lin.poles().real < 0.0))
    h, h_lin = _response(ft, damped), _response(lin, lin_damped)
    return LeverRow(float(k), ft.natural_frequency / (2 * np.pi), ft.damping_ratio,
                    ft.static_gain, *_peak(h), bool(static.stable[0]), damped, reflex,
                    on_seat, lin.static_gain, *_peak(h_lin), lin_damped, h, h_lin)


def _response(model, damped: bool) -> np.ndarray:
    """H on :data:`PEAK_GRID_HZ` (complex), all nan when not ``damped``."""
    if not damped:
        return np.full(PEAK_GRID_HZ.shape, complex("nan"))
    return model.response(PEAK_GRID_HZ)


def _peak(response: np.ndarray) -> tuple[float, float]:
    """(f [Hz], |H| [rad per m/s²]) of the largest |H| on :data:`PEAK_GRID_HZ` (nan for an
    undamped model's)."""
    if np.isnan(response[0]):
        return float("nan"), float("nan")
    h = np.abs(response)
    j = int(np.argmax(h))
    return float(PEAK_GRID_HZ[j]), float(h[j])


@dataclass(frozen=True)
class RunStability:
    """A run's instants: its bag, preset and TLAM level (of its recorded impedance)."""

    path: Path
    preset: str
    tlam_level: float
    instants: list[InstantStability]

    def stable_at_minimum(self, variant: str = "full") -> int:
        """Instants whose ``variant`` is stable at the static optimisation's activation."""
        return sum(bool(i.level(variant).stable_at_minimum) for i in self.instants)

    def stabilised(self, variant: str = "full") -> int:
        """Instants not stable at a_min that a co-contraction up to k_max makes stable."""
        return sum(bool(i.level(variant).level) for i in self.instants)


def analyse_run(path: Path, grid: int = DEFAULT_GRID, reflexes: Sequence[ReflexGains] = (),
                seat: SeatBody = FAIRLEY_GRIFFIN) -> RunStability:
    """Every recorded instant of the run at ``path`` (module docstring), with the rows of
    ``reflexes`` (one set of :data:`REFLEX_ROWS` per set of gains) and the ``seat``.

    Raises:
        RunInputError: See :func:`..instants.recorded_instants`.
        StudyError: A rebuilt lever message that differs from the recorded one; a
            co-contraction that cannot be computed at an instant.
    """
    meta, instants = recorded_instants(path)
    level = tlam_level(path, meta)
    stage = impedance_stage(meta, level, srs_gamma(path, meta))
    out = []
    for instant in instants:
        stamp, kin, act, lever = instant[:4]
        produced = offer_instant(stage, instant)
        if next((d for topic, d in produced if topic == T.IMPEDANCE_LEVER), None) != lever:
            raise StudyError(f"{path}: the impedance rebuilt at {stamp * 1e-9:.3f} s differs "
                             "from the recorded one (another model version or other settings "
                             "than the metadata's)")
        k = kinematics.decode_arm(kin, stage.joints)
        a = joint_state.decode(act, T.MUSCLE_ACTIVATIONS).position
        twist = stage.lever_twist(k.q)
        # the cockpit's acceleration at the instant, as the run's stages had it (None: still)
        base = None if len(instant) < 5 else stage.decode_paired(T.AIRFRAME_ACCELERATION,
                                                                  instant[4])[1]
        try:
            levels = stabilising_levels(stage.model, k.q, k.qd, a, twist, VARIANTS, grid,
                                        base_acceleration=base)
            srs_level = stabilising_level(stage.model, k.q, k.qd, a, twist, "full", grid,
                                          srs_gamma=GAMMA, base_acceleration=base)
        except ImpedanceError as exc:
            raise StudyError(f"{path}: at {stamp * 1e-9:.3f} s: {exc}") from None
        # the variants of the relaxed arm with the thesis' K_θ, whatever TLAM level and
        # short-range stiffness the run recorded (the rows add their own terms)
        relaxed = linearise(stage.model, k.q, k.qd, a, twist, base_acceleration=base)
        hardware = (stage.hardware.stiffness, stage.hardware.inertia)
        srs = variants(relaxed, *hardware, extra=short_range_stiffness(stage.model, relaxed.joint))
        plain = variants(relaxed, *hardware)
        matrices = {"plain": plain.joint_stiffness, "srs": srs.joint_stiffness}
        names = side_by_side_names(reflexes)
        gains = [None] * len(SIDE_BY_SIDE) + [r for r in reflexes for _ in REFLEX_ROWS]
        try:
            rows = tuple((name, _row(stage, relaxed, matrices, name, r, seat))
                         for name, r in zip(names, gains, strict=True))
        except ImpedanceError as exc:
            raise StudyError(f"{path}: at {stamp * 1e-9:.3f} s: {exc}") from None
        out.append(InstantStability(stamp / 1e9, plain, levels, srs, srs_level, rows))
    return RunStability(path, meta["preset"], level, out)


def run_study(paths: Sequence[Path], grid: int = DEFAULT_GRID,
              reflexes: Sequence[ReflexGains] = (), seat: SeatBody = FAIRLEY_GRIFFIN
              ) -> list[RunStability]:
    """:func:`analyse_run` of each run."""
    return [analyse_run(p, grid, reflexes, seat) for p in paths]


def lowest_curves(run: RunStability, variant: str = "full") -> tuple[np.ndarray, np.ndarray]:
    """The scanned levels (n,) and λ(f) of ``variant`` at each instant (k, n) [N m/rad]."""
    levels = [i.level(variant) for i in run.instants]
    return levels[0].grid, np.array([s.lowest for s in levels])
