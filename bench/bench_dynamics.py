"""Benchmark: the activation solve against scipy's SLSQP, and the dynamics stage per sample,
in one run on the same frames.

Frames: the first ``--seconds`` of ``bags/liverpool_collective_sample.csv`` through the IK
(collective pilot, left arm, 1 kHz, consecutive samples as the stage sees them). Printed:

* ``StaticOptimisation.solve_many``: the whole static optimisation of every frame in one
  compiled call (inverse dynamics, muscle split, daqp QP warm-started from the previous frame,
  forces), frames/s; and one ``solve_sample`` call per frame from Python;
* the QP alone (daqp called from a compiled loop on the rows prepared beforehand), frames/s;
* scipy SLSQP on the same QP data (B_a, c - c0 prepared beforehand, not timed; ``ftol``
  1e-12), on ``--slsqp-frames`` evenly spread frames, from a fixed start (a = 0.1, a generic
  optimiser as the thesis used one) and from the previous frame's solution (SLSQP at its
  best); the ratios are against both, and the largest activation difference is printed too;
* ``DynamicsStage.process``: the stage's per-sample path, CDR decode and the three per-sample
  messages encoded, samples/s.

Run: ``make bench`` or ``.venv/bin/python bench/bench_dynamics.py [--seconds 10]``.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from lever_trace import dynamics_stage, ik_trajectory, lever_trace
from lever_trace import timed as _timed
from scipy.optimize import minimize

from arm_dynamics.kernels import split as _k
from arm_dynamics.optimisation import StaticOptimisation
from arm_pipeline.codecs.kinematics import JointKinematics, encode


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
    trace = lever_trace(args.seconds)
    n, samples = len(trace), trace.samples
    _, traj = ik_trajectory(trace)
    stage = dynamics_stage()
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

    one = StaticOptimisation(model)
    one.solve_sample(traj.q[0], traj.qd[0], traj.qdd[0])
    one.reset()
    rates["one solve_sample call per frame"] = n / _timed(
        lambda: [one.solve_sample(traj.q[k], traj.qd[k], traj.qdd[k]) for k in range(n)])

    # the QP alone, on the rows of every frame prepared beforehand (one compiled loop)
    rows, rhs = np.empty((n, 7, 25)), np.empty((n, 7))
    for k in range(n):
        one.solve_sample(traj.q[k], traj.qd[k], traj.qdd[k])
        rows[k], rhs[k] = one.qp_rows()
    qp = StaticOptimisation(model)
    _k.qp_only(rows[:2], rhs[:2], *qp._muscles_qp)
    qp.reset()
    rates["the QP alone (daqp, compiled loop)"] = n / _timed(
        lambda: _k.qp_only(rows, rhs, *qp._muscles_qp))

    # SLSQP on the same QP data: from a fixed start (a generic optimiser, as the thesis used
    # one) and from the previous frame's solution (SLSQP at its best)
    picks = np.linspace(0, n - 1, min(args.slsqp_frames, n)).astype(int)
    slsqp = {}
    worst = 0.0
    failures = 0
    for label, warm in (("cold", False), ("warm", True)):
        start = np.full(25, 0.1)
        results = []

        def run(warm=warm, results=results):
            nonlocal start
            for k in picks:
                x, ok = _slsqp(rows[k], rhs[k], so.weights, start)
                results.append((x, ok))
                if warm:
                    start = x
        slsqp[label] = len(picks) / _timed(run)
        worst = max(worst, max(float(np.abs(x - out.activation[k]).max())
                               for (x, _), k in zip(results, picks)))
        failures += sum(1 for _, ok in results if not ok)

    payloads = [encode(JointKinematics(s.stamp_ns, stage.joints, traj.q[k], traj.qd[k],
                                       traj.qdd[k])) for k, s in enumerate(samples)]
    rates["DynamicsStage.process (CDR in/out)"] = n / _timed(
        lambda: [stage.process(p) for p in payloads])

    print(f"bench_dynamics: {n} frames ({args.seconds:g} s of the sample at 1 kHz), "
          f"SLSQP on {len(picks)} of them")
    print(f"  {'scipy SLSQP, fixed start':40s} {slsqp['cold']:9.0f} frames/s")
    print(f"  {'scipy SLSQP, previous frame as start':40s} {slsqp['warm']:9.0f} frames/s")
    for name, r in rates.items():
        print(f"  {name:40s} {r:9.0f} frames/s  {r / slsqp['cold']:7.0f}x / "
              f"{r / slsqp['warm']:5.0f}x SLSQP (fixed / previous start)")
    print(f"  QP iterations per frame: mean {out.iterations.mean():.2f}, max "
          f"{out.iterations.max()}; reserves max {np.abs(out.reserve).max():.1e} N m; "
          f"torque residual max {out.residual.max():.1e} N m")
    print(f"  SLSQP vs ours: max |a difference| {worst:.1e} ({failures} SLSQP failures)")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
