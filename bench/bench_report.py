"""Benchmark: ``arm report`` of one run of the shipped sample (60 s at 1 kHz: 60,001 samples,
362,014 messages, 166 MB), against the same report with every speed-up off (the baseline,
measured in the same run: ``Speed.baseline()``, the path before issue 22: every message read
with ``BagReader.messages``, every sample drawn, the ``csv`` module's writer, one process).

Printed: the wall time of each (median of ``--repeat`` runs; issue 22 asks for at most 2 s
on 2 cores), their ratio, the time of each stage of the new path (reading the bag, drawing and
writing the figures and CSVs), and whether both wrote the same CSVs (they must: byte for
byte).

Run: ``.venv/bin/python bench/bench_report.py [--run RUN] [--repeat N]`` (without ``--run``
the sample is processed first into a temporary folder, not timed).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, default=None, help="a processed run (bag folder)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each (median)")
    args = parser.parse_args()
    from arm_bringup.batch import process
    from arm_bringup.studies.report import page
    from arm_bringup.studies.report.run_data import read_run

    with tempfile.TemporaryDirectory() as tmp:
        run = args.run or process(ROOT / "bags" / "liverpool_collective_sample.csv",
                                  Path(tmp) / "run").output
        timings: dict[str, list[float]] = {"baseline (every speed-up off)": [],
                                           "new": []}
        for _ in range(args.repeat):
            for name, speed in (("baseline (every speed-up off)", page.Speed.baseline()),
                                ("new", page.Speed())):
                start = time.perf_counter()
                page.write_report(run, Path(tmp) / name.split()[0], speed=speed)
                timings[name].append(time.perf_counter() - start)
        # the new path's stages, once
        start = time.perf_counter()
        data = read_run(run)
        read_s = time.perf_counter() - start
        with page.applied(page.Speed()):
            _, jobs, _ = page.plan_sections(data)
            processes = page.Speed().processes(len(jobs))
            start = time.perf_counter()
            page.draw_figures(data, jobs, Path(tmp) / "stages", processes)
            draw_s = time.perf_counter() - start
        same = all((Path(tmp) / "baseline" / p.name).read_bytes() == p.read_bytes()
                   for p in sorted((Path(tmp) / "new").glob("*.csv")))
        base = statistics.median(timings["baseline (every speed-up off)"])
        print(f"  report of {run} ({data.samples} samples), median of {args.repeat}:")
        for name, seconds in timings.items():
            t = statistics.median(seconds)
            print(f"  {name:<30} {t:6.2f} s  {base / t:5.2f}x faster than the baseline")
        print(f"  new path: reading the bag {read_s:.2f} s, figures and CSVs {draw_s:.2f} s "
              f"({len(jobs)} figures on {processes} process{'es' if processes > 1 else ''})")
        print(f"  CSVs of both byte-identical: {'yes' if same else 'NO'}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
