"""Benchmark: IK samples per second (all three levels, decode and encode included) on the
shipped sample.

Runs the collective pilot's left arm through the first ``--seconds`` of
``bags/liverpool_collective_sample.csv`` (imported at 1 kHz, zero-phase filtered) and prints
samples per second, the real-time factor at 1 kHz, and the ratio to a baseline measured in the
same run: model evaluations per second (muscle torques + hand Jacobian, `bench_model.py`'s
main measurement), i.e. how many model evaluations one IK sample costs.

Run: ``.venv/bin/python bench/bench_ik.py [--seconds 10]``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from arm_bringup.inputs import trace_messages
from arm_bringup.logs import import_log
from arm_ik.stage import IKStage

SAMPLE = Path(__file__).resolve().parents[1] / "bags" / "liverpool_collective_sample.csv"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="seconds of log to solve")
    args = parser.parse_args()
    trace = import_log(SAMPLE, rate_hz=1000.0)
    n = int(args.seconds * 1000) + 1
    stage = IKStage()
    payloads = [data for _, data in trace_messages(trace)][:n]
    start = time.perf_counter()
    for data in payloads:
        stage.process(data)
    ik_rate = n / (time.perf_counter() - start)

    model = stage.model
    q = stage.ik.last.q
    a = np.full(25, 0.1)
    m, start = 0, time.perf_counter()
    while time.perf_counter() - start < 2.0:
        for _ in range(50):
            model.muscle_torques(q + 1e-9 * m, np.zeros(7), a)  # new q: no memoised kinematics
            model.hand_jacobian(q + 1e-9 * m)
            m += 1
    model_rate = m / (time.perf_counter() - start)
    st = stage.stats
    print(f"IK samples solved: {st.processed} (max Newton iterations {stage.max_iterations}, "
          f"max residuals "
          + ", ".join(f"{k.split('_')[0]} {v:.1e}" for k, v in stage.worst.items())
          + ")")
    print(f"{'measurement':<44} {'rate 1/s':>10}")
    print(f"{'IK, three levels, per sample':<44} {ik_rate:>10.0f}")
    print(f"{'baseline: model evaluation (torques + J)':<44} {model_rate:>10.0f}")
    print(f"one IK sample costs {model_rate / ik_rate:.1f} model evaluations; "
          f"real-time factor at 1 kHz: {ik_rate / 1000.0:.2f}")


if __name__ == "__main__":
    main()
