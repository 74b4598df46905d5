"""Benchmark: `arm topic list` in a running domain, with the discovery daemon and without it,
measured in the same run against the same graph (a paused player of the shipped sample, in a
leased domain).

Printed: the wall time of each command as a user runs it (a fresh `arm` process; the median of
``--repeat`` runs), and their ratio. Without the daemon (``--no-daemon``) every command waits
the discovery spin time (3.5 s); with it (started and settled before timing) a command asks
the daemon over its unix socket and never loads rclpy (issue 22 asks for at most 1.5 s). Also
printed: `arm param get /player rate`, whose service call the daemon's node makes.

Run: ``.venv/bin/python bench/bench_inspect.py [--repeat N]``.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "bags" / "liverpool_collective_sample.csv"


def _timed(command: list[str], env: dict[str, str]) -> tuple[float, str]:
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "arm_bringup.cli", *command], env=env,
                          capture_output=True, text=True, timeout=60)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"arm {' '.join(command)} failed: {done.stderr.strip()}")
    return elapsed, done.stdout


def _median(command: list[str], env: dict[str, str], repeat: int) -> tuple[float, str]:
    runs = [_timed(command, env) for _ in range(repeat)]
    return statistics.median(t for t, _ in runs), runs[-1][1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per command (median)")
    args = parser.parse_args()
    from arm_rostools import daemon as dm
    from arm_rostools.inspect.probe import DEFAULT_SPIN_TIME, SETTLE_EXTRA_S
    from arm_rostools.ros_env import DomainLease, ros_environment

    with DomainLease() as lease:
        domain = lease.domain_id
        env = ros_environment(domain)
        player = subprocess.Popen(
            [sys.executable, "-m", "arm_rostools.play", "--ros-args", "-p", f"bag:={SAMPLE}",
             "-p", "start_paused:=true", "-p", "disable_keyboard_controls:=true",
             "-p", "status_hz:=0.0"], env=env, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL)
        try:
            dm.start_daemon(domain)
            deadline = time.monotonic() + 60
            while "/inceptor/collective" not in _timed(["topic", "list"], env)[1]:
                if time.monotonic() > deadline or player.poll() is not None:
                    raise SystemExit("the player did not come up")
            status = dm.daemon_status(domain)
            time.sleep(max(0.0, DEFAULT_SPIN_TIME + SETTLE_EXTRA_S - status.uptime_s))
            before = dm.daemon_status(domain)
            with_daemon, text = _median(["topic", "list"], env, args.repeat)
            after = dm.daemon_status(domain)
            param, _ = _median(["param", "get", "/player", "rate"], env, args.repeat)
            without, text_probe = _median(["topic", "list", "--no-daemon"], env, args.repeat)
            param_probe, _ = _median(["param", "get", "/player", "rate", "--no-daemon"], env,
                                     args.repeat)
        finally:
            dm.stop_daemon(domain)
            player.terminate()
            player.wait(timeout=30)
    if text != text_probe:
        raise SystemExit(f"the listings differ:\n{text}---\n{text_probe}")
    waited = after.waited - before.waited
    print(f"  arm topic list, ROS domain {domain}, {len(text.splitlines())} topics, median of "
          f"{args.repeat}:")
    print(f"    without the daemon (--no-daemon) {without:6.2f} s")
    print(f"    with the daemon                  {with_daemon:6.2f} s  ({waited} of "
          f"{after.answered - before.answered} queries waited for discovery)")
    print(f"    ratio                            {without / with_daemon:6.1f}x")
    print(f"  arm param get /player rate: {param_probe:.2f} s without the daemon, {param:.2f} s "
          f"with it ({param_probe / param:.1f}x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
