"""Test helper process: prints the first N JointState messages it receives as JSON lines."""

import json
import sys

import rclpy
from sensor_msgs.msg import JointState


def main() -> int:
    wanted = int(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node("joint_state_listener")
    got: list[dict] = []

    def on_msg(msg: JointState) -> None:
        got.append({"stamp": msg.header.stamp.sec, "name": list(msg.name),
                    "position": list(msg.position), "velocity": list(msg.velocity)})

    node.create_subscription(JointState, "/test/joint_states", on_msg, 100)
    try:
        while rclpy.ok() and len(got) < wanted:
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    for item in got[:wanted]:
        print(json.dumps(item))
    return 0


if __name__ == "__main__":
    sys.exit(main())
