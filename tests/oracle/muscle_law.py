r"""The muscle constitutive law of the thesis (eqs. 2.15-2.18), as MBDyn's ``muscle pennestri``.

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

All functions are vectorised over numpy arrays of any (broadcastable) shape.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Lengthening velocity ratio above which :math:`f_2` is exactly 1.6 (see module docstring).
V_SATURATION = 0.75
#: Maximum lengthening velocity in optimal lengths per second (thesis 2.3.4).
V0_PER_L0 = 4.0


def f1(x: ArrayLike) -> NDArray[np.float64]:
    """Active force-length factor f1(x), dimensionless; x = l / L0."""
    u = np.asarray(x, dtype=float) - 0.95
    u2 = u * u
    return np.exp(u2 - 40.0 * u2 * u2)


def df1(x: ArrayLike) -> NDArray[np.float64]:
    """Derivative df1/dx."""
    u = np.asarray(x, dtype=float) - 0.95
    u2 = u * u
    return np.exp(u2 - 40.0 * u2 * u2) * (2.0 * u - 160.0 * u2 * u)


def _f2_exponent(v: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
    """Return (mask of unsaturated points, exponent E, dE/dv) with E evaluated where safe."""
    free = v < V_SATURATION
    w = np.where(free, v - 1.0, -1.0)  # dummy -1 where saturated keeps the powers finite
    w2 = w * w
    exponent = 0.1 / w2 - 1.1 / (w2 * w2)
    dexponent = -0.2 / (w2 * w) + 4.4 / (w2 * w2 * w)
    return free, exponent, dexponent


def f2(v: ArrayLike) -> NDArray[np.float64]:
    """Force-velocity factor f2(v), dimensionless; v = dl/dt / V0, lengthening positive."""
    v = np.asarray(v, dtype=float)
    free, exponent, _ = _f2_exponent(v)
    return np.where(free, 1.6 - 1.6 * np.exp(exponent), 1.6)


def df2(v: ArrayLike) -> NDArray[np.float64]:
    """Derivative df2/dv (zero on the saturated branch)."""
    v = np.asarray(v, dtype=float)
    free, exponent, dexponent = _f2_exponent(v)
    return np.where(free, -1.6 * np.exp(exponent) * dexponent, 0.0)


def f3(x: ArrayLike) -> NDArray[np.float64]:
    """Passive (parallel elastic) force-length factor f3(x), dimensionless."""
    u = np.asarray(x, dtype=float) - 0.22
    return 1.3 * np.arctan(0.1 * u**10)


def df3(x: ArrayLike) -> NDArray[np.float64]:
    """Derivative df3/dx = 1.3 u^9 / (1 + 0.01 u^20), u = x - 0.22."""
    u = np.asarray(x, dtype=float) - 0.22
    u9 = u**9
    return 1.3 * u9 / (1.0 + 0.01 * u9 * u9 * u * u)


@dataclass(frozen=True)
class MuscleState:
    """Muscle forces and their partial derivatives, one entry per muscle.

    Attributes:
        force: F [N], shape (n,).
        active: F0 f1 f2 [N], the force at full activation minus the passive part, shape (n,).
        passive: F0 f3 [N], shape (n,).
        dforce_dlength: dF/dl [N/m] at the given activation, shape (n,).
        dforce_dvelocity: dF/d(dl/dt) [N s/m] at the given activation, shape (n,).
    """

    force: NDArray[np.float64]
    active: NDArray[np.float64]
    passive: NDArray[np.float64]
    dforce_dlength: NDArray[np.float64]
    dforce_dvelocity: NDArray[np.float64]


def evaluate(
    length: ArrayLike,
    velocity: ArrayLike,
    activation: ArrayLike,
    optimal_length: ArrayLike,
    peak_force: ArrayLike,
) -> MuscleState:
    r"""Evaluate the muscle law and its analytic derivatives.

    Args:
        length: Musculotendon length l [m], shape (n,).
        velocity: Lengthening velocity dl/dt [m/s], shape (n,).
        activation: Activation a in [0, 1], shape (n,) or scalar.
        optimal_length: L0 [m], shape (n,).
        peak_force: F0 [N], shape (n,).

    Returns:
        Forces and :math:`\partial F/\partial l = F_0 (f_1' f_2 a + f_3') / L_0`,
        :math:`\partial F/\partial \dot l = F_0 f_1 f_2' a / V_0` with :math:`V_0 = 4 L_0`/s.
    """
    L0 = np.asarray(optimal_length, dtype=float)
    F0 = np.asarray(peak_force, dtype=float)
    a = np.asarray(activation, dtype=float)
    V0 = V0_PER_L0 * L0
    x = np.asarray(length, dtype=float) / L0
    v = np.asarray(velocity, dtype=float) / V0
    g1, g2, g3 = f1(x), f2(v), f3(x)
    active = F0 * g1 * g2
    passive = F0 * g3
    return MuscleState(
        force=active * a + passive,
        active=active,
        passive=passive,
        dforce_dlength=F0 * (df1(x) * g2 * a + df3(x)) / L0,
        dforce_dvelocity=F0 * g1 * df2(v) * a / V0,
    )


def passive_energy(length: ArrayLike, optimal_length: ArrayLike, peak_force: ArrayLike,
                   slack_ratio: float = 0.22) -> NDArray[np.float64]:
    r"""Passive elastic energy :math:`\int_{x_s L_0}^{l} F_0 f_3(s/L_0)\,ds` [J].

    The lower limit is the zero of :math:`f_3` (x = 0.22), where the parallel element is slack.
    Evaluated with composite Gauss-Legendre quadrature (8 equal panels of 16 points), exact to
    rounding (relative error ~1e-16) for 0 <= x <= 3. A single 16-point rule is not: the
    integrand has complex poles at |x - 0.22| = 10**0.1, 0.2 from the real axis, and one panel
    over [0.22, 1.8] is off by 3e-6 relative (its derivative by 2e-4 against F0 f3).
    """
    L0 = np.asarray(optimal_length, dtype=float)
    F0 = np.asarray(peak_force, dtype=float)
    x = np.asarray(length, dtype=float) / L0
    nodes, weights = np.polynomial.legendre.leggauss(16)
    panels = 8
    step = (x - slack_ratio) / panels
    starts = slack_ratio + step[..., None] * np.arange(panels)  # (..., panels)
    s = starts[..., None] + (0.5 * step)[..., None, None] * (nodes + 1.0)  # (..., panels, 16)
    integral = 0.5 * step * np.sum(weights * f3(s), axis=(-2, -1))
    return F0 * L0 * integral
