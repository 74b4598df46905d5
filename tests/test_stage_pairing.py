"""Paired inputs of a stage (arm_pipeline.stage.SampleStage.offer): a sample is computed when
all its parts have arrived, whatever the interleaving of the topics, and a part that can never
be completed is discarded and counted."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from arm_pipeline import topics
from arm_pipeline.codecs import kinematics, wire
from arm_pipeline.errors import MessageContractError

HELPERS = Path(__file__).parent / "ros_helpers"
NAMES = tuple(f"j{k}" for k in range(7))


@pytest.fixture
def stage(monkeypatch):
    monkeypatch.syspath_prepend(str(HELPERS))
    from paired_stage import PairedStage

    return PairedStage.from_parameters()


def parts(i: int) -> tuple[bytes, bytes]:
    stamp = 1_000_000 * (i + 1)
    q = np.full(7, 0.01 * i)
    k = kinematics.encode(kinematics.JointKinematics(stamp, NAMES, q, q + 1, q + 2))
    s = wire.joint_state(stamp, topics.WORLD_FRAME, NAMES, q, q + 1)
    return k, s


def outputs(result):
    return [data for topic, data in result if topic != topics.DIAGNOSTICS]


@pytest.mark.parametrize("order", ["primary first", "paired first", "primary ahead",
                                   "paired ahead", "alternating"])
def test_every_interleaving_computes_the_same_samples_in_order(stage, order):
    n = 20
    msgs = [parts(i) for i in range(n)]
    k = [(topics.JOINT_KINEMATICS, m[0]) for m in msgs]
    s = [(topics.JOINT_STATES, m[1]) for m in msgs]
    if order == "primary first":
        feed = [x for pair in zip(k, s) for x in pair]
    elif order == "paired first":
        feed = [x for pair in zip(s, k) for x in pair]
    elif order == "primary ahead":
        feed = k[:7] + [x for pair in zip(s[:13], k[7:]) for x in pair] + s[13:]
    elif order == "paired ahead":
        feed = s + k
    else:
        feed = [x for i in range(0, n, 2) for x in (k[i], k[i + 1], s[i], s[i + 1])]
    got = []
    for topic, data in feed:
        got += outputs(stage.offer(topic, data))
    assert got == [m[0] for m in msgs]  # the kinematics' own bytes: each with its own states
    assert stage.stats.processed == n and stage.unpaired == 0 and stage.pending == 0


def test_a_part_that_cannot_be_completed_is_discarded_and_counted(stage):
    msgs = [parts(i) for i in range(6)]
    stage.offer(topics.JOINT_KINEMATICS, msgs[0][0])
    stage.offer(topics.JOINT_STATES, msgs[0][1])
    stage.offer(topics.JOINT_KINEMATICS, msgs[1][0])  # its states are lost
    stage.offer(topics.JOINT_STATES, msgs[2][1])      # and sample 2's kinematics
    for i in (3, 4):
        stage.offer(topics.JOINT_KINEMATICS, msgs[i][0])
        assert outputs(stage.offer(topics.JOINT_STATES, msgs[i][1]))
    assert stage.stats.processed == 3 and stage.unpaired == 2 and stage.pending == 0
    level, message = stage.status()
    assert level == "WARN" and "2 samples missing a part" in message
    assert stage.values()["samples_unpaired"] == 2


def test_wrong_topics_and_repeated_parts_are_refused(stage):
    k, s = parts(0)
    with pytest.raises(MessageContractError, match="does not read /arm/joint_torques"):
        stage.offer(topics.JOINT_TORQUES, s)
    stage.offer(topics.JOINT_STATES, s)
    with pytest.raises(MessageContractError, match="a second message"):
        stage.offer(topics.JOINT_STATES, s)


def test_a_single_input_stage_refuses_other_topics():
    from arm_dynamics.stage import DynamicsStage

    st = DynamicsStage()
    # its node subscribes to the optional airframe input too; without it configured, one
    # topic completes a sample and the airframe's messages are counted and left alone
    assert st.input_topics() == (topics.JOINT_KINEMATICS, topics.AIRFRAME_ACCELERATION)
    assert st.required_inputs() == (topics.JOINT_KINEMATICS,)
    with pytest.raises(MessageContractError, match="does not read"):
        st.offer(topics.JOINT_STATES, b"")
    from arm_pipeline.codecs import airframe

    assert st.offer(topics.AIRFRAME_ACCELERATION, airframe.encode(1_000_000, 0.5)) == []
    assert st.ignored == 1 and st.values()["messages_ignored"] == 1
