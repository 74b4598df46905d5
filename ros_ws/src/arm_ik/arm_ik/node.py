"""The IK node: ``/inceptor/collective`` in; joint states, joint kinematics, markers and
diagnostics out (SPEC sections 6, 10). A thin adapter around :class:`arm_ik.stage.IKStage`.

Parameters: ``preset`` (collective_pilot), ``side`` ("" = the cockpit's; a mismatch is an
error), ``cockpit`` (collective), ``sample_rate`` [Hz] of the input (0 = from the first two
stamps; drops are counted against it), ``w_q``, ``w_qd``, ``w_qdd`` (IK weights, thesis eqs.
3.14, 3.22, 3.27), ``marker_rate`` [Hz of sample time],
``queue_depth`` (reliable KEEP_LAST depth of every pipeline topic, large enough that the
player never overruns a slower stage unnoticed).

On an unsolvable sample (unreachable grip, lever jump, Newton failure) it publishes
diagnostics ERROR with the reason, publishes nothing else for that sample, logs the error and
exits with status 1 so a launcher stops the graph and names this node.
"""

from __future__ import annotations

import sys

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from arm_model.errors import ArmModelError

from . import stage as st
from .errors import IKError
from .messages import ns_from_stamp
from .solver import IKWeights

INPUT_TOPIC = "/inceptor/collective"


def pipeline_qos(depth: int) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE)


class IKNode(Node):
    def __init__(self) -> None:
        super().__init__("arm_ik")
        preset = self.declare_parameter("preset", "collective_pilot").value
        side = self.declare_parameter("side", "").value
        cockpit = self.declare_parameter("cockpit", "collective").value
        sample_rate = float(self.declare_parameter("sample_rate", 0.0).value)
        defaults = IKWeights()
        weights = IKWeights(w_q=self.declare_parameter("w_q", defaults.w_q).value,
                            w_qd=self.declare_parameter("w_qd", defaults.w_qd).value,
                            w_qdd=self.declare_parameter("w_qdd", defaults.w_qdd).value)
        marker_rate = float(self.declare_parameter("marker_rate", 30.0).value)
        depth = int(self.declare_parameter("queue_depth", 100000).value)
        self.stage = st.IKStage(preset, cockpit, weights,
                                marker_period=1.0 / marker_rate if marker_rate > 0 else 0.0,
                                side=side, sample_rate=sample_rate)
        qos = pipeline_qos(depth)
        self.pubs = {
            st.TOPIC_JOINT_STATES: self.create_publisher(JointState, st.TOPIC_JOINT_STATES, qos),
            st.TOPIC_KINEMATICS: self.create_publisher(JointTrajectory, st.TOPIC_KINEMATICS, qos),
            st.TOPIC_MARKERS: self.create_publisher(MarkerArray, st.TOPIC_MARKERS, qos),
            st.TOPIC_DIAGNOSTICS: self.create_publisher(DiagnosticArray, st.TOPIC_DIAGNOSTICS, qos),
        }
        self.sent = {topic: 0 for topic in self.pubs}
        self.failed: Exception | None = None
        self._reported = 0
        self.create_timer(self.PROGRESS_PERIOD, self.report_progress)
        self.sub = self.create_subscription(JointTrajectory, INPUT_TOPIC, self.on_collective, qos)
        self.get_logger().info(f"IK ready: {self.stage.hardware_id}, queue depth {depth}")

    #: Messages taken per executor wake-up: rclpy's per-message executor round trip (about
    #: 0.4 ms) would otherwise cost a third of the IK's own time per sample.
    DRAIN_BATCH = 256

    #: Wall-time period of the progress report on /diagnostics [s].
    PROGRESS_PERIOD = 0.25

    def on_collective(self, msg: JointTrajectory) -> None:
        """Solve the message, then the ones already queued behind it (in order)."""
        self.solve(msg)
        with self.sub.handle:
            take = self.sub.handle.take_message
            for _ in range(self.DRAIN_BATCH - 1):
                if self.failed is not None:
                    return
                item = take(JointTrajectory, False)
                if item is None:
                    return
                self.solve(item[0])

    def report_progress(self) -> None:
        """Diagnostics whenever samples were solved since the last report (wall-clock timer),
        besides the ones at sample-time intervals: a supervisor (`arm run`) follows the
        progress from them instead of subscribing to the 1 kHz outputs."""
        solved = self.stage.stats.solved
        if self.failed is None and solved != self._reported:
            self._reported = solved
            self.pubs[st.TOPIC_DIAGNOSTICS].publish(
                self.stage.report(self.stage.last_stamp_ns or 0))
            self.sent[st.TOPIC_DIAGNOSTICS] += 1

    def solve(self, msg: JointTrajectory) -> None:
        if self.failed is not None:
            return
        stamp = ns_from_stamp(msg.header.stamp)
        try:
            point = msg.points[0]
            angle, rate, acc = point.positions[0], point.velocities[0], point.accelerations[0]
            outputs = self.stage.process(stamp, angle, rate, acc)
        except (IKError, ArmModelError, IndexError) as exc:
            self.failed = exc
            self.pubs[st.TOPIC_DIAGNOSTICS].publish(self.stage.error_report(stamp, exc))
            self.get_logger().error(f"sample at {stamp * 1e-9:.6f} s: {exc}")
            return
        for topic, out in outputs:
            self.pubs[topic].publish(out)
            self.sent[topic] += 1

    def summary(self) -> str:
        s = self.stage.stats
        return (f"received {s.received}, solved {s.solved}, dropped {s.drops}; sent "
                + ", ".join(f"{t} {n}" for t, n in self.sent.items()))


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args)
    node = None
    status = 0
    try:
        try:
            node = IKNode()
        except (IKError, ArmModelError) as exc:  # bad parameters: one line, no traceback
            print(f"arm_ik: error: {exc}", file=sys.stderr)
            return 2
        while rclpy.ok() and node.failed is None:
            rclpy.spin_once(node, timeout_sec=0.1)
        if node.failed is not None:
            status = 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if node.context.ok():  # after SIGINT the context is already shut down
                for pub in node.pubs.values():
                    pub.wait_for_all_acked(Duration(seconds=2.0))
            print(f"arm_ik: {node.summary()}", flush=True)
            node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == "__main__":
    sys.exit(main())
