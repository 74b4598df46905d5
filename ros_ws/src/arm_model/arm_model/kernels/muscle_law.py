r"""The muscle constitutive law of the thesis (eqs. 2.15-2.18), as MBDyn's ``muscle pennestri``,
compiled; scalar functions plus the 25-muscle evaluation.

With :math:`x = l/L_0` (length ratio) and :math:`v = \dot l / V_0` (lengthening positive,
:math:`V_0 = 4 L_0` per second, thesis 2.3.4):

.. math::

    f_1(x) &= \exp\left(-40 (x - 0.95)^4 + (x - 0.95)^2\right)               \\
    f_2(v) &= 1.6 - 1.6 \exp\left(\frac{0.1}{(v - 1)^2} - \frac{1.1}{(v - 1)^4}\right) \\
    f_3(x) &= 1.3 \arctan\left(0.1 (x - 0.22)^{10}\right)                      \\
    F &= F_0 (f_1 f_2 a + f_3)

Saturation of :math:`f_2`. The exponent tends to :math:`-\infty` as :math:`v \to 1`, so
:math:`f_2 \to 1.6` with every derivative tending to zero: the formula has a removable
singularity, and continuing it by the constant 1.6 is :math:`C^\infty`. For
:math:`v \ge v_{sat} = 0.75` the exponential is below ``1e-120`` (and its derivative below
``1e-115``), so returning exactly 1.6 and 0 there changes nothing representable while it
avoids ``0 * inf`` and the non-physical fall of the raw formula beyond :math:`v = 1`.
Fast lengthening therefore saturates at 1.6 F0 (the eccentric plateau); fast shortening
tends to zero force as the formula says.
"""

from __future__ import annotations

import numpy as np

from .jit import kernel

#: Lengthening velocity ratio above which :math:`f_2` is exactly 1.6 (see module docstring).
V_SATURATION = 0.75
#: Maximum lengthening velocity in optimal lengths per second (thesis 2.3.4).
V0_PER_L0 = 4.0


@kernel
def f1(x):
    """Active force-length factor f1(x), dimensionless; x = l / L0."""
    u = x - 0.95
    u2 = u * u
    return np.exp(u2 - 40.0 * u2 * u2)


@kernel
def df1(x):
    """Derivative df1/dx."""
    u = x - 0.95
    u2 = u * u
    return np.exp(u2 - 40.0 * u2 * u2) * (2.0 * u - 160.0 * u2 * u)


@kernel
def f2(v):
    """Force-velocity factor f2(v), dimensionless; v = dl/dt / V0, lengthening positive."""
    if not v < V_SATURATION:
        return 1.6
    w2 = (v - 1.0) * (v - 1.0)
    return 1.6 - 1.6 * np.exp(0.1 / w2 - 1.1 / (w2 * w2))


@kernel
def df2(v):
    """Derivative df2/dv (zero on the saturated branch)."""
    if not v < V_SATURATION:
        return 0.0
    w = v - 1.0
    w2 = w * w
    exponent = 0.1 / w2 - 1.1 / (w2 * w2)
    return -1.6 * np.exp(exponent) * (-0.2 / (w2 * w) + 4.4 / (w2 * w2 * w))


@kernel
def f3(x):
    """Passive (parallel elastic) force-length factor f3(x), dimensionless."""
    u = x - 0.22
    return 1.3 * np.arctan(0.1 * u**10)


@kernel
def df3(x):
    """Derivative df3/dx = 1.3 u^9 / (1 + 0.01 u^20), u = x - 0.22."""
    u = x - 0.22
    u9 = u**9
    return 1.3 * u9 / (1.0 + 0.01 * u9 * u9 * u * u)


@kernel
def evaluate(length, velocity, activation, optimal_length, peak_force):
    r"""Forces and their partial derivatives of n muscles.

    Args:
        length: l [m] (n,); velocity: dl/dt [m/s] (n,); activation: a (n,);
        optimal_length: L0 [m] (n,); peak_force: F0 [N] (n,).

    Returns:
        (force F, active F0 f1 f2, passive F0 f3, dF/dl [N/m], dF/d(dl/dt) [N s/m]), each (n,),
        with :math:`\partial F/\partial l = F_0 (f_1' f_2 a + f_3') / L_0` and
        :math:`\partial F/\partial \dot l = F_0 f_1 f_2' a / V_0`, :math:`V_0 = 4 L_0`/s.
    """
    n = length.shape[0]
    force, active, passive = np.empty(n), np.empty(n), np.empty(n)
    dlength, dvelocity = np.empty(n), np.empty(n)
    for i in range(n):
        L0, F0, a = optimal_length[i], peak_force[i], activation[i]
        V0 = V0_PER_L0 * L0
        x, v = length[i] / L0, velocity[i] / V0
        g1, g2 = f1(x), f2(v)
        active[i] = F0 * g1 * g2
        passive[i] = F0 * f3(x)
        force[i] = active[i] * a + passive[i]
        dlength[i] = F0 * (df1(x) * g2 * a + df3(x)) / L0
        dvelocity[i] = F0 * g1 * df2(v) * a / V0
    return force, active, passive, dlength, dvelocity


@kernel
def passive_forces(length, optimal_length, peak_force):
    """Passive forces F0 f3(l/L0) [N] and their stiffnesses F0 f3'(l/L0)/L0 [N/m], each (n,)."""
    n = length.shape[0]
    force, stiffness = np.empty(n), np.empty(n)
    for i in range(n):
        x = length[i] / optimal_length[i]
        force[i] = peak_force[i] * f3(x)
        stiffness[i] = peak_force[i] * df3(x) / optimal_length[i]
    return force, stiffness


@kernel
def _map(which, x):
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        if which == 0:
            out[i] = f1(x[i])
        elif which == 1:
            out[i] = df1(x[i])
        elif which == 2:
            out[i] = f2(x[i])
        elif which == 3:
            out[i] = df2(x[i])
        elif which == 4:
            out[i] = f3(x[i])
        else:
            out[i] = df3(x[i])
    return out


def elementwise(which: int, x) -> np.ndarray:
    """Apply factor ``which`` (0 f1, 1 df1, 2 f2, 3 df2, 4 f3, 5 df3) to an array of any shape."""
    arr = np.asarray(x, dtype=np.float64)
    return _map(which, np.ascontiguousarray(arr).reshape(-1)).reshape(arr.shape)
