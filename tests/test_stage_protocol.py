"""The stage protocol's pieces (arm_pipeline.stage, arm_pipeline.decimation): stamps before
values (stamp_of, due: a sample that is not computed is not decoded), the pairing by stamp in
any interleaving, the sample-time decimator, and the one joint-name check the stages after the
IK share."""

from __future__ import annotations

import numpy as np
import pytest

from arm_pipeline import topics
from arm_pipeline.codecs import kinematics, wire
from arm_pipeline.decimation import Decimator
from arm_pipeline.errors import MessageContractError, StageConfigError
from arm_pipeline.stage import SampleStage, StageConfig
from arm_pipeline.topics import TopicContract

NAMES = tuple(f"j{k}" for k in range(7))
OUT = "/test/protocol"


def parts(i: int) -> tuple[bytes, bytes]:
    """Kinematics and joint states of sample i (stamp (i + 1) ms, q = 0.01 i)."""
    stamp = 1_000_000 * (i + 1)
    q = np.full(7, 0.01 * i)
    k = kinematics.encode(kinematics.JointKinematics(stamp, NAMES, q, q + 1, q + 2))
    return k, wire.joint_state(stamp, topics.WORLD_FRAME, NAMES, q, q + 1)


class EveryThird(SampleStage):
    """Kinematics paired with joint states; computes every third sample; counts its decodes."""

    name = "every_third"
    diagnostic_name = "every_third: test stage"
    input_topic = topics.JOINT_KINEMATICS
    paired_inputs = (topics.JOINT_STATES,)
    output_topics = (OUT,)
    contracts = (TopicContract(OUT, "trajectory_msgs/msg/JointTrajectory", False),)

    def __init__(self, config: StageConfig = StageConfig()) -> None:
        super().__init__(config)
        self.decoded: list[tuple[str, int]] = []
        self.index = 0

    def due(self, stamp_ns: int) -> bool:
        index, self.index = self.index, self.index + 1
        return index % 3 == 0

    def decode(self, data: bytes):
        k = kinematics.decode(data, NAMES)
        self.decoded.append((self.input_topic, k.stamp_ns))
        return k.stamp_ns, k

    def decode_paired(self, topic: str, data: bytes):
        stamp, values = wire.JointStateLayout(topics.WORLD_FRAME, NAMES, (7, 7, 0)).read(data)
        self.decoded.append((topic, stamp))
        return stamp, values[0]

    def compute(self, stamp_ns: int, sample) -> list:
        k, paired = sample
        if not np.array_equal(paired[topics.JOINT_STATES], k.q):
            raise MessageContractError(f"sample {stamp_ns} paired with another's states")
        return [(OUT, kinematics.encode(k))]


def interleaving(rng: np.random.Generator, n: int) -> list[tuple[str, bytes]]:
    """The messages of n samples on both topics, each topic in stamp order, merged at random."""
    msgs = [parts(i) for i in range(n)]
    queues = {topics.JOINT_KINEMATICS: [m[0] for m in msgs],
              topics.JOINT_STATES: [m[1] for m in msgs]}
    feed = []
    while any(queues.values()):
        topic = rng.choice([t for t, q in queues.items() if q])
        feed.append((topic, queues[topic].pop(0)))
    return feed


@pytest.mark.parametrize("seed", range(8))
def test_pairing_by_stamp_computes_the_due_samples_in_any_interleaving(seed):
    n = 30
    stage = EveryThird()
    got = []
    for topic, data in interleaving(np.random.default_rng(seed), n):
        got += [d for t, d in stage.offer(topic, data) if t == OUT]
    assert got == [parts(i)[0] for i in range(0, n, 3)]
    assert stage.stats.received == stage.stats.processed == n
    assert stage.unpaired == 0 and stage.pending == 0
    # only the computed samples are decoded, and the first one (whose contract is checked)
    stamps = {1_000_000 * (i + 1) for i in range(0, n, 3)}
    assert sorted(stage.decoded) == sorted((t, s) for s in stamps
                                           for t in (topics.JOINT_KINEMATICS,
                                                     topics.JOINT_STATES))


def test_the_first_sample_is_decoded_even_when_it_is_not_due():
    class SkipsTheFirst(EveryThird):
        def due(self, stamp_ns: int) -> bool:
            return stamp_ns != 1_000_000

    stage = SkipsTheFirst()
    k, s = parts(0)
    assert stage.offer(topics.JOINT_KINEMATICS, k) == []
    out = stage.offer(topics.JOINT_STATES, s)
    assert [t for t, _ in out] == [topics.DIAGNOSTICS]  # counted, reported, not computed
    assert stage.decoded == [(topics.JOINT_KINEMATICS, 1_000_000),
                             (topics.JOINT_STATES, 1_000_000)]
    # a sample that does not decode fails at the first sample, not at the first due one
    fresh = SkipsTheFirst()
    fresh.offer(topics.JOINT_STATES, s)
    with pytest.raises(MessageContractError):
        fresh.offer(topics.JOINT_KINEMATICS, k[:12] + b"\x01\x02")


