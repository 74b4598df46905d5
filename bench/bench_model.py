"""Benchmark: model evaluations per second (muscle torques + hand Jacobian), with baselines.

Prints rates [1/s] and ratios against baselines measured in the same run, on the same
machine state, so the numbers compare across noisy shared machines:

* ``fk``: forward kinematics only (`ArmModel.frames`), the floor of any evaluation;
* ``fd``: the muscle length Jacobian by central finite differences of muscle lengths
  (14 extra length evaluations), what one would do without analytic derivatives.

Run: ``make bench`` or ``.venv/bin/python bench/bench_model.py [--seconds S]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from arm_model import ArmModel


def rate(fn, postures, seconds: float) -> float:
    """Calls per second of ``fn(q, qd)`` cycling through ``postures`` for about ``seconds``."""
    n, start = 0, time.perf_counter()
    while True:
        for q, qd in postures:
            fn(q, qd)
        n += len(postures)
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return n / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="time per measurement")
    args = parser.parse_args()
    arm = ArmModel.preset("collective_pilot", "left")
    rng = np.random.default_rng(0)
    lo, hi = arm.joint_limits.T
    postures = [(rng.uniform(lo, hi), rng.uniform(-1, 1, 7)) for _ in range(64)]
    a = np.full(25, 0.1)

    def evaluation(q, qd):
        arm.muscle_torques(q, qd, a)
        arm.hand_jacobian(q)

    def evaluation_with_hessians(q, qd):
        arm.muscle_geometry(q, hessian=True)
        arm.hand_jacobian(q)

    def fk(q, qd):
        arm.frames(q)

    def fd_jacobian(q, qd, h=1e-6):
        eye = np.eye(7) * h
        return np.stack([(arm.muscle_lengths(q + e) - arm.muscle_lengths(q - e)) / (2 * h)
                         for e in eye], axis=1)

    results = {
        "muscle torques + hand Jacobian": rate(evaluation, postures, args.seconds),
        "  same + muscle length Hessians": rate(evaluation_with_hessians, postures, args.seconds),
        "baseline fk: forward kinematics only": rate(fk, postures, args.seconds),
        "baseline fd: FD muscle length Jacobian": rate(fd_jacobian, postures, args.seconds),
    }
    main_rate = results["muscle torques + hand Jacobian"]
    print(f"{'measurement':<42} {'rate 1/s':>10} {'ratio to main':>14}")
    for name, value in results.items():
        print(f"{name:<42} {value:>10.0f} {value / main_rate:>14.2f}")
    print(f"main evaluation costs {results['baseline fk: forward kinematics only'] / main_rate:.1f} "
          f"forward kinematics; analytic Jacobian path is "
          f"{main_rate / results['baseline fd: FD muscle length Jacobian']:.1f}x the FD baseline")


if __name__ == "__main__":
    main()
