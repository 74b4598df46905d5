"""A stage that republishes the joint kinematics unchanged on a topic of its own.

Used by tests/test_pipeline.py to show that a stage added through the pipeline description
alone (no edit to the batch or live modules) runs in both paths. Its topic is not a pipeline
topic, so the stage declares that topic's contract itself.
"""

from __future__ import annotations

from arm_pipeline import topics
from arm_pipeline.codecs import kinematics
from arm_pipeline.stage import SampleStage
from arm_pipeline.topics import TopicContract

TOPIC = "/test/passthrough"


class PassThroughStage(SampleStage):
    name = "passthrough"
    diagnostic_name = "passthrough: test stage"
    input_topic = topics.JOINT_KINEMATICS
    output_topics = (TOPIC,)
    contracts = (TopicContract(TOPIC, "trajectory_msgs/msg/JointTrajectory", per_sample=True),)

    def decode(self, data: bytes):
        k = kinematics.decode(data)
        return k.stamp_ns, k

    def compute(self, stamp_ns: int, sample: kinematics.JointKinematics) -> list:
        return [(TOPIC, kinematics.to_message(sample))]
