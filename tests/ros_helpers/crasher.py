"""Test helper node: a ROS node that dies with exit code ``exit_code`` (default 3) after
``crash_after`` seconds (default 1.0), as a crashing pipeline stage would.

With ``trigger_topic`` (and ``trigger_type``, default ``std_msgs/msg/String``) the
``crash_after`` seconds count from the first message received there instead of from the
start, so a test can make the crash follow an event (another node running, the test being
ready) rather than race against process start-up and discovery on a loaded machine.
Publishes ``"alive"`` on ``/test/crasher`` every 50 ms until it crashes.
"""

import importlib
import sys

import rclpy
from std_msgs.msg import String


def main() -> int:
    rclpy.init()
    node = rclpy.create_node("crasher")
    delay = node.declare_parameter("crash_after", 1.0).value
    code = node.declare_parameter("exit_code", 3).value
    trigger = node.declare_parameter("trigger_topic", "").value
    trigger_type = node.declare_parameter("trigger_type", "std_msgs/msg/String").value
    pub = node.create_publisher(String, "/test/crasher", 10)
    done = []
    timers = []

    def arm(_msg=None) -> None:
        if timers or done:
            return
        if delay <= 0:
            done.append(True)
        else:
            timers.append(node.create_timer(delay, lambda: done.append(True)))

    if trigger:
        pkg, kind, name = trigger_type.split("/")
        cls = getattr(importlib.import_module(f"{pkg}.{kind}"), name)
        node.create_subscription(cls, trigger, arm, 10)
    else:
        arm()
    while not done:
        pub.publish(String(data="alive"))
        rclpy.spin_once(node, timeout_sec=0.05)
    print("crasher: crashing now", file=sys.stderr, flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
