"""Recorder benchmark: sustained messages/s with zero loss, against baselines in the same run.

A publisher process sends N numbered sensor_msgs/JointState (7 joints, as the pipeline's
/arm/joint_states) as fast as reliable delivery allows (publisher history N, so reliable flow
control throttles it to the receiver instead of dropping). Measured at the receiver, from
its first to its last message:

  baseline A a plain rclpy raw subscription (KEEP_ALL, reliable, SingleThreadedExecutor, one
             callback per message) that only records the receive time
  baseline B the same, taking the already-queued messages inside the callback
             (:func:`arm_rostools.drain.drain`, the recorder's receive path), without writing
  recorder   ``python -m arm_rostools.record`` writing the bag (SIGINT at the end), checked:
             all N present, numbered 0..N-1, bag verifies
  writer     BagWriter.write alone, in this process (no ROS), for the storage cost

Usage: python bench/bench_recorder.py [--n 20000] [--rate 0]  (rate 0 = as fast as possible)
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

PUBLISHER = textwrap.dedent("""
    import sys, time
    import rclpy
    from rclpy.duration import Duration
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    n, rate = int(sys.argv[1]), float(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("bench_publisher")
    pub = node.create_publisher(JointState, "/bench/joint_states",
                                QoSProfile(depth=n, reliability=ReliabilityPolicy.RELIABLE))
    while pub.get_subscription_count() < 1:
        time.sleep(0.01)
    time.sleep(0.5)
    msg = JointState(name=[f"joint_{k}" for k in range(7)], position=[0.0] * 7,
                     velocity=[0.0] * 7, effort=[0.0] * 7)
    t0 = time.monotonic(); nxt = t0
    for i in range(n):
        msg.header.stamp.sec = i
        msg.position = [i + 0.1 * k for k in range(7)]
        pub.publish(msg)
        if rate > 0:
            nxt += 1.0 / rate
            d = nxt - time.monotonic()
            if d > 0:
                time.sleep(d)
    pub.wait_for_all_acked(Duration(seconds=120))
    print(time.monotonic() - t0, flush=True)
    node.destroy_node(); rclpy.shutdown()
""")

BASELINE = textwrap.dedent("""
    import json, sys, time
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
    from sensor_msgs.msg import JointState
    from arm_rostools.drain import drain as take_queued
    n, drain = int(sys.argv[1]), sys.argv[2] == "drain"
    rclpy.init()
    node = rclpy.create_node("bench_baseline")
    got = []
    holder = []
    def stamp(data, info):
        got.append(info["received_timestamp"])
    def on_msg(data, info):
        stamp(data, info)
        if drain:  # the recorder's receive path: take what is queued, without writing
            take_queued(holder[0], stamp, True, 255, with_info=True)
    holder.append(node.create_subscription(
        JointState, "/bench/joint_states", on_msg,
        QoSProfile(depth=1, history=HistoryPolicy.KEEP_ALL,
                   reliability=ReliabilityPolicy.RELIABLE), raw=True))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    print("ready", flush=True)
    deadline = time.monotonic() + 300
    while len(got) < n and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    print(json.dumps({"count": len(got), "first": got[0] if got else 0,
                      "last": got[-1] if got else 0}), flush=True)
""")


def rate(count: int, first_ns: int, last_ns: int) -> float:
    return (count - 1) / ((last_ns - first_ns) / 1e9) if count > 1 and last_ns > first_ns else 0.0


def publish(env, n: int, pub_rate: float) -> float:
    out = subprocess.run([sys.executable, "-c", PUBLISHER, str(n), str(pub_rate)], env=env,
                         capture_output=True, text=True, timeout=600, check=True)
    return float(out.stdout.strip())


def bench_baseline(env, n: int, pub_rate: float, mode: str) -> dict:
    proc = subprocess.Popen([sys.executable, "-c", BASELINE, str(n), mode], env=env,
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    publish(env, n, pub_rate)
    result = json.loads(proc.stdout.readline())
    proc.wait(timeout=60)
    return {"count": result["count"], "rate": rate(result["count"], result["first"],
                                                    result["last"])}


def bench_recorder(env, n: int, pub_rate: float, out_dir: Path) -> dict:
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from arm_rostools.bags import BagReader, verify

    proc = subprocess.Popen([sys.executable, "-m", "arm_rostools.record", "/bench/joint_states",
                             "-o", str(out_dir)], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True)
    assert proc.stdout.readline().startswith("Recording to")
    publish(env, n, pub_rate)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=60)
    bag = BagReader(out_dir)
    msgs = list(bag.messages())
    numbers = [deserialize_message(m.data, JointState).header.stamp.sec for m in msgs]
    return {"count": len(msgs), "gap_free": numbers == list(range(n)),
            "rate": rate(len(msgs), msgs[0].log_time_ns, msgs[-1].log_time_ns) if msgs else 0.0,
            "verified": verify(out_dir).ok, "exit": proc.returncode}


def bench_writer(n: int, out_dir: Path) -> float:
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    from arm_rostools.bags import BagWriter

    msg = JointState(name=[f"joint_{k}" for k in range(7)], position=[0.5] * 7,
                     velocity=[0.0] * 7, effort=[0.0] * 7)
    data = serialize_message(msg)
    start = time.perf_counter()
    with BagWriter(out_dir) as bag:
        bag.add_topic("/bench/joint_states", "sensor_msgs/msg/JointState", None, None)
        t = time.time_ns()
        for i in range(n):
            bag.write("/bench/joint_states", data, t + i, t + i)
    return n / (time.perf_counter() - start)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=20000, help="messages per run")
    parser.add_argument("--rate", type=float, default=0.0, help="publish rate, 0 = max")
    args = parser.parse_args()

    from arm_rostools.ros_env import DomainLease, ros_environment

    with DomainLease() as lease, tempfile.TemporaryDirectory() as tmp:
        env = ros_environment(lease.domain_id)
        base = bench_baseline(env, args.n, args.rate, "plain")
        drain = bench_baseline(env, args.n, args.rate, "drain")
        rec = bench_recorder(env, args.n, args.rate, Path(tmp) / "rec")
        writer = bench_writer(max(args.n, 100_000), Path(tmp) / "writer")
    loss = args.n - rec["count"]
    print(f"messages per run: {args.n} sensor_msgs/JointState (7 joints), publish rate "
          f"{'max' if args.rate <= 0 else args.rate} Hz")
    print(f"baseline A, rclpy raw subscription, executor callback per message, no writing: "
          f"{base['rate']:.0f} msg/s ({base['count']}/{args.n} received)")
    print(f"baseline B, same subscription draining its queue per callback, no writing: "
          f"{drain['rate']:.0f} msg/s ({drain['count']}/{args.n} received)")
    print(f"recorder, writing the bag: {rec['rate']:.0f} msg/s "
          f"({rec['count']}/{args.n} recorded, loss {loss}, gap-free {rec['gap_free']}, "
          f"verified {rec['verified']})")
    print(f"BagWriter.write alone (no ROS): {writer:.0f} msg/s")
    for name, ref in (("A", base), ("B", drain)):
        ratio = rec["rate"] / ref["rate"] if ref["rate"] else float("nan")
        print(f"ratio recorder / baseline {name}: {ratio:.2f}")
    print(f"zero loss: {loss == 0 and rec['gap_free']}")
    return 0 if loss == 0 and rec["gap_free"] and rec["verified"] else 1


if __name__ == "__main__":
    sys.exit(main())
