"""The subscription pump (arm_rostools.pump) and what uses it: the stage node's input backlog
and the recorder's batching. In-process nodes in a leased domain; no timing thresholds."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest
from conftest import ros_node

from arm_rostools.ros_env import DomainLease

pytestmark = pytest.mark.ros

HELPERS = Path(__file__).parent / "ros_helpers"


def _reliable(depth: int):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def _numbered(n: int) -> list[bytes]:
    """``n`` distinct serialized std_msgs/String messages."""
    from std_msgs.msg import String

    from arm_rostools.cdr import serialize

    return [serialize(String(data=f"message {i}")) for i in range(n)]


def _until(condition, spin, timeout: float = 30.0) -> bool:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        spin()
    return condition()


@pytest.mark.parametrize("batch_interval_s", [0.0, 0.02], ids=["per-message", "batched"])
def test_every_message_in_order_and_the_executor_keeps_its_timers(monkeypatch,
                                                                   batch_interval_s):
    from std_msgs.msg import String

    from arm_rostools.drain import drain
    from arm_rostools.pump import SubscriptionPump

    n = 300
    payloads = _numbered(n)
    with DomainLease() as lease, ros_node(lease.domain_id, monkeypatch) as (node, ex):
        got: list[bytes] = []
        via_executor: list[bytes] = []
        sub = node.create_subscription(String, "/pump/test", via_executor.append,
                                       _reliable(n), raw=True)
        pub = node.create_publisher(String, "/pump/test", _reliable(n))
        ticks = []
        node.create_timer(0.01, lambda: ticks.append(1))
        pump = SubscriptionPump(ex, node.context, service_period_s=0.02,
                                batch_interval_s=batch_interval_s)
        pump.add(sub, lambda: drain(sub, got.append, True, 1000))
        assert _until(lambda: pub.get_subscription_count() == 1, lambda: pump.spin_once(0.05))

        def publish():
            for data in payloads:
                pub.publish(data)
                time.sleep(0.0005)

        sender = threading.Thread(target=publish)
        start = time.monotonic()
        sender.start()
        assert _until(lambda: len(got) + len(via_executor) == n, lambda: pump.spin_once(0.05))
        elapsed = time.monotonic() - start
        sender.join()
        # each message once, in order, whichever path took it (the executor's turn may take
        # one of the pumped subscription's messages too: its callback drains nothing else)
        assert sorted(got + via_executor, key=payloads.index) == payloads
        assert got == [p for p in payloads if p in got]
        assert ticks, "the executor's timer did not run"
        assert 0 < pump.wakeups <= n
        if batch_interval_s:
            # at most one wake-up per interval, whatever the machine's speed
            assert pump.wakeups <= elapsed / batch_interval_s + 1


def test_without_subscriptions_the_executor_waits_and_a_destroyed_one_is_dropped(monkeypatch):
    from std_msgs.msg import String

    from arm_rostools.drain import drain
    from arm_rostools.pump import SubscriptionPump

    with DomainLease() as lease, ros_node(lease.domain_id, monkeypatch) as (node, ex):
        ticks = []
        node.create_timer(0.01, lambda: ticks.append(1))
        pump = SubscriptionPump(ex, node.context)
        assert _until(lambda: len(ticks) >= 3, lambda: pump.spin_once(0.05))
        sub = node.create_subscription(String, "/pump/gone", lambda m: None, _reliable(10),
                                       raw=True)
        pump.add(sub, lambda: drain(sub, lambda d: None, True, 10))
        assert pump.spin_once(0.01) == 0
        node.destroy_subscription(sub)
        assert pump.spin_once(0.01) == 0  # no InvalidHandle: the entry is gone
        assert pump._entries == []


def test_the_executor_s_turn_may_remove_the_last_subscription(monkeypatch):
    """A guard condition served in the executor's turn removes and destroys the pump's only
    subscription, as the live view's reconcile does when its last client leaves: spin_once
    carries on with the executor alone (no 'wait set is empty' RCLError) and keeps serving
    it. Before the fix the pump went on to wait on an empty rcl wait set."""
    from std_msgs.msg import String

    from arm_rostools.drain import drain
    from arm_rostools.pump import SubscriptionPump

    with DomainLease() as lease, ros_node(lease.domain_id, monkeypatch) as (node, ex):
        pump = SubscriptionPump(ex, node.context, service_period_s=0.0)
        sub = node.create_subscription(String, "/pump/last", lambda m: None, _reliable(10),
                                       raw=True)
        pump.add(sub, lambda: drain(sub, lambda d: None, True, 10))
        removed = []

        def leave() -> None:
            pump.remove(sub)
            node.destroy_subscription(sub)
            removed.append(1)

        guard = node.create_guard_condition(leave)
        guard.trigger()
        ticks = []
        node.create_timer(0.01, lambda: ticks.append(1))
        assert _until(lambda: removed and len(ticks) >= 3, lambda: pump.spin_once(0.05))
        assert pump._entries == []


def test_stage_node_keeps_the_middleware_queue_short_and_the_order(monkeypatch):
    """take_input moves everything queued in the middleware to the node's backlog, processes
    in order, and a message the executor hands over joins the end of the backlog."""
    import numpy as np
    from trajectory_msgs.msg import JointTrajectory

    from arm_pipeline import qos, topics
    from arm_pipeline.codecs import kinematics
    from arm_pipeline.node import StageNode

    monkeypatch.syspath_prepend(str(HELPERS))
    from passthrough_stage import TOPIC, PassThroughStage

    names = tuple(f"j{k}" for k in range(7))
    payloads = [kinematics.encode(kinematics.JointKinematics(
        1_000_000 * (i + 1), names, np.full(7, i * 0.1), np.zeros(7), np.zeros(7)))
        for i in range(40)]
    with DomainLease() as lease, ros_node(lease.domain_id, monkeypatch) as (helper, ex):
        node = StageNode(PassThroughStage, context=helper.context)
        ex.add_node(node)
        try:
            out: list[bytes] = []
            helper.create_subscription(JointTrajectory, TOPIC, out.append,
                                       qos.rclpy_profile(1000), raw=True)
            pub = helper.create_publisher(JointTrajectory, topics.JOINT_KINEMATICS,
                                          qos.rclpy_profile(1000))
            seen: list[bytes] = []
            process = node._process
            node._process = lambda topic, data: (seen.append(data), process(topic, data))
            assert _until(lambda: pub.get_subscription_count() == 1 and
                          node.pubs[TOPIC].get_subscription_count() == 1,
                          lambda: ex.spin_once(timeout_sec=0.05))
            for data in payloads[:30]:
                pub.publish(data)
            assert _until(lambda: node.take_input(0) == 0 and len(node.backlog) == 30,
                          lambda: time.sleep(0.01))
            assert node.take_input(limit=5) == 5
            assert len(node.backlog) == 25
            node._on_input(node._queuers[0], payloads[30])  # the executor's: after the backlog
            for data in payloads[31:]:
                pub.publish(data)
            assert _until(lambda: len(seen) == len(payloads),
                          lambda: node.take_input() or time.sleep(0.01))
            assert seen == payloads
            assert not node.backlog
            assert _until(lambda: len(out) == len(payloads),
                          lambda: ex.spin_once(timeout_sec=0.05))
            assert out == payloads  # passed through unchanged, in order
        finally:
            ex.remove_node(node)
            node.destroy_node()


@pytest.mark.parametrize("reliable,sim_time,batching", [
    (True, False, True), (False, False, False), (True, True, False)],
    ids=["reliable", "best-effort", "sim-time"])
def test_recorder_batches_only_what_cannot_overflow(monkeypatch, tmp_path, reliable, sim_time,
                                                    batching):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    from arm_rostools.record import Recorder

    with DomainLease() as lease, ros_node(lease.domain_id, monkeypatch) as (helper, ex):
        helper.create_publisher(String, "/pump/recorded", QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE if reliable
            else ReliabilityPolicy.BEST_EFFORT))
        recorder = Recorder(str(tmp_path / "bag"), topics=["/pump/recorded"],
                            use_sim_time=sim_time, context=helper.context)
        try:
            assert _until(lambda: "/pump/recorded" in recorder.counts,
                          lambda: (time.sleep(0.05), recorder._discover()))
            assert recorder.batching is batching
        finally:
            recorder.close()
