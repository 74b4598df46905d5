r"""daqp's C API called from compiled code: one QP per call of ``daqp_quadprog``, warm-started.

daqp (Arnström et al., a dual active-set QP solver in C) is the pip wheel's own shared library;
its symbols are made visible to numba's linker at import (``load_library_permanently``) and
called as ``numba.types.ExternalFunction`` — no Python, no ctypes, between the torque split
and the solution of a sample. The call uses daqp's *public* structs only (``api.h``/``types.h``
of daqp 0.11.0, mirrored below), never its internal workspace; because their layout is a
property of the release, importing this module refuses any other daqp version.

A QP lives in three flat buffers (built by :func:`new_qp`):

- ``fb`` (float64): H (n, n), f (n), A (m - n, n), bupper (m), blower (m), x (n), lam (m), all
  row-major, at the offsets of :func:`offsets`;
- ``ib`` (int32): ``sense`` (m): daqp's constraint flags (1 active, 2 at its lower bound,
  5 equality);
- ``lb`` (int64): the DAQPProblem (10 words), the DAQPResult (8) and the DAQPSettings (17)
  structs.

The first n constraints are the simple bounds of the n variables, the others the rows of A.
:func:`solve` runs daqp on it and leaves the simple bounds' flags at the final working set
(from the multipliers' signs), so the next call on a nearby problem starts from it: usually
one iteration. A failed solve clears them (a cold start next time).
"""

from __future__ import annotations

import importlib.metadata

import daqp
import llvmlite.binding as llvm
import numpy as np
from numba import types

from .jit import kernel

#: The daqp release whose public structs are mirrored here (requirements.txt pins it).
DAQP_VERSION = "0.11.0"
_installed = importlib.metadata.version("daqp")
if _installed != DAQP_VERSION:
    raise ImportError(f"arm_dynamics calls daqp {DAQP_VERSION}'s C API, found daqp {_installed} "
                      f"(pip install daqp=={DAQP_VERSION}, as requirements.txt pins)")
llvm.load_library_permanently(daqp.__file__)

# void daqp_quadprog(DAQPResult*, DAQPProblem*, DAQPSettings*); pointers as intp (same ABI)
_quadprog = types.ExternalFunction("daqp_quadprog",
                                   types.void(types.intp, types.intp, types.intp))
# void daqp_default_settings(DAQPSettings*)
_default_settings = types.ExternalFunction("daqp_default_settings", types.void(types.intp))

#: daqp's constraint flags and exit flags (constants.h).
ACTIVE, LOWER, EQUALITY = 1, 2, 5
EXIT_OPTIMAL, EXIT_INFEASIBLE, EXIT_ITERLIMIT = 1, -1, -4
#: Words of the structs in ``lb``: DAQPProblem {int n, m, ms; 7 pointers; int nh,
#: problem_type} = 10, DAQPResult {x*, lam*, fval, soft_slack, int exitflag, iter, nodes,
#: (pad), solve_time, setup_time} = 8, DAQPSettings {5 doubles, 2 ints, 11 doubles, 2 ints}
#: = 17.
PROBLEM, RESULT, SETTINGS = 0, 10, 18
STRUCT_WORDS = 35
#: Words (of 8 bytes) of DAQPSettings fields we set: primal_tol, iter_limit (an int beside
#: cycle_tol), eq_reduction (an int beside presolve).
_PRIMAL_TOL, _CYCLE_ITER, _EQ_PRESOLVE = 0, 5, 16
EQ_REDUCTION_OFF = -1


@kernel
def offsets(n, m):
    """Offsets in ``fb`` of H, f, A, bupper, blower, x, lam, and its length."""
    h = 0
    f = h + n * n
    a = f + n
    bu = a + (m - n) * n
    bl = bu + m
    x = bl + m
    lam = x + n
    return h, f, a, bu, bl, x, lam, lam + m


def new_qp(hessian: np.ndarray, equalities: int, primal_tol: float
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The buffers of a QP with Hessian ``hessian`` (n, n), n simple bounds (set to [0, 0],
    the caller writes them) and ``equalities`` equality rows; cost vector zero; daqp's default
    settings with ``primal_tol`` and no equality elimination (the same algorithm at every
    sample)."""
    n = hessian.shape[0]
    m = n + equalities
    h, f, a, bu, bl, x, lam, size = offsets(n, m)
    fb = np.zeros(size)
    fb[h:f] = np.ascontiguousarray(hessian, dtype=np.float64).ravel()
    ib = np.zeros(m, dtype=np.int32)
    ib[n:] = EQUALITY
    lb = np.zeros(STRUCT_WORDS, dtype=np.int64)
    _init_settings(lb, primal_tol)
    return fb, ib, lb


@kernel
def _init_settings(lb, primal_tol):
    _default_settings(lb.ctypes.data + 8 * SETTINGS)
    words = lb[SETTINGS:]
    words.view(np.float64)[_PRIMAL_TOL] = primal_tol
    packed = words[_EQ_PRESOLVE]
    words[_EQ_PRESOLVE] = (packed & ~np.int64(0xFFFFFFFF)) | (EQ_REDUCTION_OFF & 0xFFFFFFFF)


@kernel
def set_iteration_limit(lb, limit):
    """daqp's ``iter_limit`` of the QP (its default is 10,000)."""
    words = lb[SETTINGS:]
    packed = words[_CYCLE_ITER]
    words[_CYCLE_ITER] = (packed & np.int64(0xFFFFFFFF)) | (np.int64(limit) << 32)


@kernel
def _signed32(value):
    v = value & 0xFFFFFFFF
    return v - 0x100000000 if v >= 0x80000000 else v


@kernel.inlined
def solve(fb, ib, lb, n, m):
    """Solve the QP in (fb, ib, lb) (n variables, m constraints) from the working set in its
    flags; x and lam are written into ``fb``. Returns (daqp's exit flag, iterations)."""
    h, f, a, bu, bl, x, lam, _ = offsets(n, m)
    base = fb.ctypes.data
    lb[PROBLEM + 0] = n | (m << 32)
    lb[PROBLEM + 1] = n  # ms: the first n constraints are the variables' bounds
    lb[PROBLEM + 2] = base + 8 * h
    lb[PROBLEM + 3] = base + 8 * f
    lb[PROBLEM + 4] = base + 8 * a
    lb[PROBLEM + 5] = base + 8 * bu
    lb[PROBLEM + 6] = base + 8 * bl
    lb[PROBLEM + 7] = ib.ctypes.data
    lb[PROBLEM + 8] = 0  # no break points (not hierarchical)
    lb[PROBLEM + 9] = 0  # nh = 0, problem_type = 0 (a QP)
    lb[RESULT + 0] = base + 8 * x
    lb[RESULT + 1] = base + 8 * lam
    lb[RESULT + 4] = 0
    address = lb.ctypes.data
    _quadprog(address + 8 * RESULT, address + 8 * PROBLEM, address + 8 * SETTINGS)
    code = lb[RESULT + 4]
    exitflag = _signed32(code)
    iterations = _signed32(code >> 32)
    for i in range(n):
        if exitflag > 0 and fb[lam + i] < 0.0:
            ib[i] = ACTIVE | LOWER
        elif exitflag > 0 and fb[lam + i] > 0.0:
            ib[i] = ACTIVE
        else:
            ib[i] = 0
    return exitflag, iterations
