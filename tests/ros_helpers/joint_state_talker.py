"""Test helper process: publishes sensor_msgs/JointState with known values until stopped."""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from sensor_msgs.msg import JointState


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("joint_state_talker")
    pub = node.create_publisher(JointState, "/test/joint_states", 100)
    count = 0

    def tick() -> None:
        nonlocal count
        msg = JointState()
        msg.header.stamp.sec = count
        msg.name = [f"j{i}" for i in range(7)]
        msg.position = [count + 0.125 * i for i in range(7)]
        msg.velocity = [-float(count)] * 7
        pub.publish(msg)
        count += 1

    node.create_timer(0.01, tick)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
