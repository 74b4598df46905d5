"""``python -m arm_bringup.compile``: compile every numba kernel once, into the kernel cache.

``make setup`` runs it, so that no user-facing command pays the compile (a cached load
afterwards takes well under a second). Every package with kernels is one entry of
:data:`KERNELS`. The sets compile in one process per core, each started as soon as the sets
it calls are compiled, so that it loads their machine code from the cache instead of
compiling it again (when all four started at once, each compiled the model's kernels it
calls: a quarter more CPU time in all); a core that would otherwise idle starts the next set
at once (:func:`_next`). Cache folders of older kernel sources are removed.
Exit 1 if a compile fails.
"""

from __future__ import annotations

import importlib
import os
import shutil
import sys
import time
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # numba is imported where a kernel set is loaded, not with this module
    from arm_model.kernels.jit import KernelSet


@dataclass(frozen=True)
class KernelPackage:
    """One package with numba kernels: its :class:`~arm_model.kernels.jit.KernelSet` and the
    module whose ``warm_up()`` compiles them (calling every kernel with the argument types its
    callers use).

    Attributes:
        name: The package (names the kernel set and its cache folder).
        kernel_set: ``"module:attribute"`` of its ``KernelSet`` (``pkg.kernels.jit:kernel``).
        warm_up: The module with ``warm_up()`` (``pkg.warmup``); if it also has ``PARTS``
            (functions that together do what ``warm_up`` does), these run in parallel
            processes instead.
    """

    name: str
    kernel_set: str
    warm_up: str

    @classmethod
    def of(cls, package: str) -> KernelPackage:
        """The entry of a package laid out as every package with kernels is."""
        return cls(package, f"{package}.kernels.jit:kernel", f"{package}.warmup")

    def load(self) -> KernelSet:
        module, _, attribute = self.kernel_set.partition(":")
        return getattr(importlib.import_module(module), attribute)

    def parts(self) -> list[str]:
        """The functions that compile this set, as ``"module:function"`` references."""
        parts = getattr(importlib.import_module(self.warm_up), "PARTS", None)
        names = [f.__name__ for f in parts] if parts else ["warm_up"]
        return [f"{self.warm_up}:{name}" for name in names]


#: Every package with kernels, upstream first: the one list the compile, the cache check and
#: the pruning of stale caches all read (a kernel set compiled but missing here would have its
#: cache removed right after the compile).
KERNELS: tuple[KernelPackage, ...] = tuple(KernelPackage.of(p) for p in (
    "arm_model", "arm_ik", "arm_dynamics", "arm_impedance"))


def _warm(*references: str) -> float:
    """Call the ``"module:function"`` warm-ups in this process; the seconds it took."""
    start = time.perf_counter()
    for reference in references:
        module, _, function = reference.partition(":")
        getattr(importlib.import_module(module), function)()
    return time.perf_counter() - start


def missing(table: Sequence[KernelPackage] = KERNELS) -> list[str]:
    """Names of the kernel sets with no cache for their current sources (never compiled, or
    edited since: the cache folder is named after a digest of the sources)."""
    return [k.name for k in (e.load() for e in table)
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


def _prune(table: Sequence[KernelPackage] = KERNELS) -> list[str]:
    """Remove the cache folders that are not a current one of ``table``'s kernel sets;
    return their names."""
    from arm_model.kernels.jit import cache_root

    keep = {e.load().cache_dir.name for e in table}
    root = cache_root()
    removed = []
    if root.is_dir():
        for folder in root.iterdir():
            if folder.is_dir() and folder.name not in keep:
                shutil.rmtree(folder, ignore_errors=True)
                removed.append(folder.name)
    return removed


def upstream(entry: KernelPackage) -> list[KernelSet]:
    """The kernel sets ``entry``'s kernels call: the other ``KernelSet`` objects its kernel-set
    module binds (each ``kernels/jit.py`` imports the sets it passes as ``upstream``)."""
    from arm_model.kernels.jit import KernelSet

    own = entry.load()
    module = importlib.import_module(entry.kernel_set.partition(":")[0])
    found = {id(v): v for v in vars(module).values() if isinstance(v, KernelSet) and v is not own}
    return list(found.values())


@dataclass(frozen=True)
class _Task:
    """One warm-up function of one kernel set, run in its own process."""

    entry: KernelPackage
    function: str

    @property
    def label(self) -> str:
        parts = self.entry.parts()
        return self.entry.name if len(parts) == 1 else f"{self.entry.name}:{self.function}"


def _next(pending: list[_Task], done: set[str]) -> _Task:
    """The task to start on a free core: the first whose set's upstream sets are compiled (it
    loads their machine code from the cache), else the first pending one (rather than leave
    the core idle: it compiles the upstream kernels it calls itself, as they all did when
    every set started at once)."""
    for task in pending:
        if all(u.name in done for u in upstream(task.entry)):
            return task
    return pending[0]


class CompileError(RuntimeError):
    """A warm-up failed: which package, and why."""


def _result(future: Future, label: str) -> float:
    try:
        return future.result()
    except Exception as exc:
        raise CompileError(f"{label}: {type(exc).__name__}: {exc}") from exc


def _compile(table: Sequence[KernelPackage], workers: int) -> dict[str, float]:
    """Run the warm-up tasks in ``workers`` processes, each as soon as a process is free
    (:func:`_next`), then every set's whole ``warm_up`` once more in one process: it loads
    what is cached and compiles what is not (a signature that two processes compiled at the
    same time into one index can be lost: the last writer wins). Seconds per task."""
    pending = [_Task(e, f.partition(":")[2]) for e in table for f in e.parts()]
    left = {e.name: len(e.parts()) for e in table}
    done: set[str] = set()
    times: dict[str, float] = {}
    with ProcessPoolExecutor(max_workers=workers) as pool:
        running: dict[Future, _Task] = {}
        while pending or running:
            while pending and len(running) < workers:
                task = _next(pending, done)
                pending.remove(task)
                running[pool.submit(_warm, f"{task.entry.warm_up}:{task.function}")] = task
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                task = running.pop(future)
                times[task.label] = _result(future, task.label)
                left[task.entry.name] -= 1
                if not left[task.entry.name]:
                    done.add(task.entry.name)
        check = pool.submit(_warm, *(f"{e.warm_up}:warm_up" for e in table))
        times["check"] = _result(check, "check")
    return times


def main(table: Sequence[KernelPackage] = KERNELS, workers: int | None = None) -> int:
    """Compile ``table``'s kernels in ``workers`` processes (default: one per core), prune the
    stale caches; 0, or 1 if a compile failed."""
    from arm_model.kernels.jit import cache_root

    start = time.perf_counter()
    try:
        times = _compile(table, workers or max(2, os.cpu_count() or 1))
    except CompileError as exc:  # a compile error: say which, no traceback wall
        print(f"arm_bringup.compile: kernel compile failed: {exc}", file=sys.stderr)
        return 1
    removed = _prune(table)
    parts = ", ".join(f"{name} {t:.1f} s" for name, t in times.items())
    print(f"kernels ready in {time.perf_counter() - start:.1f} s ({parts}; cache {cache_root()}"
          + (f"; removed {len(removed)} stale" if removed else "") + ")")
    return 0


if __name__ == "__main__":
    sys.exit(main())
