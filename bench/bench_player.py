"""Benchmark: publish-time jitter of the trace player at 1 kHz, against sleep-based loops.

Jitter = actual publish call time - scheduled time (the log schedule), per message, in us. All
loops run in this process, in the same run, publishing the same serialized
``/inceptor/collective`` messages through rclpy to a subscriber process (isolated domain):

* ``player``: :class:`arm_rostools.play.TracePlayer` as ``arm play`` runs it (play thread,
  executor spinning in the main thread, sleep then a 300 us spin-wait: the default);
* ``player-adaptive``: the same with the adaptive spin (``spin_threshold_us:=0``);
* ``sleep-until`` (baseline): ``time.sleep(scheduled - now)`` then publish, no spin;
* ``naive-sleep``: ``time.sleep(period)`` then publish (drifts: its lateness grows).

The loops run interleaved for ``--rounds`` rounds (load on a shared machine changes; every
loop sees the same mix) and the percentiles pool all rounds. Prints p50/p99/max lateness, the
process CPU use during each loop, and the ratios of the baseline's p50/p99 to the player's.
Run: ``.venv/bin/python bench/bench_player.py [--seconds S] [--rounds N] [--rate-hz HZ]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import threading
import time

SUBSCRIBER = r"""
import signal, sys, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy, HistoryPolicy
from trajectory_msgs.msg import JointTrajectory
rclpy.init()
node = rclpy.create_node("bench_player_sink")
count = [0]
node.create_subscription(JointTrajectory, "/inceptor/collective",
                         lambda m: count.__setitem__(0, count[0] + 1),
                         QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                                    reliability=ReliabilityPolicy.RELIABLE), raw=True)
stop = [False]
signal.signal(signal.SIGTERM, lambda *a: stop.__setitem__(0, True))
while not stop[0]:
    rclpy.spin_once(node, timeout_sec=0.05)
print(count[0], flush=True)
"""


def _messages(n: int, rate_hz: float):
    from arm_pipeline.codecs import collective
    from arm_rostools.play import PlayMessage
    t0 = 1_700_000_000 * 1_000_000_000
    period = round(1e9 / rate_hz)
    return [PlayMessage(collective.TOPIC,
                        collective.encode(collective.CollectiveSample(
                            t0 + k * period, 0.3, 0.0, 0.0)),
                        t0 + k * period) for k in range(n)]


def _stats(lateness_ns):
    from arm_rostools.play import jitter_stats
    return jitter_stats(lateness_ns)


def run_player(ctx, messages, spin_us: float):
    """TracePlayer exactly as run_player() drives it; returns (JitterStats, cpu fraction)."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from arm_pipeline.codecs import collective
    from arm_rostools.bags import make_profile
    from arm_rostools.play import PlaySource, TopicInfo, TracePlayer
    src = PlaySource("synthetic", [TopicInfo(collective.TOPIC, collective.MSG_TYPE,
                                             (make_profile(depth=1000),), len(messages))],
                     messages, messages[0].log_time_ns, [collective.TOPIC])
    node = TracePlayer(f"bench_player_{int(spin_us)}", source=src, context=ctx,
                       parameter_overrides=[Parameter("bag", value="synthetic"),
                                            Parameter("wait_for_subscribers", value=1),
                                            Parameter("spin_threshold_us", value=float(spin_us))])
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        node.start()
        node.playback.started.wait()
        cpu0, wall0 = time.process_time(), time.monotonic()
        while not node.done.is_set():
            ex.spin_once(timeout_sec=0.25)  # as run_player()
        cpu = (time.process_time() - cpu0) / (time.monotonic() - wall0)
        if node.error:
            raise SystemExit(f"bench_player: {node.error}")
        spin = node.playback.timer.spin_ns / 1e3
        return list(node.playback.lateness_ns), cpu, spin
    finally:
        ex.shutdown()
        node.destroy_node()