def test_a_decoded_stamp_must_be_the_header_s():
    class Shifted(EveryThird):
        def decode(self, data: bytes):
            stamp, k = super().decode(data)
            return stamp + 1, k

    stage = Shifted()
    k, s = parts(0)
    stage.offer(topics.JOINT_STATES, s)
    with pytest.raises(MessageContractError, match="decodes to the stamp 1000001 ns, its header "
                                                   "says 1000000 ns"):
        stage.offer(topics.JOINT_KINEMATICS, k)


def test_an_input_without_a_header_needs_its_own_stamp_of():
    plain = TopicContract("/test/plain", "std_msgs/msg/Float64MultiArray", True)

    class Headerless(SampleStage):
        name = "headerless"
        diagnostic_name = "headerless: test stage"
        input_topic = plain.name
        output_topics = ()
        contracts = (plain,)

        def decode(self, data: bytes):
            return 0, data

        def compute(self, stamp_ns: int, sample) -> list:
            return []

    with pytest.raises(StageConfigError, match="no std_msgs/Header"):
        Headerless(StageConfig())

    class Stamped(Headerless):
        def stamp_of(self, topic: str, data: bytes) -> int:
            return 0

    assert Stamped(StageConfig()).input_topics() == ("/test/plain",)


def test_process_is_the_offer_of_the_input_topic():
    from arm_dynamics.stage import DynamicsStage

    a, b = DynamicsStage(), DynamicsStage()
    names = a.joints
    q = np.radians([-30.0, 88.0, -20.0, -30.0, 50.0, 20.0, 0.0])
    for i in range(3):
        data = kinematics.encode(kinematics.JointKinematics((i + 1) * 10**6, names, q, 0 * q,
                                                            0 * q))
        assert a.process(data) == b.offer(topics.JOINT_KINEMATICS, data)
    assert a.stats == b.stats


# -- the decimator -----------------------------------------------------------------------------
def picked(decimator: Decimator, stamps) -> list[int]:
    return [int(s) for s in stamps if decimator.take(int(s))]


def test_the_decimator_picks_every_34th_sample_at_30_hz_of_1_khz():
    # T = 33 333 333 ns: after a pick at t, the first stamp >= t + T is t + 34 ms
    stamps = np.arange(0, 1000) * 1_000_000
    assert picked(Decimator.at_rate(30.0), stamps) == list(stamps[::34])
    assert Decimator.at_rate(30.0).period_ns == 33_333_333


def test_the_decimator_restarts_its_period_after_a_gap_and_zero_takes_every_sample():
    stamps = [0, 10, 20, 95, 100, 105, 110, 130]
    # T = 25: 0 picked; next >= 25 is 95 (the gap); then >= 120 is 130
    assert picked(Decimator(25), stamps) == [0, 95, 130]
    assert picked(Decimator(0), stamps) == stamps
    assert picked(Decimator.at_rate(0.0), stamps) == stamps
    assert picked(Decimator.at_rate(-1.0), stamps) == stamps


def test_the_decimator_is_the_stages_old_marker_rule():
    """The rule the IK and dynamics stages and the base's diagnostics each wrote inline:
    ``next is None or stamp >= next``, then ``next = stamp + period``."""
    rng = np.random.default_rng(3)
    stamps = np.cumsum(rng.integers(1, 5_000_000, 2000))
    for period in (0, 1_000_000, 33_333_333, 1_000_000_000):
        expected, nxt = [], None
        for s in stamps:
            if nxt is None or s >= nxt:
                expected.append(int(s))
                nxt = int(s) + period
        assert picked(Decimator(period), stamps) == expected


# -- the joint-name check ----------------------------------------------------------------------
def test_both_stages_after_the_ik_refuse_another_arm_s_joints_with_one_message():
    from arm_dynamics.stage import DynamicsStage
    from arm_impedance.stage import ImpedanceStage

    dynamics, impedance = DynamicsStage(), ImpedanceStage()
    assert dynamics.joints == impedance.joints
    q = np.zeros(7)
    renamed = kinematics.encode(kinematics.JointKinematics(
        10**6, tuple(n + "_x" for n in dynamics.joints), q, q, q))
    messages = set()
    for stage in (dynamics, impedance):
        with pytest.raises(MessageContractError, match="are not the arm's 7 joints") as caught:
            stage.decode(renamed)
        messages.add(str(caught.value))
    assert len(messages) == 1
    reordered = kinematics.encode(kinematics.JointKinematics(
        10**6, dynamics.joints[::-1], q, q, q))
    with pytest.raises(MessageContractError, match="are not the arm's"):
        kinematics.decode_arm(reordered, dynamics.joints)
    k = kinematics.decode_arm(kinematics.encode(kinematics.JointKinematics(
        10**6, dynamics.joints, q + 1, q, q)), dynamics.joints)
    assert k.names == dynamics.joints and np.array_equal(k.q, q + 1)
