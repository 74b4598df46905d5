"""Test helper node: publishes sensor_msgs/JointState carrying a per-run token until stopped.

ROS parameters: ``token`` (string, goes into header.frame_id), ``rate_hz`` (double, default
100). Message n (n = 0, 1, ...): header.stamp.sec = n, name = j0..j6,
position[i] = n + 0.125 i, velocity = [-n] * 7. Topic ``/test/joint_states`` (remappable).
"""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from sensor_msgs.msg import JointState


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("token_talker")
    token = node.declare_parameter("token", "").value
    rate = node.declare_parameter("rate_hz", 100.0).value
    pub = node.create_publisher(JointState, "/test/joint_states", 1000)
    count = 0

    def tick() -> None:
        nonlocal count
        msg = JointState()
        msg.header.stamp.sec = count
        msg.header.frame_id = token
        msg.name = [f"j{i}" for i in range(7)]
        msg.position = [count + 0.125 * i for i in range(7)]
        msg.velocity = [-float(count)] * 7
        pub.publish(msg)
        count += 1

    node.create_timer(1.0 / rate, tick)
    print(f"token_talker: token={token!r} rate_hz={rate}", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
