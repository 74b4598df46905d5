"""Benchmark: the activation solve against scipy's SLSQP, and the dynamics stage per sample,
in one run on the same frames.

Frames: the first ``--seconds`` of ``bags/liverpool_collective_sample.csv`` through the IK
(collective pilot, left arm, 1 kHz, consecutive samples as the stage sees them). Printed:

* ``StaticOptimisation.solve_many``: the whole static optimisation of a frame (inverse
  dynamics, muscle split, daqp QP warm-started from the previous frame, forces), frames/s;
* the same QP alone (daqp workspace update + solve on the prepared rows), frames/s;
* scipy SLSQP on the same QP data (B_a, c - c0 prepared beforehand, not timed; started from
  the previous frame's solution, ``ftol`` 1e-12), on ``--slsqp-frames`` evenly spread frames;
  the ratios are against it, and the largest activation difference is printed too;
* ``DynamicsStage.process``: the stage's per-sample path, CDR decode and the three per-sample
  messages encoded, samples/s.

Run: ``make bench`` or ``.venv/bin/python bench/bench_dynamics.py [--seconds 10]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from arm_bringup.inputs import read_collective
from arm_bringup.stages import PIPELINE, settings
from arm_ik.stage import NOMINAL_GUESS, IKStage
from arm_pipeline.codecs.kinematics import JointKinematics, encode
from arm_dynamics.optimisation import StaticOptimisation

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "bags" / "liverpool_collective_sample.csv"


def _timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def _slsqp(b, d, w, start):
    res = minimize(lambda a: 0.5 * a @ (w * a), start, jac=lambda a: w * a,
                   bounds=[(0.0, 1.0)] * len(w), method="SLSQP",
                   constraints=[{"type": "eq", "fun": lambda a: b @ a - d, "jac": lambda a: b}],
                   options={"ftol": 1e-12, "maxiter": 1000})
    return res.x, res.success


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="seconds of log")
    parser.add_argument("--slsqp-frames", type=int, default=200, help="frames for SLSQP")
    args = parser.parse_args()
    messages = read_collective(SAMPLE).messages
    n = min(len(messages), int(args.seconds * 1000) + 1)
    samples = [s for s, _ in messages[:n]]
    t = np.array([s.stamp_ns for s in samples]) * 1e-9
    angle, rate, acc = (np.array([getattr(s, k) for s in samples])
                        for k in ("angle", "rate", "acceleration"))
    ik_stage = IKStage()
    ik = ik_stage.ik
    ik.reset(ik.initial_posture(angle[0], NOMINAL_GUESS))
    traj = ik.track(t, angle, rate, acc)
    stage = next(e for e in PIPELINE.entries if e.name == "arm_dynamics").build(settings())
    model = stage.model
    so = StaticOptimisation(model)
    so.solve_many(traj.q[:2], traj.qd[:2], traj.qdd[:2])  # load the kernels
    so.reset()

    rates = {}
    out = None

    def run_all():
        nonlocal out
        out = so.solve_many(traj.q, traj.qd, traj.qdd)
    rates["static optimisation (solve_many)"] = n / _timed(run_all)

    # the QP alone, on rows prepared by the split kernel
    prepared = []
    for k in range(n):
        so._split(traj.q[k], traj.qd[k], traj.qdd[k], so._field)
        prepared.append((so._rows.copy(), so._bounds.copy()))
    so.reset()
    so._solve_qp("muscles", *prepared[0])

    def qp_only():
        for rows, bounds in prepared:
            so._solve_qp("muscles", rows, bounds)
    rates["the QP alone (daqp update + solve)"] = n / _timed(qp_only)

    # SLSQP on the same QP data
    picks = np.linspace(0, n - 1, min(args.slsqp_frames, n)).astype(int)
    data = []
    for k in picks:
        rows, bounds = prepared[k]
        data.append((rows, bounds[0, 25:]))
    results = []
    start = np.full(25, 0.1)

    def slsqp_all():
        nonlocal start
        for b, d in data:
            x, ok = _slsqp(b, d, so.weights, start)
            results.append((x, ok))
            start = x
    slsqp_rate = len(picks) / _timed(slsqp_all)
    worst = max(float(np.abs(x - out.activation[k]).max()) for (x, _), k in zip(results, picks))
    failures = sum(1 for _, ok in results if not ok)

    payloads = [encode(JointKinematics(s.stamp_ns, stage.joints, traj.q[k], traj.qd[k],
                                       traj.qdd[k])) for k, s in enumerate(samples)]
    rates["DynamicsStage.process (CDR in/out)"] = n / _timed(
        lambda: [stage.process(p) for p in payloads])

    print(f"bench_dynamics: {n} frames ({args.seconds:g} s of the sample at 1 kHz), "
          f"SLSQP on {len(picks)} of them")
    print(f"  {'scipy SLSQP (reference)':38s} {slsqp_rate:10.0f} frames/s")
    for name, r in rates.items():
        print(f"  {name:38s} {r:10.0f} frames/s   {r / slsqp_rate:7.0f}x SLSQP")
    print(f"  QP iterations per frame: mean {out.iterations.mean():.2f}, max "
          f"{out.iterations.max()}; reserves max {np.abs(out.reserve).max():.1e} N m; "
          f"torque residual max {out.residual.max():.1e} N m")
    print(f"  SLSQP vs ours: max |a difference| {worst:.1e} ({failures} SLSQP failures)")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
