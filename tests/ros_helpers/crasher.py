"""Test helper node: a ROS node that dies with exit code ``exit_code`` (default 3) after
``crash_after`` seconds (default 1.0), as a crashing pipeline stage would."""

import sys

import rclpy
from std_msgs.msg import String


def main() -> int:
    rclpy.init()
    node = rclpy.create_node("crasher")
    delay = node.declare_parameter("crash_after", 1.0).value
    code = node.declare_parameter("exit_code", 3).value
    pub = node.create_publisher(String, "/test/crasher", 10)
    done = []
    node.create_timer(delay, lambda: done.append(True))
    while not done:
        pub.publish(String(data="alive"))
        rclpy.spin_once(node, timeout_sec=0.05)
    print("crasher: crashing now", file=sys.stderr, flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
