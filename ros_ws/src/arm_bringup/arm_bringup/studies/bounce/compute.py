r"""The bounce study's numbers, no files: every recorded instant of a run rebuilt and closed
with the rotorcraft (the package docstring, steps 1-3), the medians per run, the reference
instant's root locus and frequency responses."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arm_coupling.elements import ForwardPath
from arm_coupling.errors import PilotModelError
from arm_coupling.loop import (
    MAX_GEARING,
    NO_ELEMENTS,
    BounceLoop,
    BounceResult,
    Margins,
    analyse,
    margins,
)
from arm_coupling.pilots import PassivePilot, second_order
from arm_coupling.rotorcraft import HoverRotorcraft
from arm_impedance.feedthrough import Feedthrough, feedthrough
from arm_impedance.reflex import ReflexGains
from arm_impedance.seat import FAIRLEY_GRIFFIN
from arm_impedance.short_range import short_range_stiffness
from arm_impedance.variants import variants
from arm_pipeline import topics as T

from ..errors import BounceStudyError
from ..instants import (
    impedance_stage,
    offer_instant,
    recorded_instants,
    srs_gamma,
    tlam_level,
)

#: The nominal collective gearing [rad of blade pitch per rad of lever]: the thesis' lever
#: travel of 35° (4.3.1) over about 17.5° of blade collective (an assumption, docs/decisions.md).
NOMINAL_GEARING = 0.5


#: g [m/s²], for the tables' deg per g.
G0 = 9.80665


#: Mayo's mesomorphic pilot, cockpit vertical acceleration to collective rotation, unit gain.
MAYO_MESOMORPH = PassivePilot(
    "Mayo mesomorph", (4.02, 555.4), (1.0, 13.31, 555.4),
    "Mayo, The involuntary participation of a human pilot in a helicopter collective control "
    "loop, 15th European Rotorcraft Forum, Amsterdam, 1989, 81.1-12 (the transfer function as "
    "in MBDyn's tests/genel/statespace/mayo_meso; unit static gain)")


@dataclass(frozen=True)
class Instant:
    """One frozen instant of one run: its feedthrough, the two pilot models (the arm's H and
    Mayo's dynamics at its static gain), the loop closed with each, and the arm's loop's
    margins at the nominal gearing."""

    t: float
    feedthrough: Feedthrough
    arm_pilot: PassivePilot
    mayo_pilot: PassivePilot
    arm: BounceResult
    mayo: BounceResult
    margins: Margins
    #: The arm's pilot variants at this instant (:func:`variant_pilots`), None where one is
    #: not stable on its own.
    variant_pilots: dict[str, PassivePilot | None]

    def pilot(self, key: str) -> PassivePilot:
        """``"arm"`` or ``"mayo"``."""
        return self.arm_pilot if key == "arm" else self.mayo_pilot


@dataclass(frozen=True)
class RunBounce:
    """A run's instants. ``label``: preset and TLAM level."""

    path: Path
    label: str
    preset: str
    cockpit: str
    tlam_level: float
    instants: list[Instant]


@dataclass(frozen=True)
class Study:
    """Everything the study computed, with the loop's elements (the vehicle's inflow and the
    forward path's delay and actuator: :mod:`arm_coupling.elements`)."""

    rotorcraft: HoverRotorcraft
    nominal_gearing: float
    max_gearing: float
    runs: list[RunBounce]
    pilots: list[tuple[PassivePilot, BounceResult]]  # published models with their own gain
    inflow: str = "quasi-steady"
    path: ForwardPath = NO_ELEMENTS
    reflex: ReflexGains | None = None

    @property
    def elements(self) -> str:
        """The loop's elements as the tables name them: "quasi-steady inflow; none", ..."""
        return f"{self.inflow} inflow; {self.path.elements}"

    def loop(self, pilot: PassivePilot) -> BounceLoop:
        """The study's loop with ``pilot``."""
        return BounceLoop(self.rotorcraft, pilot, self.inflow, self.path)


def analyse_run(path: Path, rotorcraft: HoverRotorcraft, nominal_gearing: float = NOMINAL_GEARING,
                max_gearing: float = MAX_GEARING, inflow: str = "quasi-steady",
                loop_path: ForwardPath = NO_ELEMENTS,
                reflex: ReflexGains | None = None) -> RunBounce:
    """Every recorded instant of the run at ``path`` (module docstring, steps 1-3), the loop
    with the vehicle's ``inflow`` and the forward path ``loop_path``; the pilot variants with
    the ``reflex``'s gains when given.

    Raises:
        RunInputError: See :func:`..instants.recorded_instants`.
        BounceStudyError:; a recomputed lever message
            that differs from the recorded one.
    """
    meta, instants = recorded_instants(path)
    level = tlam_level(path, meta)
    stage = impedance_stage(meta, level, srs_gamma(path, meta))
    out = []
    for instant in instants:
        result, ft = _rebuilt(stage, path, instant)
        t = instant[0] * 1e-9
        arm = _arm_pilot(path, t, ft)
        mayo = MAYO_MESOMORPH.scaled(ft.static_gain, name=f"{MAYO_MESOMORPH.name} at the arm's "
                                     f"static gain, t={t:.1f} s")
        with_arm = analyse(rotorcraft, arm, nominal_gearing, max_gearing, inflow, loop_path)
        out.append(Instant(t, ft, arm, mayo, with_arm,
                           analyse(rotorcraft, mayo, nominal_gearing, max_gearing, inflow,
                                   loop_path),
                           margins(BounceLoop(rotorcraft, arm, inflow, loop_path),
                                   nominal_gearing, with_arm.critical_gearing, points=1500),
                           variant_pilots(stage, result.impedance, t, reflex)))
    gamma = stage.config.srs_gamma
    label = meta["preset"] + (f", TLAM {level:g}" if level else ", relaxed") + (
        f", SRS gamma {gamma:g}" if gamma else "")
    return RunBounce(path, label, meta["preset"], meta["cockpit"], level, out)


def _rebuilt(stage, path: Path, instant: tuple):
    """The stage's result and the feedthrough at one recorded instant (stamp, kinematics,
    activations, lever payloads, and the airframe's when recorded:
    :func:`..instants.recorded_instants`), its lever message checked against the recorded
    bytes.

    Raises:
        BounceStudyError: The rebuilt lever message differs from the recorded one.
    """
    stamp, lever = instant[0], instant[3]
    produced = offer_instant(stage, instant)
    recomputed = next((d for topic, d in produced if topic == T.IMPEDANCE_LEVER), None)
    if recomputed != lever:
        raise BounceStudyError(
            f"{path}: the impedance rebuilt at {stamp * 1e-9:.3f} s differs from the "
            "recorded one (another model version or other settings than the metadata's)")
    result = stage.last_result
    return result, feedthrough(stage.model, result.impedance, hardware=stage.hardware)


def _arm_pilot(path: Path, t: float, ft: Feedthrough) -> PassivePilot:
    """The arm at one instant as the study's pilot: b/(m s² + r s + k) of its feedthrough."""
    return second_order(f"arm t={t:.1f} s", ft.acceleration_gain, ft.inertia, ft.damping,
                        ft.stiffness, f"{path.name} at {t:.3f} s")


def instant_pilot(path: Path, time_s: float | None = None) -> tuple[float, PassivePilot]:
    """(t [s], the arm as a pilot) at one recorded instant of the run at ``path``: at
    ``time_s``, or at the study's reference instant (the median k of the recorded lever
    messages, :func:`reference_instant`) when None. Only that instant is rebuilt.

    Raises:
        RunInputError: See :func:`..instants.recorded_instants`.
        BounceStudyError: No recorded instant at ``time_s``; a rebuilt lever message that
            differs from the recorded one.
    """
    from arm_pipeline.codecs import impedance as impedance_codec

    meta, instants = recorded_instants(path)
    stamps = np.array([i[0] for i in instants]) * 1e-9
    if time_s is None:
        ks = [impedance_codec.decode_lever(i[3]).stiffness for i in instants]
        pick = int(np.argsort(ks)[len(ks) // 2])
    else:
        pick = int(np.argmin(np.abs(stamps - time_s)))
        if abs(stamps[pick] - time_s) > 1e-6:
            raise BounceStudyError(f"{path}: no recorded instant at {time_s:g} s (the "
                                   "instants: " + ", ".join(f"{t:g}" for t in stamps) + " s)")
    stage = impedance_stage(meta, tlam_level(path, meta), srs_gamma(path, meta))
    _, ft = _rebuilt(stage, path, instants[pick])
    return float(stamps[pick]), _arm_pilot(path, float(stamps[pick]), ft)


#: The arm's pilot variants of the sensitivity table (the stability study's names), in order.
VARIANT_PILOTS = ("intrinsic", "gravity", "full", "intrinsic+srs", "full+srs",
                  "intrinsic+seat", "intrinsic+reflex")


def variant_pilots(stage, impedance, t: float, reflex: ReflexGains | None
                   ) -> dict[str, PassivePilot | None]:
    """The arm's pilot variants at one instant, each the rational form of its feedthrough
    (:meth:`arm_impedance.feedthrough.Feedthrough.rational`): the run's published impedance
    with the gravity and geometric terms (:mod:`arm_impedance.variants`), the short-range
    stiffness, the seat-torso path (Fairley & Griffin's body) and, with ``reflex``, the
    delayed stretch reflex. None for a variant that is not a stable, strictly proper pilot."""
    hardware = stage.hardware
    plain = variants(impedance, hardware.stiffness, hardware.inertia)
    srs = variants(impedance, hardware.stiffness, hardware.inertia,
                   extra=short_range_stiffness(stage.model, impedance.joint))
    settings = {"intrinsic": (plain.joint_stiffness[0], None, None),
                "gravity": (plain.joint_stiffness[1], None, None),
                "full": (plain.joint_stiffness[3], None, None),
                "intrinsic+srs": (srs.joint_stiffness[0], None, None),
                "full+srs": (srs.joint_stiffness[3], None, None),
                "intrinsic+seat": (plain.joint_stiffness[0], None, FAIRLEY_GRIFFIN)}
    if reflex is not None:
        settings["intrinsic+reflex"] = (plain.joint_stiffness[0], reflex, None)
    out: dict[str, PassivePilot | None] = {}
    for name, (a_joint, gains, seat) in settings.items():
        ft = feedthrough(stage.model, impedance, joint_stiffness=a_joint, hardware=hardware,
                         reflex=gains, seat=seat)
        num, den = ft.rational()
        try:
            out[name] = PassivePilot(f"{name} t={t:.1f} s", tuple(num), tuple(den))
        except PilotModelError:
            out[name] = None
    return out


def run_study(paths: Sequence[Path], rotorcraft: HoverRotorcraft,
              nominal_gearing: float = NOMINAL_GEARING, max_gearing: float = MAX_GEARING,
              pilots: Sequence[PassivePilot] = (), inflow: str = "quasi-steady",
              loop_path: ForwardPath = NO_ELEMENTS, reflex: ReflexGains | None = None) -> Study:
    """The study over the runs at ``paths`` and the published ``pilots`` (their own gain),
    with the loop's elements (and the reflex's gains for the pilot variants)."""
    runs = [analyse_run(p, rotorcraft, nominal_gearing, max_gearing, inflow, loop_path, reflex)
            for p in paths]
    published = [(p, analyse(rotorcraft, p, nominal_gearing, max_gearing, inflow, loop_path))
                 for p in pilots]
    return Study(rotorcraft, nominal_gearing, max_gearing, runs, published, inflow, loop_path,
                 reflex)


def loop_gain(result: BounceResult, static_gain: float) -> float | None:
    """The critical loop gain G_crit |H(0)| [rad of blade pitch per m/s²] (None: stable)."""
    return None if result.critical_gearing is None else result.critical_gearing * abs(static_gain)


def _median(values: Sequence[float | None]) -> float | None:
    """The median of the values that are not None (None if none)."""
    finite = [v for v in values if v is not None]
    return float(np.median(finite)) if finite else None


def _lowest(values: Sequence[float | None]) -> float | None:
    """The smallest of the values that are not None (None if none)."""
    finite = [v for v in values if v is not None]
    return min(finite) if finite else None


def summary(run: RunBounce) -> dict[str, float | None | str | int]:
    """Medians over the run's instants (the lowest critical gearing too)."""
    ins = run.instants
    return {
        "run": run.path.name, "label": run.label, "instants": len(ins),
        "static_gain_deg_per_g": _median([math.degrees(i.feedthrough.static_gain) * G0
                                          for i in ins]),
        "natural_frequency_hz": _median([i.feedthrough.natural_frequency / (2 * math.pi)
                                         for i in ins]),
        "damping_ratio": _median([i.feedthrough.damping_ratio for i in ins]),
        "critical_gearing_lowest": _lowest([i.arm.critical_gearing for i in ins]),
        "critical_gearing_median": _median([i.arm.critical_gearing for i in ins]),
        "crossing_frequency_hz": _median([i.arm.crossing_frequency_hz for i in ins]),
        "bounce_damping_ratio_at_nominal": _median([i.arm.bounce_damping_ratio for i in ins]),
        "mayo_critical_gearing_median": _median([i.mayo.critical_gearing for i in ins]),
        "mayo_crossing_frequency_hz": _median([i.mayo.crossing_frequency_hz for i in ins]),
        "mayo_bounce_damping_ratio_at_nominal": _median([i.mayo.bounce_damping_ratio
                                                         for i in ins]),
        "gain_margin_db_median": _median([i.margins.gain_margin_db for i in ins]),
        "heave_damping_change_median": _median([i.margins.heave_damping_change for i in ins]),
        # the gain-free comparison (issue 21 item 4): the static feedthrough [deg/g] at which
        # each pilot's shape goes critical at the nominal gearing
        "critical_static_feedthrough_deg_per_g": _median([
            _feedthrough_deg_per_g(i.arm, i.feedthrough.static_gain) for i in ins]),
        "mayo_critical_static_feedthrough_deg_per_g": _median([
            _feedthrough_deg_per_g(i.mayo, i.feedthrough.static_gain) for i in ins]),
    }


def _feedthrough_deg_per_g(result: BounceResult, static_gain: float) -> float | None:
    """G_crit |H(0)| / G_nom [deg of lever per g] (None: stable)."""
    gain = loop_gain(result, static_gain)
    return None if gain is None else math.degrees(gain / result.nominal_gearing) * G0


def reference_instant(study: Study) -> tuple[RunBounce, Instant]:
    """The instant the root locus is drawn at: the first run's instant of median k."""
    run = study.runs[0]
    ks = [i.feedthrough.stiffness for i in run.instants]
    return run, run.instants[int(np.argsort(ks)[len(ks) // 2])]


def root_locus(study: Study, points: int = 240) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Gearings (points,) from max_gearing·1e-3 to max_gearing and, per pilot, the roots
    (points, n) at the reference instant."""
    _, inst = reference_instant(study)
    gearings = np.geomspace(study.max_gearing * 1e-3, study.max_gearing, points)
    return gearings, {key: study.loop(inst.pilot(key)).root_locus(gearings)
                      for key in ("arm", "mayo")}


#: Frequencies of the frequency responses [Hz].
FREQUENCIES = np.geomspace(0.05, 20.0, 400)


def frequency_responses(study: Study) -> dict[str, np.ndarray]:
    """At the reference instant, over :data:`FREQUENCIES` [Hz] (complex each): the arm's H and
    Mayo's at its gain [rad per m/s²], the rotorcraft's P = a_z/δθ [m/s² per rad] times the
    forward path's F (its delay and actuator; 1 without), and the open loops G_nom P F H of
    both (the loop closes on 1 − G P F H = 0: unstable where it circles +1)."""
    _, inst = reference_instant(study)
    f = FREQUENCIES
    arm, mayo = inst.arm_pilot.response(f), inst.mayo_pilot.response(f)
    # the vehicle with the forward path: what the lever's command meets on its way
    p = study.rotorcraft.acceleration_response(f, study.inflow) * study.path.response(f)
    g = study.nominal_gearing
    return {"arm": arm, "mayo": mayo, "rotorcraft": p, "loop_arm": g * p * arm,
            "loop_mayo": g * p * mayo}



@dataclass(frozen=True)
class CoupledRun:
    """The coupled vehicle and pilot integrated in time at one gearing (:func:`coupled`).

    Attributes:
        factor: The gearing over G_crit.
        gearing: G [rad/rad].
        t: Times [s] (n,).
        heave_velocity: w(t) [m/s] after a 1 m/s heave gust (n,).
        lever_angle: φ(t) [rad] (n,).
        root: The bounce root at G [1/s] (the least-damped oscillatory closed-loop root).
        measured: (σ [1/s], ω [rad/s]) measured from a time history: past G_crit from the
            gust response's second half; below it from the bounce mode's own shape, which the
            slow heave subsidence would otherwise hide.
    """

    factor: float
    gearing: float
    t: np.ndarray
    heave_velocity: np.ndarray
    lever_angle: np.ndarray
    root: complex
    measured: tuple[float, float]


def coupled(study: Study, factors: Sequence[float] = (0.9, 1.1), periods: float = 40.0,
            samples: int = 20001) -> list[CoupledRun]:
    """The reference instant's arm and the vehicle, with the study's loop elements (the delay
    in its Padé form), integrated in time (DOP853, :meth:`BounceLoop.simulate`) at each
    ``factor`` × G_crit for ``periods`` bounce periods (issue 21 item 5, the linear pilot);
    [] when the loop stays stable."""
    from arm_coupling.loop import measured_oscillation

    _, inst = reference_instant(study)
    g_crit = inst.arm.critical_gearing
    if g_crit is None:
        return []
    loop = study.loop(inst.arm_pilot)
    c_p = inst.arm_pilot.state_space()[2][0]
    out = []
    for factor in factors:
        g = factor * g_crit
        roots, vectors = np.linalg.eig(loop.matrix(g))
        oscillatory = np.flatnonzero(roots.imag > 1e-6)
        k = int(oscillatory[np.argmax(roots.real[oscillatory])])
        root = complex(roots[k])
        t_end = periods * 2 * math.pi / root.imag
        x0 = np.zeros(loop.size)
        x0[0] = 1.0
        t, x = loop.simulate(g, x0, t_end, samples)
        phi = x[:, -len(c_p):] @ c_p
        if root.real > 0:
            late = t > 0.5 * t_end
            measured = measured_oscillation(t[late], phi[late] / np.abs(phi[late]).max())
        else:
            shape = vectors[:, k] / np.abs(vectors[:, k]).max()
            ts, xs = loop.simulate(g, shape.real, min(t_end, 8 * 2 * math.pi / root.imag),
                                   samples)
            measured = measured_oscillation(ts, xs[:, 0] / np.abs(xs[:, 0]).max())
        out.append(CoupledRun(float(factor), g, t, x[:, 0], phi, root, measured))
    return out
