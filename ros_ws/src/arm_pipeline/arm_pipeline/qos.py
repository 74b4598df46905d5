"""The pipeline QoS: reliable, volatile, keep-last with a depth that holds a whole trace.

A stage slower than the replay falls behind but loses nothing: at 1 kHz a depth of 100 000
holds 100 s of samples, longer than the traces we replay; the player waits until every sample
is acknowledged before it exits. The same profile is recorded as the offered QoS of every
pipeline topic in batch and imported bags, so replaying a bag offers what a live run offered.
"""

from __future__ import annotations

from arm_rostools.bags.qos import dump_profiles, make_profile

#: KEEP_LAST depth of every pipeline topic, publishers and subscriptions alike.
PIPELINE_DEPTH = 100_000


def offered_profiles(depth: int = PIPELINE_DEPTH) -> str:
    """The ``offered_qos_profiles`` YAML (rosbag2 v9) recorded for a pipeline topic."""
    return dump_profiles([make_profile(depth=depth, reliability="reliable")])


def rclpy_profile(depth: int = PIPELINE_DEPTH):
    """The rclpy ``QoSProfile`` of a pipeline publisher or subscription."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(depth),
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