def run_baseline(ctx, messages, relative: bool):
    """A plain loop publishing the same bytes; the executor spins in another thread, as in
    the player (roles swapped: here the main thread publishes)."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile
    from trajectory_msgs.msg import JointTrajectory

    from arm_pipeline.codecs import collective
    node_name = "bench_naive" if relative else "bench_sleep_until"
    import rclpy
    node = rclpy.create_node(node_name, context=ctx)
    pub = node.create_publisher(JointTrajectory, collective.TOPIC, QoSProfile(depth=1000))
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    stop = threading.Event()
    spinner = threading.Thread(target=lambda: [ex.spin_once(timeout_sec=0.05)
                                               for _ in iter(stop.is_set, True)], daemon=True)
    spinner.start()
    try:
        while pub.get_subscription_count() < 1:
            time.sleep(0.01)
        time.sleep(0.2)
        lateness = []
        period = (messages[1].log_time_ns - messages[0].log_time_ns) / 1e9
        cpu0, wall0 = time.process_time(), time.monotonic()
        start = time.monotonic_ns()
        t_first = messages[0].log_time_ns
        for m in messages:
            due = start + (m.log_time_ns - t_first)
            if relative:
                if m is not messages[0]:
                    time.sleep(period)
            else:
                remaining = due - time.monotonic_ns()
                if remaining > 0:
                    time.sleep(remaining / 1e9)
            lateness.append(time.monotonic_ns() - due)
            pub.publish(m.data)
        cpu = (time.process_time() - cpu0) / (time.monotonic() - wall0)
        return lateness, cpu
    finally:
        stop.set()
        spinner.join(2)
        ex.shutdown()
        node.destroy_node()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="length of each run [s]")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds")
    parser.add_argument("--rate-hz", type=float, default=1000.0, help="message rate [Hz]")
    args = parser.parse_args()

    import rclpy
    from rclpy.context import Context

    from arm_rostools.play import DEFAULT_SPIN_US, SWITCH_INTERVAL_S
    from arm_rostools.ros_env import DomainLease, ros_environment

    messages = _messages(int(args.seconds * args.rate_hz), args.rate_hz)
    sys.setswitchinterval(SWITCH_INTERVAL_S)  # as the player process does, for every loop
    with DomainLease() as lease:
        env = ros_environment(lease.domain_id)
        os.environ.update({k: v for k, v in env.items() if k.startswith(("ROS_", "RMW_"))})
        sink = subprocess.Popen([sys.executable, "-c", SUBSCRIBER], env=env, text=True,
                                stdout=subprocess.PIPE)
        ctx = Context()
        rclpy.init(context=ctx, domain_id=lease.domain_id)
        names = ["player", "player-adaptive", "sleep-until (baseline)", "naive-sleep"]
        late = {n: [] for n in names}
        cpus = {n: [] for n in names}
        spins = []
        try:
            for _ in range(args.rounds):
                lat, cpu, _ = run_player(ctx, messages, DEFAULT_SPIN_US)
                late["player"] += lat
                cpus["player"].append(cpu)
                lat, cpu, spin = run_player(ctx, messages, 0.0)
                late["player-adaptive"] += lat
                cpus["player-adaptive"].append(cpu)
                spins.append(spin)
                lat, cpu = run_baseline(ctx, messages, relative=False)
                late["sleep-until (baseline)"] += lat
                cpus["sleep-until (baseline)"].append(cpu)
                lat, cpu = run_baseline(ctx, messages, relative=True)
                late["naive-sleep"] += lat
                cpus["naive-sleep"].append(cpu)
        finally:
            rclpy.try_shutdown(context=ctx)
            sink.terminate()
            received = sink.communicate(timeout=10)[0].strip()
    sent = 4 * args.rounds * len(messages)
    print(f"publish-time jitter at {args.rate_hz:g} Hz: {args.rounds} rounds x {len(messages)} "
          f"messages per loop (lateness = publish call - scheduled, us); subscriber received "
          f"{received} of {sent}")
    print(f"  {'loop':<24} {'p50':>9} {'p99':>9} {'max':>10} {'CPU':>5}")
    stats = {n: _stats(late[n]) for n in names}
    for n in names:
        s_, cpu = stats[n], sum(cpus[n]) / len(cpus[n])
        print(f"  {n:<24} {s_.p50_us:>9.1f} {s_.p99_us:>9.1f} {s_.max_us:>10.1f} "
              f"{100 * cpu:>4.0f}%")
    print(f"  (player-adaptive: the spin ended at {', '.join(f'{x:.0f}' for x in spins)} us)")
    player, baseline = stats["player"], stats["sleep-until (baseline)"]
    print(f"ratio baseline/player: p50 {baseline.p50_us / max(player.p50_us, 0.1):.1f}x, "
          f"p99 {baseline.p99_us / max(player.p99_us, 0.1):.1f}x")


if __name__ == "__main__":
    main()
