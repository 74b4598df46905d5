r"""Ergonomic joint springs (thesis eqs. 3.16-3.19).

For each joint, with mid-range :math:`\theta_M = (\theta_{max} + \theta_{min})/2` and half-range
:math:`\Delta\theta = (\theta_{max} - \theta_{min})/2` (eq. 3.17), the normalised distance
:math:`\varepsilon = (q - \theta_M)/\Delta\theta` carries the energy

.. math::

    E_p(q) = \sum_i w_{1,i} \frac{\varepsilon_i^2}{2} + w_{2,i} \frac{\varepsilon_i^n}{n},

whose force in :math:`\varepsilon` is eq. 3.19, :math:`f = w_1 \varepsilon + w_2 \varepsilon^{n-1}`:
the linear term keeps the Hessian positive definite at mid-range, the higher even power
(default n = 6, as the thesis' quintic force law, eq. 3.37) stiffens the spring near the limits
of the physiological range. Weights are dimensionless energies [J] per unit of ε.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kernels import springs as _k


@dataclass(frozen=True)
class ErgonomicSprings:
    """Joint springs about mid-range.

    Attributes:
        lower, upper: Joint range [rad], shape (n,).
        linear: w1 [J], shape (n,) or scalar.
        power: w2 [J], shape (n,) or scalar.
        exponent: n, an even integer >= 4.
    """

    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    linear: NDArray[np.float64]
    power: NDArray[np.float64]
    exponent: int = 6

    @classmethod
    def from_limits(cls, limits: ArrayLike, linear: ArrayLike = 1.0, power: ArrayLike = 1.0,
                    exponent: int = 6) -> ErgonomicSprings:
        """Springs for joint ranges ``limits`` [rad], shape (n, 2)."""
        limits = np.asarray(limits, dtype=float)
        n = limits.shape[0]
        if exponent < 4 or exponent % 2:
            raise ValueError("exponent must be an even integer >= 4")
        return cls(limits[:, 0].copy(), limits[:, 1].copy(),
                   np.broadcast_to(np.asarray(linear, dtype=float), (n,)).copy(),
                   np.broadcast_to(np.asarray(power, dtype=float), (n,)).copy(), exponent)

    @property
    def mid(self) -> NDArray[np.float64]:
        return 0.5 * (self.upper + self.lower)

    @property
    def half_range(self) -> NDArray[np.float64]:
        return 0.5 * (self.upper - self.lower)

    @property
    def data(self) -> _k.SpringData:
        """The kernels' view (contiguous float64 arrays)."""
        f = lambda v: np.ascontiguousarray(v, dtype=np.float64)  # noqa: E731
        return _k.SpringData(f(self.lower), f(self.upper), f(self.linear), f(self.power),
                             int(self.exponent))

    def normalised(self, q: ArrayLike) -> NDArray[np.float64]:
        """ε = (q - θ_M)/Δθ, shape (n,)."""
        return (np.asarray(q, dtype=float) - self.mid) / self.half_range

    def energy(self, q: ArrayLike) -> float:
        """E_p(q) [J]."""
        return float(_k.energy(self.data, np.ascontiguousarray(q, dtype=np.float64)))

    def gradient(self, q: ArrayLike) -> NDArray[np.float64]:
        """dE_p/dq [J/rad], shape (n,)."""
        return _k.gradient(self.data, np.ascontiguousarray(q, dtype=np.float64))

    def hessian(self, q: ArrayLike) -> NDArray[np.float64]:
        """d2E_p/dq2 [J/rad^2], diagonal, shape (n, n); positive definite for w1 > 0."""
        return np.diag(_k.hessian_diagonal(self.data, np.ascontiguousarray(q, dtype=np.float64)))
