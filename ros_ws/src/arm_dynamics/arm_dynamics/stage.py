"""The dynamics stage: one ``/arm/joint_kinematics`` sample in; joint torques, muscle
activations and forces, reserve torques out (no rclpy). Thesis 3.4-3.5, SPEC section 7.

Per sample (the input's stamp): ``/arm/joint_torques`` (effort = c = M q̈ + h + g),
``/arm/muscle_activations`` (position = a, effort = F), ``/arm/reserve_torques`` (effort = the
reserves); decimated: ``/arm/muscles/markers`` coloured by activation (``marker_rate`` Hz of
sample time) and ``/diagnostics`` (reserves, QP status and iterations, torque residual,
counters). A sample whose joint names or count are wrong, whose values are not finite or
whose stamp does not increase publishes nothing but diagnostics ERROR. A QP failure is not an
error: the sample gets the reserve solution (a = 0, the torque from the reserves) and an
immediate diagnostics WARN saying so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arm_model.errors import ArmModelError
from arm_model.seat import seated_arm
from arm_pipeline import topics
from arm_pipeline.codecs import airframe, kinematics
from arm_pipeline.codecs.dynamics import encode_activations, encode_torques
from arm_pipeline.decimation import Decimator
from arm_pipeline.markers import encode_arm_markers
from arm_pipeline.stage import SampleStage, StageConfig

from .errors import DynamicsError
from .optimisation import (
    JOINTS,
    MUSCLES,
    RESERVE_FALLBACK,
    RESERVE_OPTIMAL_TORQUE,
    SOLVED,
    StaticOptimisation,
)

DIAGNOSTIC_NAME = "arm_dynamics: inverse dynamics and static optimisation"
#: A reserve above this [N m] makes the periodic report a WARN (the muscles fell short).
RESERVE_WARNING = 1e-3


@dataclass(frozen=True)
class DynamicsConfig(StageConfig):
    """Parameters of the dynamics stage (also the node's ROS parameters).

    Attributes:
        preset: Arm preset.
        side: The arm ("left" or "right"): the cockpit's side.
        trunk_pitch_deg: Seat-back recline of the trunk [deg] (the cockpit's): it turns
            gravity in the shoulder frame. ``arm run``/``arm process`` pass the cockpit's
            side and recline; the defaults are the collective cockpit's, as the IK's.
        muscle_weights: Diagonal of W (25 values, muscle order of the model; thesis eq. 3.58:
            all 1).
        reserve_optimal_torque: r0 [N m] of the reserve actuators: the penalty of a reserve
            torque r is ½ (r/r0)².
        marker_rate: Rate of the activation-coloured markers [Hz of sample time] (0: every
            sample; negative: none).
        airframe_acceleration: Pair every sample with its ``/airframe/acceleration`` message
            and solve it in the inertial field g − a (the cockpit's acceleration); ``arm
            run``/``arm process`` set it when the input has the airframe's motion. False: the
            cockpit stands still (the messages, if any, are ignored).
    """

    preset: str = "collective_pilot"
    side: str = "left"
    trunk_pitch_deg: float = 10.0
    muscle_weights: tuple = (1.0,) * MUSCLES
    reserve_optimal_torque: float = RESERVE_OPTIMAL_TORQUE
    marker_rate: float = 30.0
    airframe_acceleration: bool = False


class DynamicsStage(SampleStage):
    """Joint kinematics -> torques, activations, forces, reserves (module docstring)."""

    name = "arm_dynamics"
    diagnostic_name = DIAGNOSTIC_NAME
    input_topic = topics.JOINT_KINEMATICS
    optional_inputs = (topics.AIRFRAME_ACCELERATION,)
    output_topics = (topics.JOINT_TORQUES, topics.MUSCLE_ACTIVATIONS, topics.RESERVE_TORQUES,
                     topics.MARKERS)
    Config = DynamicsConfig
    errors = (DynamicsError, ArmModelError)

    def __init__(self, config: DynamicsConfig = DynamicsConfig()) -> None:
        super().__init__(config)
        self.model = seated_arm(config.preset, config.side, config.trunk_pitch_deg)
        self.optimisation = StaticOptimisation(self.model, np.asarray(config.muscle_weights),
                                               config.reserve_optimal_torque)
        self.joints = tuple(self.model.joint_names)
        self.muscles = tuple(self.model.muscle_names)
        self.hardware_id = f"{config.preset}/{config.side}"
        self._markers = Decimator.at_rate(config.marker_rate)
        self.max_reserve = np.zeros(JOINTS)
        self.reserve_samples = 0
        self.fallbacks = 0
        self.first_fallback_ns: int | None = None
        self.max_iterations = 0
        self.max_residual = 0.0
        self.last_exitflag = 0
        # compiled code and the QP workspace loaded before the node subscribes
        self.optimisation.solve_sample(np.zeros(JOINTS), np.zeros(JOINTS), np.zeros(JOINTS))
        self.optimisation.reset()

    def required_optional(self) -> tuple[str, ...]:
        return (topics.AIRFRAME_ACCELERATION,) if self.config.airframe_acceleration else ()

    def decode(self, data: bytes) -> tuple[int, kinematics.JointKinematics]:
        k = kinematics.decode_arm(data, self.joints)
        return k.stamp_ns, k

    def decode_paired(self, topic: str, data: bytes) -> tuple[int, np.ndarray]:
        """``(stamp_ns, a)``: the cockpit's acceleration [m/s²] (3,), world frame."""
        stamp, vertical = airframe.decode(data)
        return stamp, np.array([0.0, 0.0, vertical])

    def compute(self, stamp_ns: int, sample) -> list:
        if self.config.airframe_acceleration:
            k, parts = sample
            base = parts[topics.AIRFRAME_ACCELERATION]
        else:
            k, base = sample, None
        so = self.optimisation
        residual, _, iterations, flag, status = so.solve_sample(k.q, k.qd, k.qdd, base)
        self._account(stamp_ns, so.reserve, residual, iterations, flag, status)
        out = [(topics.JOINT_TORQUES, encode_torques(stamp_ns, self.joints, so.torque)),
               (topics.MUSCLE_ACTIVATIONS, encode_activations(stamp_ns, self.muscles,
                                                              so.activation, so.force)),
               (topics.RESERVE_TORQUES, encode_torques(stamp_ns, self.joints, so.reserve))]
        if self.config.marker_rate >= 0 and self._markers.take(stamp_ns):
            joints, chain = self.model.skeleton(k.q)
            out.append((topics.MARKERS, encode_arm_markers(
                stamp_ns, joints, chain, self.model.muscle_points(k.q), so.activation,
                low=0.0, high=1.0)))
        if status == RESERVE_FALLBACK:
            out.append((topics.DIAGNOSTICS, self.report()))
        return out

    def _account(self, stamp_ns: int, reserve: np.ndarray, residual: float, iterations: int,
                 flag: int, status: int) -> None:
        if status != SOLVED:  # the reserves are exactly zero otherwise
            np.maximum(self.max_reserve, np.abs(reserve), out=self.max_reserve)
            if np.abs(reserve).max() > RESERVE_WARNING:
                self.reserve_samples += 1
        if status == RESERVE_FALLBACK:
            self.fallbacks += 1
            if self.first_fallback_ns is None:
                self.first_fallback_ns = stamp_ns
        self.max_iterations = max(self.max_iterations, iterations)
        self.max_residual = max(self.max_residual, residual)
        self.last_exitflag = flag

    def values(self) -> dict[str, object]:
        return {**super().values(),
                "max_reserve_torque": float(self.max_reserve.max()),
                **{f"max_reserve_{j}": float(v) for j, v in zip(self.joints, self.max_reserve)},
                "samples_with_reserves": self.reserve_samples,
                "qp_failures": self.fallbacks, "qp_last_exitflag": self.last_exitflag,
                "qp_max_iterations": self.max_iterations,
                "max_torque_residual": self.max_residual}

    def status(self) -> tuple[str, str]:
        level, message = super().status()
        if level != "OK":
            return level, message
        if self.fallbacks:
            return "WARN", (f"QP failed on {self.fallbacks} samples (first at "
                            f"{self.first_fallback_ns * 1e-9:.3f} s): reserve solution "
                            "published for them")
        if self.reserve_samples:
            worst = int(np.argmax(self.max_reserve))
            return "WARN", (f"muscles fall short on {self.reserve_samples} samples: reserves "
                            f"up to {self.max_reserve[worst]:.3g} N m ({self.joints[worst]})")
        return "OK", "sharing the joint torques among the muscles"
