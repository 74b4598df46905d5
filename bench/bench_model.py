"""Benchmark: the compiled model kernels against the numpy reference, in one run.

The main evaluation is what every later stage needs per sample: forward kinematics, the 25
muscle lengths, their 25x7 Jacobian and the 6x7 hand Jacobian. Printed, as rates [1/s] and as
the ratio to the numpy reference (tests/oracle, the pre-numba code) measured in the same run:

* the compiled kernels in a compiled loop (what a stage's per-sample kernel pays);
* the same through ``ArmModel``'s Python API (one call per quantity: dispatch included);
* the numpy reference through its API;
* and the same three for inverse dynamics and for the sum F_i d2l_i/dq2.

Run: ``make bench`` or ``.venv/bin/python bench/bench_model.py [--seconds S]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from arm_model import ArmModel
from arm_model.kernels import dynamics, kinematics, muscles
from arm_model.kernels.jit import kernel

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from oracle import oracle_model  # noqa: E402  (the numpy reference)


@kernel
def _evaluations(arm, q, repeat):
    """FK + muscle lengths + length Jacobian + hand Jacobian at each row of q, ``repeat`` times."""
    s = 0.0
    for _ in range(repeat):
        for k in range(q.shape[0]):
            f = kinematics.forward(arm, q[k])
            lengths, jac = muscles.muscle_jacobian(arm, f)
            s += lengths[0] + jac[0, 0] + kinematics.hand_jacobian(arm, f)[0, 0]
    return s


@kernel
def _inverse_dynamics(arm, q, qd, repeat):
    s = 0.0
    for _ in range(repeat):
        for k in range(q.shape[0]):
            s += dynamics.inverse_dynamics(arm, kinematics.forward(arm, q[k]), qd[k], qd[k],
                                           arm.gravity)[0][0]
    return s


@kernel
def _geometric(arm, q, forces, repeat):
    s = 0.0
    for _ in range(repeat):
        for k in range(q.shape[0]):
            s += muscles.weighted_hessian(arm, kinematics.forward(arm, q[k]), forces)[2][0, 0]
    return s


def rate(fn, n_per_call: int, seconds: float) -> float:
    """Evaluations per second of ``fn()`` (which does ``n_per_call`` of them) over ``seconds``."""
    fn()
    n, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        fn()
        n += n_per_call
    return n / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="time per measurement")
    args = parser.parse_args()
    arm = ArmModel.preset("collective_pilot", "left")
    ref = oracle_model(arm)
    rng = np.random.default_rng(0)
    lo, hi = arm.joint_limits.T
    q = rng.uniform(lo, hi, (64, 7))
    qd = rng.uniform(-1, 1, (64, 7))
    forces = np.full(25, 100.0)

    def api(m):
        def run():
            for k in range(64):
                m.muscle_geometry(q[k], hessian=False)
                m.hand_jacobian(q[k])
        return run

    def api_id(m):
        def run():
            for k in range(64):
                m.inverse_dynamics(q[k], qd[k], qd[k])
        return run

    def ref_geometric():
        for k in range(64):
            np.einsum("n,nij->ij", forces, ref.muscle_geometry(q[k]).hessian)

    def api_geometric():
        for k in range(64):
            arm.weighted_length_hessian(q[k], forces)

    s = args.seconds
    rows = [
        ("FK + 25 lengths + L (25x7) + hand J", [
            ("compiled loop", rate(lambda: _evaluations(arm.data, q, 20), 64 * 20, s)),
            ("ArmModel API", rate(api(arm), 64, s)),
            ("numpy reference", rate(api(ref), 64, s))]),
        ("inverse dynamics M qdd + h + g", [
            ("compiled loop", rate(lambda: _inverse_dynamics(arm.data, q, qd, 20), 64 * 20, s)),
            ("ArmModel API", rate(api_id(arm), 64, s)),
            ("numpy reference", rate(api_id(ref), 64, s))]),
        ("sum F_i d2l_i/dq2", [
            ("compiled loop", rate(lambda: _geometric(arm.data, q, forces, 20), 64 * 20, s)),
            ("ArmModel API", rate(api_geometric, 64, s)),
            ("numpy reference", rate(ref_geometric, 64, s))]),
    ]
    print(f"{'evaluation':<38} {'path':<16} {'rate 1/s':>11} {'us each':>9} {'x reference':>12}")
    for name, results in rows:
        reference = results[-1][1]
        for path, value in results:
            print(f"{name:<38} {path:<16} {value:>11.0f} {1e6 / value:>9.1f} "
                  f"{value / reference:>12.1f}")
            name = ""


if __name__ == "__main__":
    main()
