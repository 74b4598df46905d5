"""Benchmark: ``arm process`` sweeps of whole copies of the shipped sample on local workers and
on a local Dask cluster, against one worker, in one run.

Printed: the wall time and the items per minute of ``--copies`` copies of the whole 60 s sample
(60,001 samples each, every stage, a bag per item) with one local worker (the baseline),
``--jobs`` local workers and a local Dask cluster of ``--jobs`` worker processes, and the
speed-ups against the baseline. A corrupt input rides along and must fail alone, named.

It also checks what the sweep promises at this size: every copy's bag holds the same bytes on
every per-sample and impedance topic, whichever worker or backend wrote it, and the 12 frozen
instants are there; any difference exits 1. (The same property on a 3 s log, 8 copies on two
workers and on Dask, is a test: ``tests/test_sweep.py``.)

Run: ``make bench`` or ``.venv/bin/python bench/bench_sweep.py [--copies 8] [--jobs 2]``.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

from lever_trace import SAMPLE

from arm_bringup import sweep
from arm_rostools.bags import BagReader

TOPICS = ["/inceptor/collective", "/arm/joint_kinematics", "/arm/joint_torques",
          "/arm/muscle_activations", "/arm/impedance/lever", "/arm/impedance/stiffness",
          "/arm/impedance/damping"]


def _inputs(folder: Path, copies: int) -> list[Path]:
    """``copies`` copies of the sample in their own folders, and a corrupt log last."""
    out = []
    for k in range(copies):
        (folder / f"in{k}").mkdir(parents=True)
        out.append(Path(shutil.copy(SAMPLE, folder / f"in{k}" / SAMPLE.name)))
    lines = SAMPLE.read_text().splitlines()
    bad = folder / "corrupt.csv"
    bad.write_text("\n".join(lines[:200] + ["12.34,not-a-number"] + lines[200:300]) + "\n")
    return [*out, bad]


def _payloads(bag: Path) -> dict[str, list[bytes]]:
    got: dict[str, list[bytes]] = {t: [] for t in TOPICS}
    for m in BagReader(bag).messages(TOPICS):
        got[m.topic].append(bytes(m.data))
    return got


def _sweep(folder: Path, copies: int, **where) -> tuple[float, dict[str, list[bytes]]]:
    """Wall time of one sweep, and the payloads every copy shares (exit 1 if they differ)."""
    inputs = _inputs(folder / "in", copies)
    start = time.perf_counter()
    results = sweep.run_sweep(sweep.items(inputs, sweep.SweepSpec()), folder / "out", **where)
    wall = time.perf_counter() - start
    if [r.ok for r in results] != [True] * copies + [False] or \
            "corrupt.csv" not in (results[-1].error or ""):
        sys.exit(f"bench_sweep: {where or 'one worker'}: the corrupt input did not fail alone: "
                 f"{[(r.ok, r.error) for r in results]}")
    first = _payloads(Path(results[0].bag))
    for r in results[1:copies]:
        if _payloads(Path(r.bag)) != first:
            sys.exit(f"bench_sweep: {r.bag} differs from {results[0].bag}")
    if len(first["/inceptor/collective"]) != 60001 or len(first["/arm/impedance/lever"]) != 12:
        sys.exit("bench_sweep: a copy's bag lacks samples or frozen instants")
    return wall, first


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=8)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    from dask.distributed import LocalCluster

    with tempfile.TemporaryDirectory(prefix="bench_sweep_") as tmp:
        root = Path(tmp)
        base, reference = _sweep(root / "one", args.copies, jobs=1)
        local, got_local = _sweep(root / "local", args.copies, jobs=args.jobs)
        cluster = LocalCluster(n_workers=args.jobs, threads_per_worker=1, processes=True,
                               dashboard_address=None, host="127.0.0.1")
        try:
            dask, got_dask = _sweep(root / "dask", args.copies, cluster=cluster.scheduler_address)
        finally:
            cluster.close()
    if not reference == got_local == got_dask:
        print("bench_sweep: the backends wrote different bags", file=sys.stderr)
        return 1
    print(f"{args.copies} copies of the whole sample (60,001 samples each) and a corrupt input:")
    for name, wall in (("1 local worker (baseline)", base), (f"{args.jobs} local workers", local),
                       (f"Dask, {args.jobs} worker processes", dask)):
        print(f"  {name:<28} {wall:7.1f} s  {60 * args.copies / wall:6.1f} items/min  "
              f"x{base / wall:.2f}")
    print("  bags: byte-identical on every per-sample and impedance topic, across copies and "
          "backends")
    return 0


if __name__ == "__main__":
    sys.exit(main())
