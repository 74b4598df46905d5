"""Benchmark: the whole pipeline (IK, dynamics, impedance) in batch and live, in one run.

Printed, with the baselines measured in the same run:

* batch: every stage on every sample of ``--seconds`` of the shipped sample, bytes in and bytes
  out (``BatchPipeline.run``, what ``arm process`` does without the bag), and ``arm process``
  end to end (start-up, reading, the bag written), in samples/s and as multiples of real time
  at 1 kHz (issue 11's target: 5,000 samples/s, 5x real time); the baseline is the stages'
  compiled cores alone on the same samples (``LeverIK.track``, ``StaticOptimisation.solve_many``
  and ``linearise`` at the frozen instants), so the ratio is what the stage contract, the codecs
  and the routing cost;
* the activation solve against scipy's SLSQP on the same QP data (200 frames, previous frame
  as SLSQP's start): frames/s and the ratio;
* live (``arm run``'s code path: player, the three stage nodes and the recorder as separate
  processes): at rate 1 the real-time factor, the drops and each stage's latency p50/p99 from
  the bag's publish times (:mod:`arm_bringup.run_stats`); unthrottled (``--capacity-rate``)
  the sustained rate, samples/s through the last stage.

Run: ``make bench`` or ``.venv/bin/python bench/bench_pipeline.py [--seconds 20] [--no-live]``.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from lever_trace import SAMPLE, ik_trajectory, lever_trace, pipeline_stage, timed

from arm_bringup.batch import BatchPipeline, process
from arm_bringup.inputs import read_collective
from arm_bringup.stages import settings


def short_log(folder: Path, seconds: float) -> Path:
    """The shipped sample's header and its first ``seconds`` (100 Hz rows)."""
    lines = SAMPLE.read_text().splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("time,"))
    path = folder / f"sample_{seconds:g}s.csv"
    path.write_text("\n".join(lines[:header + 1 + int(seconds * 100)]) + "\n")
    return path


def batch_rates(log: Path, folder: Path) -> dict[str, float]:
    src = read_collective(log)
    n = len(src.messages)
    pipeline = BatchPipeline(settings())
    out = {"stages in process (bytes in, bytes out)":
           n / timed(lambda: sum(1 for _ in pipeline.run(src)))}
    out["arm process end to end (bag written)"] = n / timed(
        lambda: process(log, folder / "batch"))
    return out


def cores_rate(seconds: float) -> float:
    """Samples/s of the compiled cores alone on the same samples (the baseline)."""
    from arm_dynamics.optimisation import StaticOptimisation
    from arm_impedance.linearisation import linearise

    trace = lever_trace(seconds)
    ik_stage, _ = ik_trajectory(trace)  # loads the kernels; timed again below
    dynamics = pipeline_stage("arm_dynamics").model
    impedance = pipeline_stage("arm_impedance")
    frozen = np.flatnonzero((np.round(trace.t * 1000).astype(int) - 2500) % 5000 == 0)

    def run():
        ik = ik_stage.ik
        ik.reset(ik.initial_posture(trace.angle[0], np.radians([-30.0, 88.0, -20.0, -30.0,
                                                                50.0, 20.0, 0.0])))
        traj = ik.track(trace.t, trace.angle, trace.rate, trace.acceleration)
        a = StaticOptimisation(dynamics).solve_many(traj.q, traj.qd, traj.qdd).activation
        for k in frozen:
            linearise(impedance.model, traj.q[k], traj.qd[k], np.clip(a[k], 0, 1),
                      impedance.lever_twist(traj.q[k]))
    run()
    return len(trace) / timed(run)


def slsqp_ratio(frames: int = 200) -> tuple[float, float]:
    """(our activation solve, SLSQP) in frames/s on the same QP data."""
    from scipy.optimize import minimize

    from arm_dynamics.optimisation import StaticOptimisation

    trace = lever_trace(frames / 1000.0)
    _, traj = ik_trajectory(trace)
    so = StaticOptimisation(pipeline_stage("arm_dynamics").model)
    rows, rhs = [], []
    for k in range(len(trace)):
        so.solve_sample(traj.q[k], traj.qd[k], traj.qdd[k])
        r, d = so.qp_rows()
        rows.append(r.copy())
        rhs.append(d.copy())
    so.reset()
    ours = len(trace) / timed(lambda: so.solve_many(traj.q, traj.qd, traj.qdd))
    w = so.weights
    start = np.full(25, 0.1)

    def run():
        nonlocal start
        for b, d in zip(rows, rhs):
            start = minimize(lambda a: 0.5 * a @ (w * a), start, jac=lambda a: w * a,
                             bounds=[(0.0, 1.0)] * 25, method="SLSQP",
                             constraints=[{"type": "eq", "fun": lambda a, b=b, d=d: b @ a - d,
                                           "jac": lambda a, b=b: b}],
                             options={"ftol": 1e-12, "maxiter": 1000}).x
    return ours, len(rows) / timed(run)


def live(log: Path, folder: Path, rate: float, name: str):
    from arm_bringup.live import run

    return run(log, folder / name, rate=rate, progress=False)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="seconds of the sample")
    parser.add_argument("--capacity-rate", type=float, default=8.0,
                        help="replay rate of the capacity run (0: skip)")
    parser.add_argument("--no-live", action="store_true", help="batch and SLSQP only")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        log = short_log(folder, args.seconds)
        cores = cores_rate(args.seconds)
        rates = batch_rates(log, folder)
        ours, slsqp = slsqp_ratio()
        print(f"bench_pipeline: {args.seconds:g} s of the sample at 1 kHz, IK + dynamics + "
              "impedance (12 frozen instants per minute)")
        print(f"  {'compiled cores alone (baseline)':44s} {cores:8.0f} samples/s "
              f"{cores / 1000:6.1f}x real time")
        for label, r in rates.items():
            print(f"  {label:44s} {r:8.0f} samples/s {r / 1000:6.1f}x real time  "
                  f"{r / cores:5.2f}x the cores  (target 5000: "
                  f"{'met' if r >= 5000 else 'NOT met'})")
        print(f"  {'activation solve (solve_many)':44s} {ours:8.0f} frames/s  "
              f"{ours / slsqp:6.0f}x scipy SLSQP ({slsqp:.0f} frames/s, previous frame as start)")
        if args.no_live:
            return
        for label, rate in (("live at rate 1", 1.0), ("live capacity", args.capacity_rate)):
            if rate <= 0:
                continue
            s = live(log, folder, rate, label.replace(" ", "_"))
            sustained = s.input_samples / s.streaming_s
            print(f"  {label:44s} {sustained:8.0f} samples/s  RTF {s.real_time_factor:5.2f}  "
                  f"dropped {sum(s.input_samples - s.counts.get(t, 0) for t in s.per_sample)}"
                  f"  {'OK' if not s.problems else 'FAILED: ' + '; '.join(s.problems)}")
            if s.stats is not None:
                for x in s.stats.latencies:
                    print(f"    latency {x.stage:<14} p50 {x.p50_ms:7.2f} ms  p99 "
                          f"{x.p99_ms:7.2f} ms  ({x.samples} samples)")


if __name__ == "__main__":
    main()
