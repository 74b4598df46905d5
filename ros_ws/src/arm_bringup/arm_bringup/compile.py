"""``python -m arm_bringup.compile``: compile every numba kernel once, into the kernel cache.

``make setup`` runs it, so that no user-facing command pays the compile (about 40 s of
LLVM on a fresh machine; a cached load afterwards takes well under a second). The model's,
the IK's, the dynamics' and the impedance's kernels compile in parallel processes (each links
the model's it calls). Cache folders of older kernel sources are removed. Exit 1 if a compile
fails.
"""

from __future__ import annotations

import importlib
import shutil
import sys
import time
from concurrent.futures import ProcessPoolExecutor

#: (package, module with warm_up()) for every package with kernels, upstream first.
WARM_UPS = (("arm_model", "arm_model.warmup"), ("arm_ik", "arm_ik.warmup"),
            ("arm_dynamics", "arm_dynamics.warmup"), ("arm_impedance", "arm_impedance.warmup"))


def _warm(module: str) -> float:
    start = time.perf_counter()
    importlib.import_module(module).warm_up()
    return time.perf_counter() - start


def _kernel_sets():
    from arm_dynamics.kernels.jit import kernel as dynamics_kernels
    from arm_ik.kernels.jit import kernel as ik_kernels
    from arm_impedance.kernels.jit import kernel as impedance_kernels
    from arm_model.kernels.jit import kernel as model_kernels

    return (model_kernels, ik_kernels, dynamics_kernels, impedance_kernels)


def missing() -> list[str]:
    """Names of the kernel sets with no cache for their current sources (never compiled, or
    edited since: the cache folder is named after a digest of the sources)."""
    return [k.name for k in _kernel_sets()
            if not (k.cache_dir.is_dir() and any(k.cache_dir.rglob("*.nbi")))]


def ensure_compiled(stream=sys.stderr) -> None:
    """Compile the kernels first if their cache is missing (e.g. a kernel source was edited
    without running ``make``), so that no stage node spends its first sample compiling."""
    stale = missing()
    if stale:
        print(f"arm: compiling the numba kernels of {', '.join(stale)} first (their cache is "
              "missing or out of date; about a minute; `make` does this once)", file=stream,
              flush=True)
        if main() != 0:
            raise RuntimeError("the numba kernels did not compile")


def _prune() -> list[str]:
    """Remove cache folders whose digest is not a current one; return their names."""
    from arm_model.kernels.jit import cache_root

    keep = {k.cache_dir.name for k in _kernel_sets()}
    root = cache_root()
    removed = []
    if root.is_dir():
        for folder in root.iterdir():
            if folder.is_dir() and folder.name not in keep:
                shutil.rmtree(folder, ignore_errors=True)
                removed.append(folder.name)
    return removed


def main() -> int:
    start = time.perf_counter()
    try:
        with ProcessPoolExecutor(max_workers=len(WARM_UPS)) as pool:
            futures = [(name, pool.submit(_warm, module)) for name, module in WARM_UPS]
            times = {name: f.result() for name, f in futures}
    except Exception as exc:  # a compile error: say which, no traceback wall
        print(f"arm_bringup.compile: kernel compile failed: {type(exc).__name__}: {exc}",
              file=sys.stderr)
        return 1
    removed = _prune()
    from arm_model.kernels.jit import cache_root

    parts = ", ".join(f"{name} {t:.1f} s" for name, t in times.items())
    print(f"kernels ready in {time.perf_counter() - start:.1f} s ({parts}; cache {cache_root()}"
          + (f"; removed {len(removed)} stale" if removed else "") + ")")
    return 0


if __name__ == "__main__":
    sys.exit(main())
