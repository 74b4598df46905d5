"""Benchmark: ``arm study bounce`` on one run of the shipped sample (12 frozen instants), with
every loop element (dynamic inflow in the combinations, a 10 ms delay, a 10 Hz actuator) and
every pilot variant (the reflex included) in its sensitivity table, against the same study
with no delay, actuator or reflex: its table toggles only the inflow (the baseline, measured in
the same run).

Printed: the wall time of each (issue 21 asks for at most 30 s for the full one on 2 cores),
their ratio, and the number of closed loops the sensitivity table analysed; and the coupled
time simulations' simulated seconds per wall second (issue 21: 10 s of flight in at most
10 s), with the linear pilot and with the nonlinear arm. Both studies include the nonlinear
arm's two coupled runs (``nonlinear.csv``).

Run: ``.venv/bin/python bench/bench_bounce.py [--run RUN]`` (without ``--run`` the sample is
processed first into a temporary folder, not timed).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, default=None, help="a processed run (bag folder)")
    args = parser.parse_args()
    from arm_bringup.batch import process
    from arm_bringup.studies.bounce import compute, files, sensitivity
    from arm_bringup.studies.bounce.nonlinear import nonlinear_coupled
    from arm_coupling.elements import Actuator, ForwardPath
    from arm_coupling.rotorcraft import load_rotorcraft
    from arm_impedance.reflex import ReflexGains

    with tempfile.TemporaryDirectory() as tmp:
        run = args.run or process(ROOT / "bags" / "liverpool_collective_sample.csv",
                                  Path(tmp) / "run").output
        craft = load_rotorcraft("bo105")
        timings = {}
        for name, kwargs in (("baseline (inflow on/off only)", {}),
                             ("every element and variant",
                              {"loop_path": ForwardPath(0.01, Actuator(10.0, 0.7)),
                               "reflex": ReflexGains(1.0, 0.1, 0.025)})):
            start = time.perf_counter()
            study = compute.run_study([run], craft, **kwargs)
            rows = sensitivity.sensitivity(study)
            files.write_study(study, Path(tmp) / name.split()[0], rows)
            timings[name] = (time.perf_counter() - start, len(rows), len(study.runs[0].instants))
        # the coupled simulation alone (issue 21: 10 s of flight in at most 10 s)
        start = time.perf_counter()
        runs = compute.coupled(study)
        elapsed = time.perf_counter() - start
        flight = sum(float(c.t[-1]) for c in runs)
        print(f"  coupled simulation: {flight:.1f} s of flight ({len(runs)} runs, every lag on) "
              f"in {elapsed:.2f} s: {flight / elapsed:.1f} x real time")
        start = time.perf_counter()
        result = nonlinear_coupled(study)
        elapsed = time.perf_counter() - start
        flight = sum(float(c.nonlinear.t[-1]) for c in result.runs)
        print(f"  with the nonlinear arm: {flight:.1f} s of flight ({len(result.runs)} runs at "
              f"{result.t} s, every lag on) in {elapsed:.2f} s: {flight / elapsed:.1f} x real "
              "time")
        base = timings["baseline (inflow on/off only)"][0]
        for name, (seconds, rows, instants) in timings.items():
            print(f"  {name:<28} {seconds:6.1f} s  ({rows} sensitivity rows over {instants} "
                  f"instants)  {seconds / base:4.2f}x the baseline")
    return 0


if __name__ == "__main__":
    sys.exit(main())
