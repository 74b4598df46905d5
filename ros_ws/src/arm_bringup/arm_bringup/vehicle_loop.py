"""The collective-bounce loop closed over ROS topics (issue 21 item 5): the vehicle as a node
that takes the lever angle and publishes the cockpit's vertical acceleration, and the pilot as a
node that takes the acceleration and publishes the lever angle, on simulated time.

Topics (common_interfaces only):

* ``/vehicle/lever_angle`` (``sensor_msgs/JointState``, one joint ``collective``, φ [rad] in
  ``position``), published by the pilot;
* ``/vehicle/cockpit_acceleration`` (``geometry_msgs/AccelStamped``, frame ``cockpit``, a_z
  [m/s²] in ``accel.linear.z``), published by the vehicle;
* ``/clock`` (``rosgraph_msgs/Clock``), published by the pilot at each sample: the nodes run on
  simulated time, sample k at k·dt.

**Lockstep, so no sample of transport delay** (:mod:`arm_coupling.discrete`): the pilot
publishes φ_k and the clock for sample k; the vehicle answers a_z,k with the same stamp; only
then does the pilot step and publish φ_k+1. Each node calls the same step functions as
:meth:`arm_coupling.discrete.DiscreteLoop.batch`, so the topics carry the batch simulation's
numbers exactly. ``rate`` paces the samples against the wall clock (1: real time; inf: as fast
as the messages go); the numbers do not depend on it. The project's recorder can record the
loop beside the nodes (:func:`run_topic_loop`'s ``bag``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arm_coupling.discrete import DiscreteLoop

LEVER_TOPIC = "/vehicle/lever_angle"
ACCELERATION_TOPIC = "/vehicle/cockpit_acceleration"
#: Queue depth of the loop's topics: lockstep keeps at most one message in flight.
DEPTH = 10


def _stamp(k: int, dt: float):
    from builtin_interfaces.msg import Time

    ns = int(round(k * dt * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


@dataclass
class LoopRecord:
    """What the two nodes published: φ_k, a_z,k and their stamps [ns] (n,) each; and the wall
    time from the first sample to the last [s] (nan for a record read from a bag)."""

    lever_angle: np.ndarray
    acceleration: np.ndarray
    stamps_ns: np.ndarray
    wall_s: float = math.nan


def _nodes(loop: DiscreteLoop, samples: int, gust: float, rate: float, context):
    """The vehicle and pilot nodes in ``context`` (module docstring), and the record."""
    from geometry_msgs.msg import AccelStamped
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    qos = QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy.RELIABLE)
    record = LoopRecord(np.full(samples, np.nan), np.full(samples, np.nan),
                        np.zeros(samples, dtype=np.int64))

    class VehicleNode(Node):
        def __init__(self) -> None:
            super().__init__("vehicle", context=context)
            self.state = loop.initial_vehicle(gust)
            self.pub = self.create_publisher(AccelStamped, ACCELERATION_TOPIC, qos)
            self.create_subscription(JointState, LEVER_TOPIC, self.on_lever, qos)

        def on_lever(self, msg) -> None:
            a_z, self.state = loop.vehicle_step(self.state, msg.position[0])
            out = AccelStamped()
            out.header.stamp = msg.header.stamp
            out.header.frame_id = "cockpit"
            out.accel.linear.z = a_z
            self.pub.publish(out)

    class PilotNode(Node):
        def __init__(self) -> None:
            super().__init__("pilot", context=context)
            self.state = np.zeros(loop.pilot_states)
            self.k = 0
            self.start = None
            self.lever = self.create_publisher(JointState, LEVER_TOPIC, qos)
            self.clock = self.create_publisher(Clock, "/clock", qos)
            self.create_subscription(AccelStamped, ACCELERATION_TOPIC, self.on_acceleration,
                                     qos)

        @property
        def done(self) -> bool:
            return self.k >= samples

        def publish_sample(self) -> None:
            if self.start is None:
                self.start = time.monotonic()
            if math.isfinite(rate):
                wait = self.start + self.k * loop.dt / rate - time.monotonic()
                if wait > 0:
                    time.sleep(wait)
            stamp = _stamp(self.k, loop.dt)
            self.clock.publish(Clock(clock=stamp))
            msg = JointState(name=["collective"], position=[loop.pilot_output(self.state)])
            msg.header.stamp = stamp
            record.lever_angle[self.k] = msg.position[0]
            record.stamps_ns[self.k] = stamp.sec * 1_000_000_000 + stamp.nanosec
            self.lever.publish(msg)

        def on_acceleration(self, msg) -> None:
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            if stamp != record.stamps_ns[self.k]:
                raise RuntimeError(f"acceleration for {stamp} ns while at sample {self.k}")
            record.acceleration[self.k] = msg.accel.linear.z
            self.state = loop.pilot_step(self.state, msg.accel.linear.z)
            self.k += 1
            if not self.done:
                self.publish_sample()

    return VehicleNode(), PilotNode(), record


def read_loop_bag(bag: str | Path) -> LoopRecord:
    """The lever angles, accelerations and their header stamps a recorded loop holds, in
    order (the stamps are the lever messages').

    Raises:
        BagError: Not a readable bag.
        ValueError: The two topics do not hold the same stamps.
    """
    from geometry_msgs.msg import AccelStamped
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from arm_rostools.bags import BagReader

    reader = BagReader(bag)
    lever = [deserialize_message(m.data, JointState) for m in reader.messages([LEVER_TOPIC])]
    acc = [deserialize_message(m.data, AccelStamped)
           for m in reader.messages([ACCELERATION_TOPIC])]

    def ns(stamp) -> int:
        return stamp.sec * 1_000_000_000 + stamp.nanosec

    stamps = np.array([ns(m.header.stamp) for m in lever], dtype=np.int64)
    if not np.array_equal(stamps, [ns(m.header.stamp) for m in acc]):
        raise ValueError(f"{bag}: {LEVER_TOPIC} and {ACCELERATION_TOPIC} hold different "
                         "stamps")
    return LoopRecord(np.array([m.position[0] for m in lever]),
                      np.array([m.accel.linear.z for m in acc]), stamps)


def run_topic_loop(loop: DiscreteLoop, samples: int, gust: float = 0.01, *,
                   domain_id: int, rate: float = math.inf, timeout_s: float = 60.0,
                   bag: str | None = None, metadata: dict[str, str] | None = None
                   ) -> LoopRecord:
    """Close ``loop`` over topics for ``samples`` samples in ``domain_id``, both nodes spun by
    one executor in this process, in their own rclpy context; the record of what they
    published. With ``bag``, the project's recorder (:mod:`arm_rostools.record`) records the
    loop's two topics and ``/clock`` there, from the first sample on, with ``metadata`` as the
    bag's custom metadata. The caller sets the process's discovery (localhost, as every graph
    of the project: :func:`arm_rostools.ros_env.ros_environment`).

    Raises:
        TimeoutError: The nodes (and the recorder) did not discover each other, or the loop
            did not finish, within ``timeout_s``.
    """
    import threading

    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    vehicle = pilot = recorder = thread = None
    ex = SingleThreadedExecutor(context=ctx)
    try:
        vehicle, pilot, record = _nodes(loop, samples, gust, rate, ctx)
        ex.add_node(vehicle)
        ex.add_node(pilot)
        readers = 1
        if bag is not None:
            from arm_rostools.record.node import Recorder

            recorder = Recorder(bag, topics=[LEVER_TOPIC, ACCELERATION_TOPIC, "/clock"],
                                context=ctx, discovery_interval_s=0.02,
                                custom_metadata=metadata)
            thread = threading.Thread(target=recorder.run, name="loop-recorder", daemon=True)
            thread.start()
            readers = 2
        deadline = time.monotonic() + timeout_s
        # every reader matched before the first sample: nothing is lost
        while (pilot.lever.get_subscription_count() < readers
               or vehicle.pub.get_subscription_count() < readers
               or pilot.clock.get_subscription_count() < readers - 1):
            if time.monotonic() > deadline:
                raise TimeoutError("the vehicle and pilot nodes (and the recorder) did not "
                                   "discover each other")
            ex.spin_once(timeout_sec=0.05)
        pilot.publish_sample()
        while not pilot.done:
            if time.monotonic() > deadline:
                raise TimeoutError(f"the topic loop stopped at sample {pilot.k} of {samples}")
            ex.spin_once(timeout_sec=0.5)
        record.wall_s = time.monotonic() - pilot.start
        if recorder is not None:
            recorder.request_stop()
            thread.join(timeout=timeout_s)
        return record
    finally:
        ex.shutdown()
        for node in (vehicle, pilot):
            if node is not None:
                node.destroy_node()
        rclpy.try_shutdown(context=ctx)
