r"""Small dense linear algebra for the per-sample kernels: LU with partial pivoting and the
equality-constrained quadratic (KKT) solve. n <= ~40, so hand-written loops beat a LAPACK call.
"""

from __future__ import annotations

import numpy as np

from .jit import kernel


@kernel.inlined
def dot(a, b):
    """a . b for vectors of one length."""
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


@kernel.inlined
def matvec(a, x):
    """a @ x for a (m, n) matrix and an (n,) vector (a loop: at these sizes numba's BLAS call
    costs more than the product)."""
    m, n = a.shape
    out = np.empty(m)
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += a[i, j] * x[j]
        out[i] = s
    return out


@kernel.inlined
def vecmat(x, a):
    """x @ a (that is a^T x) for an (m,) vector and an (m, n) matrix."""
    m, n = a.shape
    out = np.zeros(n)
    for i in range(m):
        for j in range(n):
            out[j] += x[i] * a[i, j]
    return out


@kernel
def lu_factor(a):
    """LU factors (n, n) and pivots (n,) of ``a`` (partial pivoting; ``a`` is not modified).
    A zero pivot is left in place: the solve then gives inf/nan, which callers check."""
    n = a.shape[0]
    lu = a.copy()
    piv = np.arange(n)
    for k in range(n):
        p = k
        best = abs(lu[k, k])
        for i in range(k + 1, n):
            if abs(lu[i, k]) > best:
                best, p = abs(lu[i, k]), i
        if p != k:
            for j in range(n):
                lu[k, j], lu[p, j] = lu[p, j], lu[k, j]
            piv[k], piv[p] = piv[p], piv[k]
        pivot = lu[k, k]
        if pivot == 0.0:
            continue
        for i in range(k + 1, n):
            f = lu[i, k] / pivot
            lu[i, k] = f
            for j in range(k + 1, n):
                lu[i, j] -= f * lu[k, j]
    return lu, piv


@kernel
def lu_solve(lu, piv, b):
    """x with A x = b from :func:`lu_factor`'s factors; b (n,)."""
    n = lu.shape[0]
    x = np.empty(n)
    for i in range(n):
        x[i] = b[piv[i]]
    for i in range(n):
        s = x[i]
        for j in range(i):
            s -= lu[i, j] * x[j]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for j in range(i + 1, n):
            s -= lu[i, j] * x[j]
        x[i] = s / lu[i, i]
    return x


@kernel
def solve_kkt(hessian, jacobian, linear, rhs):
    r"""Solve :math:`\begin{bmatrix} H & J^T \\ J & 0\end{bmatrix} [x; \lambda] = [g; b]`,
    i.e. :math:`\min \tfrac12 x^T H x - g^T x` s.t. :math:`J x = b`.

    One step of iterative refinement (on the same factors) brings the constraint residual to
    rounding level. Shapes: H (n, n), J (m, n), g (n,), b (m,); returns x (n,), lambda (m,).
    """
    n, m = hessian.shape[0], jacobian.shape[0]
    kkt = np.zeros((n + m, n + m))
    kkt[:n, :n] = hessian
    kkt[:n, n:] = jacobian.T
    kkt[n:, :n] = jacobian
    b = np.empty(n + m)
    b[:n] = linear
    b[n:] = rhs
    lu, piv = lu_factor(kkt)
    x = lu_solve(lu, piv, b)
    x += lu_solve(lu, piv, b - matvec(kkt, x))
    return x[:n].copy(), x[n:].copy()
