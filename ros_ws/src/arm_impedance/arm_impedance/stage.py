r"""The impedance stage: joint kinematics and muscle activations of one sample in (paired by
stamp); at the frozen instants the hand's 6x6 stiffness and damping and the lever's
second-order model out (no rclpy). Thesis 4.1-4.3, SPEC section 8, issue 10 item 3.

Schedule: the first sample at or after every ``frozen_first + i frozen_period`` [s] of sample
time (thesis 4.3.3: 2.5, 7.5, ... s), and with ``every_samples`` = N > 0 also every N-th sample
from the first, for continuous curves. At such a sample, with the input's stamp, in this order:

- ``/arm/impedance/lever``: k, r, m, natural frequency and damping ratio of the lever
  (:mod:`arm_pipeline.codecs.impedance`), with the lever twist
  :math:`g = [e \times (p - p_{pivot});\ e]` per unit lever rotation, p the grip point, e the
  unit hand angular velocity per unit lever rate (``lever_axis``; the collective's
  :math:`-e_y`: its angle is positive when the grip rises);
- ``/arm/impedance/stiffness`` and ``/arm/impedance/damping``: K and R at the grip point in the
  cockpit frame;
- ``/arm/impedance/variants``: every linearisation term (:mod:`arm_impedance.variants`): the
  lever's k, f_n and ζ, the hand stiffness' eigenvalues and the static stability of the arm on
  the lever with the joint stiffness K_θ (the thesis, what the topics above carry), K_θ + K_g,
  K_θ + G and K_θ + G + K_g;
- ``/diagnostics`` at once: the eigenvalues and singular values of K and R, the lever model,
  the joint stiffness' lowest eigenvalue with and without the geometric term (reported apart),
  the lever k and the stability of each variant, the TLAM's k_max and gains; WARN when K or R
  has a negative eigenvalue, or when the full static stiffness is not positive definite on the
  free motions of the hand on the grip (the arm is then not statically stable on the lever).

``tlam_level`` = f in [0, 1] publishes the impedance with the torque-less co-contraction
:math:`a = a_{min} + f\,k_{max} V b` (:mod:`arm_impedance.tlam`) instead of the static
optimisation's a_min (f = 0): the same joint torques, a stiffer and more damped arm; f is a
fraction of each instant's k_max, so one level means the same thing at every instant and for
every pilot (docs/decisions.md).

The other samples are only counted (:meth:`ImpedanceStage.due`): the base reads their stamps
from the header and decodes nothing else of them, so the stage costs next to nothing between
instants. Of what it computed the stage keeps the last instant, which its diagnostics report
(:attr:`ImpedanceStage.last_result`), and counts the instants.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arm_model.errors import ArmModelError
from arm_model.seat import seated_arm
from arm_pipeline import topics
from arm_pipeline.codecs import airframe, kinematics, wire
from arm_pipeline.codecs import dynamics as joint_state
from arm_pipeline.codecs import impedance as codec
from arm_pipeline.errors import MessageContractError
from arm_pipeline.stage import SampleStage, StageConfig

from .errors import ImpedanceConfigError, ImpedanceError
from .feedthrough import LeverHardware
from .linearisation import Impedance, linearise
from .short_range import with_short_range
from .tlam import sweep
from .variants import VARIANTS, Variants, variants

DIAGNOSTIC_NAME = "arm_impedance: intrinsic impedance at the hand and the lever"
#: The collective cockpit's lever (arm_ik/cockpits/collective.yaml), the defaults of the
#: stage's lever parameters; ``arm run``/``arm process`` pass the (seated) cockpit's.
COLLECTIVE_PIVOT = (-0.035, -0.059, -0.592)
COLLECTIVE_AXIS = (0.0, -1.0, 0.0)
#: A bent-arm posture [rad] to load the compiled code at (the straight q = 0 is singular).
_WARM_POSTURE = np.radians([-30.0, 88.0, -20.0, -30.0, 50.0, 20.0, 0.0])


@dataclass(frozen=True)
class ImpedanceConfig(StageConfig):
    """Parameters of the impedance stage (also the node's ROS parameters).

    Attributes:
        preset, side, trunk_pitch_deg: The arm and its seat, as the dynamics stage's.
        lever_pivot_m: Lever pivot [m] (3 values), cockpit frame, shoulder at the origin (the
            seated cockpit's: the seat adjustment moves it per pilot).
        lever_axis: Unit hand angular velocity per unit lever rate (3 values), cockpit frame.
        lever_inertia, lever_damping, lever_stiffness: The lever's own inertia [kg m²],
            viscous friction [N m s/rad] and centring spring [N m/rad] about its pivot, from the
            cockpit file (0: the thesis' massless, free lever). They enter the stability of
            ``/arm/impedance/variants`` and the feedthrough, not the arm's own lever model.
        frozen_first: First frozen instant [s of sample time].
        frozen_period: Period of the frozen instants [s] (0: none).
        every_samples: Also every N-th sample from the first (0: frozen instants only).
        tlam_level: Co-contraction along the torque-less mode, a fraction of k_max in [0, 1].
        srs_gamma: γ of the short-range stiffness of the active fibres added to the joints'
            intrinsic stiffness (:mod:`arm_impedance.short_range`; 0: off, the thesis). With
            it on, every published K, lever model and variant includes K_SRS.
        airframe_acceleration: Pair every sample with its ``/airframe/acceleration`` message:
            gravity's stiffness K_g (and every variant with it) in the inertial field g − a
            of the cockpit's acceleration at the instant, as the dynamics stage solved the
            activations in; False: the cockpit stands still.
    """

    preset: str = "collective_pilot"
    side: str = "left"
    trunk_pitch_deg: float = 10.0
    lever_pivot_m: tuple = COLLECTIVE_PIVOT
    lever_axis: tuple = COLLECTIVE_AXIS
    lever_inertia: float = 0.0
    lever_damping: float = 0.0
    lever_stiffness: float = 0.0
    frozen_first: float = 2.5
    frozen_period: float = 5.0
    every_samples: int = 0
    tlam_level: float = 0.0
    srs_gamma: float = 0.0
    airframe_acceleration: bool = False


@dataclass(frozen=True)
class InstantResult:
    """What the stage computed at one instant: the stamp, the published impedance and, with a
    TLAM level, the relaxed one and the sweep's k_max and saturating muscle."""

    stamp_ns: int
    impedance: Impedance
    relaxed: Impedance
    k_max: float | None
    saturating_muscle: int | None
    variants: Variants


def _check(config: ImpedanceConfig) -> None:
    axis = np.asarray(config.lever_axis, dtype=float)
    if not np.all(np.isfinite(config.lever_pivot_m)):
        raise ImpedanceConfigError("lever_pivot_m must be 3 finite values")
    if not np.all(np.isfinite(axis)) or abs(np.linalg.norm(axis) - 1.0) > 1e-9:
        raise ImpedanceConfigError(f"lever_axis must be a unit vector, got {list(axis)}")
    for name in ("lever_inertia", "lever_damping", "lever_stiffness"):
        value = getattr(config, name)
        if not (np.isfinite(value) and value >= 0.0):
            raise ImpedanceConfigError(f"{name} must be a finite number >= 0, got {value}")
    if not (np.isfinite(config.frozen_first) and np.isfinite(config.frozen_period)
            and config.frozen_period >= 0.0):
        raise ImpedanceConfigError("frozen_first must be finite and frozen_period >= 0")
    if config.every_samples < 0:
        raise ImpedanceConfigError(f"every_samples must be >= 0, got {config.every_samples}")
    if config.frozen_period == 0.0 and config.every_samples == 0:
        raise ImpedanceConfigError("no instant to compute: frozen_period and every_samples "
                                   "are both 0")
    if not (np.isfinite(config.srs_gamma) and config.srs_gamma >= 0.0):
        raise ImpedanceConfigError(f"srs_gamma must be a finite number >= 0, got "
                                   f"{config.srs_gamma}")
    if not 0.0 <= config.tlam_level <= 1.0:
        raise ImpedanceConfigError(f"tlam_level must lie in [0, 1] (a fraction of k_max), got "
                                   f"{config.tlam_level}")


class ImpedanceStage(SampleStage):
    """Kinematics + activations -> hand K, R and the lever model at frozen instants."""

    name = "arm_impedance"
    diagnostic_name = DIAGNOSTIC_NAME
    input_topic = topics.JOINT_KINEMATICS
    paired_inputs = (topics.MUSCLE_ACTIVATIONS,)
    optional_inputs = (topics.AIRFRAME_ACCELERATION,)
    output_topics = (topics.IMPEDANCE_LEVER, topics.IMPEDANCE_STIFFNESS,
                     topics.IMPEDANCE_DAMPING, topics.IMPEDANCE_VARIANTS)
    Config = ImpedanceConfig
    errors = (ImpedanceError, ArmModelError)

    def __init__(self, config: ImpedanceConfig = ImpedanceConfig()) -> None:
        _check(config)
        super().__init__(config)
        self.model = seated_arm(config.preset, config.side, config.trunk_pitch_deg)
        self.joints = tuple(self.model.joint_names)
        self.muscles = tuple(self.model.muscle_names)
        self.pivot = np.array(config.lever_pivot_m, dtype=float)
        self.axis = np.array(config.lever_axis, dtype=float)
        self.hardware_id = f"{config.preset}/{config.side}"
        # the activations as the dynamics stage writes them: position and effort per muscle
        self._activation_layout = wire.JointStateLayout(
            topics.WORLD_FRAME, self.muscles, (len(self.muscles), 0, len(self.muscles)))
        self._first_ns = int(round(config.frozen_first * 1e9))
        self._period_ns = int(round(config.frozen_period * 1e9))
        self._next_frozen: int | None = self._first_ns if self._period_ns else None
        self._index = 0
        self._frozen = False  # whether the sample due() accepted is a frozen instant
        #: Instants computed, and the last one's result (what the diagnostics report).
        self.instants = 0
        self.last_result: InstantResult | None = None
        #: Instants with a negative eigenvalue of K or R, and the first one's stamp [ns].
        self.negative_instants = 0
        self.first_negative_ns: int | None = None
        #: Instants whose full static stiffness is not positive on the lever, and the first.
        self.unstable_instants = 0
        self.first_unstable_ns: int | None = None
        # compiled code loaded before the node subscribes, not at the first instant
        self._impedance(_WARM_POSTURE, np.zeros(len(self.joints)),
                        np.full(len(self.muscles), 0.05))

    # -- the lever ---------------------------------------------------------------------------
    def lever_twist(self, q: np.ndarray) -> np.ndarray:
        """g = [e × (p - p_pivot); e] (6,) [m/rad; rad/rad] at joint angles q [rad] (7,)."""
        e = self.axis
        r = self.model.hand_pose(q)[0] - self.pivot
        return np.array([e[1] * r[2] - e[2] * r[1], e[2] * r[0] - e[0] * r[2],
                         e[0] * r[1] - e[1] * r[0], e[0], e[1], e[2]])

    # -- decoding (only the samples the schedule computes, and the first) -------------------
    def decode(self, data: bytes) -> tuple[int, kinematics.JointKinematics]:
        k = kinematics.decode_arm(data, self.joints)
        if not (np.all(np.isfinite(k.q)) and np.all(np.isfinite(k.qd))):
            raise MessageContractError(f"{topics.JOINT_KINEMATICS}: values are not finite at "
                                       f"{k.stamp_ns * 1e-9:.6f} s")
        return k.stamp_ns, k

    def required_optional(self) -> tuple[str, ...]:
        return (topics.AIRFRAME_ACCELERATION,) if self.config.airframe_acceleration else ()

    def decode_paired(self, topic: str, data: bytes) -> tuple[int, np.ndarray]:
        """``(stamp_ns, a)`` of an ``/arm/muscle_activations`` message, a (25,) in the model's
        muscle order; of an ``/airframe/acceleration`` message, the cockpit's acceleration
        [m/s²] (3,)."""
        if topic == topics.AIRFRAME_ACCELERATION:
            stamp, vertical = airframe.decode(data)
            return stamp, np.array([0.0, 0.0, vertical])
        fast = self._activation_layout.read(data)
        if fast is not None:
            stamp, (position, _, _) = fast
            if np.isfinite(position).all():
                return stamp, position
        v = joint_state.decode(data, topics.MUSCLE_ACTIVATIONS)
        if v.names != self.muscles or len(v.position) != len(self.muscles):
            raise MessageContractError(
                f"{topics.MUSCLE_ACTIVATIONS}: {len(v.names)} names with {len(v.position)} "
                f"activations, expected the model's {len(self.muscles)} muscles in order")
        if not np.all(np.isfinite(v.position)):
            raise MessageContractError(f"{topics.MUSCLE_ACTIVATIONS}: activations are not "
                                       f"finite at {v.stamp_ns * 1e-9:.6f} s")
        return v.stamp_ns, v.position

    # -- the per-sample path -----------------------------------------------------------------
    def due(self, stamp_ns: int) -> bool:
        """Whether the sample is an instant of the schedule (module docstring): every N-th
        sample, or the first at or after the next frozen instant (which then moves past it)."""
        index, self._index = self._index, self._index + 1
        every = bool(self.config.every_samples) and index % self.config.every_samples == 0
        self._frozen = self._next_frozen is not None and stamp_ns >= self._next_frozen
        if self._frozen:
            behind = (stamp_ns - self._next_frozen) // self._period_ns + 1
            self._next_frozen += behind * self._period_ns
        return every or self._frozen

    def compute(self, stamp_ns: int,
                sample: tuple[kinematics.JointKinematics, dict[str, np.ndarray]]) -> list:
        k, parts = sample
        result = self._impedance(k.q, k.qd, parts[topics.MUSCLE_ACTIVATIONS], stamp_ns,
                                 parts.get(topics.AIRFRAME_ACCELERATION))
        self.instants += 1
        self.last_result = result
        hand, lever = result.impedance.hand, result.impedance.lever
        # one eigen-decomposition call for both matrices (the property makes two)
        negative = bool(np.linalg.eigvalsh(np.stack([hand.stiffness, hand.damping]))[:, 0]
                        .min() < 0.0)
        if negative:
            self.negative_instants += 1
            if self.first_negative_ns is None:
                self.first_negative_ns = stamp_ns
        terms = result.variants
        unstable = not bool(terms.stable[VARIANTS.index("full")])
        if unstable:
            self.unstable_instants += 1
            if self.first_unstable_ns is None:
                self.first_unstable_ns = stamp_ns
        out = [(topics.IMPEDANCE_LEVER, codec.encode_lever(stamp_ns, (
                   lever.stiffness, lever.damping, lever.inertia, lever.natural_frequency,
                   lever.damping_ratio))),
               (topics.IMPEDANCE_STIFFNESS, codec.encode_matrix(topics.IMPEDANCE_STIFFNESS,
                                                                stamp_ns, hand.stiffness)),
               (topics.IMPEDANCE_DAMPING, codec.encode_matrix(topics.IMPEDANCE_DAMPING,
                                                              stamp_ns, hand.damping)),
               (topics.IMPEDANCE_VARIANTS, codec.encode_variants(stamp_ns, variant_table(
                   terms)))]
        # a report at each frozen instant and at a first negative eigenvalue or instability;
        # the every-N instants in between reach the periodic report (a report costs more than
        # an instant)
        if self._frozen or (negative and self.negative_instants == 1) or (
                unstable and self.unstable_instants == 1):
            out.append((topics.DIAGNOSTICS, self.report()))
        return out

    def _impedance(self, q: np.ndarray, qd: np.ndarray, a: np.ndarray,
                   stamp_ns: int = 0, base_acceleration: np.ndarray | None = None
                   ) -> InstantResult:
        g = self.lever_twist(q)
        level, gamma = self.config.tlam_level, self.config.srs_gamma
        if level == 0.0:
            imp = with_short_range(self.model, linearise(
                self.model, q, qd, a, g, base_acceleration=base_acceleration), gamma)
            return InstantResult(stamp_ns, imp, imp, None, None, self._variants(imp))
        s = sweep(self.model, q, qd, np.clip(a, 0.0, 1.0), g, levels=np.array([0.0, level]),
                  base_acceleration=base_acceleration)
        published = with_short_range(self.model, s.impedance.instant(1), gamma)
        return InstantResult(stamp_ns, published,
                             with_short_range(self.model, s.impedance.instant(0), gamma),
                             s.k_max, s.saturating_muscle, self._variants(published))

    @property
    def hardware(self) -> LeverHardware:
        """The lever's own inertia, friction and spring (the config's, from the cockpit)."""
        c = self.config
        return LeverHardware(c.lever_inertia, c.lever_damping, c.lever_stiffness)

    def _variants(self, impedance: Impedance) -> Variants:
        """Every linearisation term, with the lever hardware in the stability."""
        return variants(impedance, self.config.lever_stiffness, self.config.lever_inertia)

    # -- reports -----------------------------------------------------------------------------
    def values(self) -> dict[str, object]:
        out: dict[str, object] = {**super().values(), "instants": self.instants,
                                  "instants_with_negative_eigenvalues": self.negative_instants,
                                  "instants_not_statically_stable": self.unstable_instants,
                                  "tlam_level": self.config.tlam_level,
                                  "srs_gamma": self.config.srs_gamma}
        last = self.last_result
        if last is None:
            return out
        hand, lever, joint = last.impedance.hand, last.impedance.lever, last.impedance.joint
        out["instant_time"] = last.stamp_ns * 1e-9
        out.update({"k_lever": lever.stiffness, "r_lever": lever.damping,
                    "m_lever": lever.inertia,
                    "natural_frequency_hz": float(lever.natural_frequency_hz),
                    "damping_ratio": lever.damping_ratio})
        for name, values in (("stiffness_eigenvalue", hand.stiffness_eigenvalues),
                             ("damping_eigenvalue", hand.damping_eigenvalues),
                             ("stiffness_singular_value", hand.stiffness_singular_values),
                             ("damping_singular_value", hand.damping_singular_values)):
            out.update({f"{name}_{i + 1}": float(v) for i, v in enumerate(values)})
        out["asymmetry"] = float(hand.asymmetry)
        out["joint_stiffness_min_eigenvalue"] = float(joint.stiffness_eigenvalues[0])
        out["joint_stiffness_with_geometric_min_eigenvalue"] = float(
            np.linalg.eigvalsh(joint.stiffness_with_geometric)[0])
        for i, variant in enumerate(VARIANTS):
            out[f"k_lever_{variant}"] = float(last.variants.lever_stiffness[i])
            out[f"lowest_reduced_stiffness_{variant}"] = float(last.variants.lowest_stiffness[i])
        if last.k_max is not None:
            relaxed = last.relaxed.hand
            out.update({"tlam_k_max": last.k_max,
                        "tlam_saturating_muscle": self.muscles[last.saturating_muscle],
                        "tlam_mean_stiffness_gain": float(np.trace(hand.stiffness)
                                                          / np.trace(relaxed.stiffness)),
                        "tlam_mean_damping_gain": float(np.trace(hand.damping)
                                                        / np.trace(relaxed.damping))})
        return out

    def status(self) -> tuple[str, str]:
        level, message = super().status()
        if level != "OK":
            return level, message
        if self.negative_instants:
            first = self.first_negative_ns * 1e-9
            return "WARN", (f"hand stiffness or damping has a negative eigenvalue at "
                            f"{self.negative_instants} instants (first at {first:.3f} s)")
        if self.unstable_instants:
            first = self.first_unstable_ns * 1e-9
            return "WARN", (f"the full static stiffness (K_theta + G + K_g) is not positive on "
                            f"the lever at {self.unstable_instants} of {self.instants} "
                            f"instants (first at {first:.3f} s)")
        return "OK", f"{self.instants} frozen instants linearised"


def variant_table(terms: Variants) -> np.ndarray:
    """The (4, 11) table of ``/arm/impedance/variants`` (columns
    :data:`arm_pipeline.codecs.impedance.VARIANT_COLUMNS`) of an instant's variants."""
    return np.column_stack([terms.lever_stiffness, terms.natural_frequency,
                            terms.damping_ratio, terms.lowest_stiffness,
                            terms.lowest_omega_squared, terms.hand_stiffness_eigenvalues])
