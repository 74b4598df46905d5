"""A stage that republishes the joint kinematics unchanged on a topic of its own.

Used by tests/test_pipeline.py to show that a stage added through the pipeline description
alone (no edit to the batch or live modules) runs in both paths, by the steps of "Adding a
stage" in docs/architecture.md: its topic is not a pipeline topic, so the stage declares that
topic's contract itself (step 1); it is a ``SampleStage`` run by the generic node runner
(step 2); it has no kernels (step 3 does not apply) and no settings (step 4: its ``Config`` has
no field of ``stages.settings()``); appended last (step 5), it reads the per-sample kinematics
and counts every sample, which is what ``arm run`` follows.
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
