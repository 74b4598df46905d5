"""The ``kernel`` decorator: numba ``njit(cache=True)`` with a cache that cannot go stale.

numba keys a cached function by its own source file only, so a kernel that calls a kernel of
another file keeps its old machine code when only the callee changes. Here every package's
kernels share one cache folder named after a digest of *all* the kernel sources they depend
on (their own ``kernels`` folder plus the digests of the kernel sets they call into): any
edit moves them to a fresh folder and they are compiled again, never mixed.

Where the cache lives (first that applies):

1. ``$ARM_KERNEL_CACHE`` (a writable folder of your choice);
2. ``<sys.prefix>/var/arm-kernels``, i.e. inside the virtual environment that ``make setup``
   creates (so a fresh clone and CI find it after set-up, and ``make clean`` removes it);
3. ``$XDG_CACHE_HOME/arm-kernels`` (default ``~/.cache/arm-kernels``) when the interpreter's
   prefix is not writable (a system-wide install).

``make setup`` compiles every kernel once (``python -m arm_bringup.compile``), so no user-facing
command pays the compile. With ``NUMBA_DISABLE_JIT=1`` the kernels run as plain Python (slowly)
for debugging and coverage.
"""

from __future__ import annotations

import hashlib
import os
import sys
from collections.abc import Callable, Iterable
from pathlib import Path

import numba
from numba.core import config as numba_config


def _writable(folder: Path) -> bool:
    probe = folder
    while not probe.exists():
        if probe.parent == probe:
            return False
        probe = probe.parent
    return os.access(probe, os.W_OK)


def cache_root() -> Path:
    """The folder that holds every kernel set's cache (see the module docstring)."""
    chosen = os.environ.get("ARM_KERNEL_CACHE")
    if chosen:
        return Path(chosen).expanduser()
    in_prefix = Path(sys.prefix) / "var" / "arm-kernels"
    if _writable(in_prefix):
        return in_prefix
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "arm-kernels"


def source_digest(folder: Path, upstream: Iterable[str] = ()) -> str:
    """SHA-256 (16 hex digits) of the ``*.py`` files of ``folder`` and the ``upstream``
    digests."""
    h = hashlib.sha256()
    for path in sorted(folder.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    for digest in upstream:
        h.update(digest.encode())
    return h.hexdigest()[:16]


class KernelSet:
    """The kernels of one package: ``@kernels`` compiles a function with the set's cache.

    Args:
        name: The package (names the cache folder).
        folder: The package's ``kernels`` folder (its sources make the digest).
        upstream: The kernel sets these kernels call into.
    """

    def __init__(self, name: str, folder: Path, upstream: Iterable[KernelSet] = ()) -> None:
        self.name = name
        self.digest = source_digest(Path(folder), (u.digest for u in upstream))
        self.cache_dir = cache_root() / f"{name}-{self.digest}"

    def __call__(self, function: Callable) -> Callable:
        return self._jit(function)

    def inlined(self, function: Callable) -> Callable:
        """A kernel that is inlined into its callers at numba IR level instead of being
        compiled on its own (for the large bodies called from one or two kernels only: each
        separately compiled kernel is optimized again inside every caller, and that repeated
        LLVM work is most of the set-up's compile time)."""
        return self._jit(function, inline="always")

    def _jit(self, function: Callable, **options) -> Callable:
        # numba reads config.CACHE_DIR when the dispatcher creates its cache: set it for this
        # one decoration only, so other numba users in the process keep their own setting.
        saved = numba_config.CACHE_DIR
        numba_config.CACHE_DIR = str(self.cache_dir)
        try:
            # error_model="numpy": a division by zero gives inf/nan as in numpy (the callers
            # check finiteness), not a ZeroDivisionError from inside compiled code.
            return numba.njit(cache=True, nogil=True, error_model="numpy", **options)(function)
        finally:
            numba_config.CACHE_DIR = saved


#: The kernels of ``arm_model`` (this folder).
kernel = KernelSet("arm_model", Path(__file__).parent)
