"""Benchmark: IK samples per second, compiled against the numpy reference, and ``arm process``
end to end, in one run.

On the first ``--seconds`` of ``bags/liverpool_collective_sample.csv`` (collective pilot, left
arm, 1 kHz), printed as rates and as the ratio to the numpy reference (tests/oracle, the
pre-numba tracker) measured in the same run:

* ``track``: many samples in one compiled call (what reports and studies use);
* ``LeverIK.step``: one compiled call per sample from Python;
* ``IKStage.process``: the stage's per-sample path, CDR decode and encode included;
* the numpy reference's ``LeverIK.step`` (on ``--reference-seconds`` of the log: it is slow);
* ``arm process`` on the whole log in a fresh process (start-up, reading, every stage, the
  bag written), in samples per second (``--no-process`` skips it).

Run: ``make bench`` or ``.venv/bin/python bench/bench_ik.py [--seconds 10]``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

from lever_trace import ROOT, SAMPLE, lever_trace
from lever_trace import timed as _timed

from arm_ik.stage import NOMINAL_GUESS, IKStage
from arm_ik.tracker import LeverIK

sys.path.insert(0, str(ROOT / "tests"))
from oracle import oracle_model  # noqa: E402  (the numpy reference)
from oracle.tracker import LeverIK as ReferenceIK  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="seconds of log to solve")
    parser.add_argument("--reference-seconds", type=float, default=1.0,
                        help="seconds of log for the numpy reference")
    parser.add_argument("--no-process", action="store_true", help="skip `arm process`")
    args = parser.parse_args()
    trace = lever_trace(args.seconds)
    n, payloads = len(trace), trace.payloads
    t, angle, rate, acc = trace.t, trace.angle, trace.rate, trace.acceleration

    stage = IKStage()
    model, cockpit = stage.model, stage.cockpit

    def fresh(cls=LeverIK, m=model):
        ik = cls(m, cockpit)
        ik.reset(ik.initial_posture(angle[0], NOMINAL_GUESS))
        return ik

    rates = {}
    ik = fresh()
    rates["track (one compiled call)"] = n / _timed(lambda: ik.track(t, angle, rate, acc))
    ik = fresh()
    rates["LeverIK.step per sample"] = n / _timed(
        lambda: [ik.step(*a) for a in zip(t, angle, rate, acc)])
    rates["IKStage.process (CDR in/out)"] = n / _timed(
        lambda: [stage.process(p) for p in payloads])
    m = min(n, int(args.reference_seconds * 1000) + 1)
    ref = fresh(ReferenceIK, oracle_model(model))
    reference = m / _timed(lambda: [ref.step(*a) for a in zip(t[:m], angle[:m], rate[:m],
                                                              acc[:m])])
    rates["numpy reference LeverIK.step"] = reference

    print(f"IK on {n} samples of {SAMPLE.name} ({stage.hardware_id}); "
          f"max Newton iterations {stage.max_iterations}")
    print(f"{'path':<36} {'samples/s':>10} {'us each':>9} {'x reference':>12}")
    for name, value in rates.items():
        print(f"{name:<36} {value:>10.0f} {1e6 / value:>9.1f} {value / reference:>12.1f}")
    if not args.no_process:
        total = trace.log_samples
        with tempfile.TemporaryDirectory() as tmp:
            arm = Path(sys.executable).with_name("arm")
            wall = _timed(lambda: subprocess.run(
                [str(arm), "process", str(SAMPLE), "-o", str(Path(tmp) / "run")], check=True,
                stdout=subprocess.DEVNULL))
        print(f"{'arm process, whole log, end to end':<36} {total / wall:>10.0f} "
              f"{1e6 * wall / total:>9.1f} {total / wall / reference:>12.1f}"
              f"   ({total} samples in {wall:.1f} s, start-up included)")


if __name__ == "__main__":
    main()
