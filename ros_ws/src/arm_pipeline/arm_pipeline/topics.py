"""Topic names of the pipeline and the message type each carries (SPEC section 10).

This is the only place the names are spelled. ``per_sample`` topics carry one message per
input sample (a run that records fewer than the input has lost samples); the others are
decimated (markers, diagnostics).
"""

from __future__ import annotations

from dataclasses import dataclass

#: Frame id of the cockpit (world) frame in every message (REP 103: x forward, y left, z up).
WORLD_FRAME = "cockpit"

CLOCK = "/clock"
COLLECTIVE = "/inceptor/collective"
#: The airframe's vertical acceleration at the cockpit, one message per input sample when the
#: log has the airframe's displacement (an optional input: :mod:`arm_pipeline.codecs.airframe`).
AIRFRAME_ACCELERATION = "/airframe/acceleration"
JOINT_STATES = "/arm/joint_states"
JOINT_KINEMATICS = "/arm/joint_kinematics"
JOINT_TORQUES = "/arm/joint_torques"
MUSCLE_ACTIVATIONS = "/arm/muscle_activations"
RESERVE_TORQUES = "/arm/reserve_torques"
IMPEDANCE_STIFFNESS = "/arm/impedance/stiffness"
IMPEDANCE_DAMPING = "/arm/impedance/damping"
IMPEDANCE_LEVER = "/arm/impedance/lever"
IMPEDANCE_VARIANTS = "/arm/impedance/variants"
MARKERS = "/arm/muscles/markers"
DIAGNOSTICS = "/diagnostics"


@dataclass(frozen=True)
class TopicContract:
    """A pipeline topic: its name, its ``pkg/msg/Type`` and whether it is one per sample."""

    name: str
    type_name: str
    per_sample: bool


CONTRACTS: dict[str, TopicContract] = {c.name: c for c in (
    TopicContract(COLLECTIVE, "trajectory_msgs/msg/JointTrajectory", True),
    # one per sample when the input has it, absent otherwise: not in the per-sample check
    TopicContract(AIRFRAME_ACCELERATION, "geometry_msgs/msg/AccelStamped", False),
    TopicContract(JOINT_STATES, "sensor_msgs/msg/JointState", True),
    TopicContract(JOINT_KINEMATICS, "trajectory_msgs/msg/JointTrajectory", True),
    TopicContract(JOINT_TORQUES, "sensor_msgs/msg/JointState", True),
    TopicContract(MUSCLE_ACTIVATIONS, "sensor_msgs/msg/JointState", True),
    TopicContract(RESERVE_TORQUES, "sensor_msgs/msg/JointState", True),
    # at the frozen instants (and optionally every N samples), not per sample
    TopicContract(IMPEDANCE_STIFFNESS, "std_msgs/msg/Float64MultiArray", False),
    TopicContract(IMPEDANCE_DAMPING, "std_msgs/msg/Float64MultiArray", False),
    TopicContract(IMPEDANCE_LEVER, "sensor_msgs/msg/JointState", False),
    TopicContract(IMPEDANCE_VARIANTS, "std_msgs/msg/Float64MultiArray", False),
    TopicContract(MARKERS, "visualization_msgs/msg/MarkerArray", False),
    TopicContract(DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray", False),
)}


def contract(topic: str) -> TopicContract:
    """The contract of a pipeline topic (KeyError names the topic when there is none)."""
    try:
        return CONTRACTS[topic]
    except KeyError:
        raise KeyError(f"'{topic}' is not a pipeline topic (known: {', '.join(CONTRACTS)})") \
            from None
