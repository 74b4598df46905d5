"""A stage with a paired input: the joint kinematics and the joint states of the same sample.

Used by tests/test_pipeline.py and tests/test_stage_pairing.py. Its output repeats the
kinematics with the positions taken from the paired joint states: the very bytes of the
kinematics when every sample was paired with its own stamp's joint states (the IK publishes
the same q on both), and an error when a sample was paired with another's.
"""

from __future__ import annotations

import numpy as np

from arm_pipeline import topics
from arm_pipeline.codecs import dynamics, kinematics
from arm_pipeline.errors import MessageContractError
from arm_pipeline.stage import SampleStage
from arm_pipeline.topics import TopicContract

TOPIC = "/test/paired"


class PairedStage(SampleStage):
    name = "paired"
    diagnostic_name = "paired: test stage"
    input_topic = topics.JOINT_KINEMATICS
    paired_inputs = (topics.JOINT_STATES,)
    output_topics = (TOPIC,)
    contracts = (TopicContract(TOPIC, "trajectory_msgs/msg/JointTrajectory", per_sample=True),)

    def decode(self, data: bytes):
        k = kinematics.decode(data)
        return k.stamp_ns, k

    def decode_paired(self, topic: str, data: bytes):
        values = dynamics.decode(data, topic)
        return values.stamp_ns, values

    def compute(self, stamp_ns: int, sample) -> list:
        k, parts = sample
        states = parts[topics.JOINT_STATES]
        if states.stamp_ns != stamp_ns or not np.array_equal(states.position, k.q):
            raise MessageContractError(f"paired the kinematics at {stamp_ns} ns with joint "
                                       f"states of {states.stamp_ns} ns")
        return [(TOPIC, kinematics.encode(kinematics.JointKinematics(
            stamp_ns, k.names, states.position, k.qd, k.qdd)))]
