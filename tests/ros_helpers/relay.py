"""Test helper node: republishes /test/joint_states on /test/relayed with positions doubled.

The header (stamp, frame_id = the talker's token) and names are kept; velocity is dropped.
"""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from sensor_msgs.msg import JointState


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("relay")
    pub = node.create_publisher(JointState, "/test/relayed", 1000)

    def on_msg(msg: JointState) -> None:
        out = JointState()
        out.header = msg.header
        out.name = list(msg.name)
        out.position = [2.0 * p for p in msg.position]
        pub.publish(out)

    node.create_subscription(JointState, "/test/joint_states", on_msg, 1000)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
