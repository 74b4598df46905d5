r"""Passive pilot models: the collective lever's rotation caused by the cockpit's vertical
acceleration (biodynamic feedthrough), as rational transfer functions.

:math:`H(s) = \Phi(s) / A_z(s) = n(s) / d(s)` [rad per m/s²], Φ the lever rotation (positive
when the grip rises), A_z the cockpit's vertical acceleration (positive up), both in the
cockpit frame (REP 103). A passive pilot is stable and strictly proper (the lever cannot follow
an acceleration step instantaneously). The identified arm's (:mod:`arm_impedance.feedthrough`)
is :math:`b / (m s^2 + r s + k)`; published ones are built with :func:`published`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import PilotModelError


@dataclass(frozen=True)
class PassivePilot:
    """H(s) = n(s)/d(s) [rad per m/s²], coefficients highest power of s first.

    Attributes:
        name: Label for tables and plots.
        numerator: n(s) coefficients (tuple of float).
        denominator: d(s) coefficients (tuple of float), degree above n's.
        source: Where it comes from (a citation, or the run and instant it was identified at).
    """

    name: str
    numerator: tuple
    denominator: tuple
    source: str = ""

    def __post_init__(self) -> None:
        num = np.trim_zeros(np.asarray(self.numerator, dtype=float), "f")
        den = np.trim_zeros(np.asarray(self.denominator, dtype=float), "f")
        if not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
            raise PilotModelError(f"{self.name}: transfer function coefficients must be finite")
        if den.size < 2:
            raise PilotModelError(f"{self.name}: the denominator needs a degree of at least 1")
        if num.size >= den.size:
            raise PilotModelError(f"{self.name}: not strictly proper (numerator degree "
                                  f"{num.size - 1}, denominator degree {den.size - 1})")
        if den[-1] == 0.0:
            raise PilotModelError(f"{self.name}: a pole at s = 0 (no static equilibrium)")
        poles = np.roots(den)
        if np.any(poles.real >= 0.0):
            raise PilotModelError(f"{self.name}: a passive pilot must be stable, poles "
                                  f"{np.array2string(poles, precision=4)}")
        object.__setattr__(self, "numerator", tuple(float(v) for v in num))
        object.__setattr__(self, "denominator", tuple(float(v) for v in den))

    @property
    def dc_gain(self) -> float:
        """H(0) [rad per m/s²]: the lever's static deflection per unit cockpit acceleration."""
        return self.numerator[-1] / self.denominator[-1] if self.numerator else 0.0

    @property
    def poles(self) -> NDArray[np.complex128]:
        """Roots of d(s) [1/s], sorted by imaginary part."""
        return np.sort_complex(np.roots(self.denominator).astype(complex))

    def response(self, frequency_hz: ArrayLike) -> NDArray[np.complex128]:
        """H(2πi f) [rad per m/s²] at frequencies f [Hz] (any shape)."""
        s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
        return np.polyval(self.numerator, s) / np.polyval(self.denominator, s)

    def scaled(self, gain: float, name: str | None = None, source: str | None = None
               ) -> PassivePilot:
        """gain × H(s)."""
        if not math.isfinite(gain):
            raise PilotModelError(f"{self.name}: the gain must be finite, got {gain}")
        return PassivePilot(name or self.name, tuple(gain * v for v in self.numerator),
                            self.denominator, self.source if source is None else source)

    def state_space(self) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                   NDArray[np.float64]]:
        """(A (n, n), B (n, 1), C (1, n)) with H(s) = C (sI − A)⁻¹ B (no feedthrough term):
        the controllable canonical form, with the denominator made monic."""
        den = np.asarray(self.denominator)
        num = np.asarray(self.numerator) / den[0]
        den = den / den[0]
        n = den.size - 1
        a = np.zeros((n, n))
        a[0, :] = -den[1:]
        a[1:, :-1] = np.eye(n - 1)
        b = np.zeros((n, 1))
        b[0, 0] = 1.0
        c = np.zeros((1, n))
        c[0, n - num.size:] = num
        return a, b, c


def second_order(name: str, gain: float, mass: float, damping: float, stiffness: float,
                 source: str = "") -> PassivePilot:
    """b / (m s² + r s + k): a lever-level mass-spring-damper driven by a torque b per unit
    acceleration [N m per m/s²] (m [kg m²], r [N m s/rad], k [N m/rad], all positive).

    Raises:
        PilotModelError: m, r or k not positive and finite, or b not finite.
    """
    for key, value in (("mass", mass), ("damping", damping), ("stiffness", stiffness)):
        if not (math.isfinite(value) and value > 0.0):
            raise PilotModelError(f"{name}: {key} must be positive and finite, got {value}")
    return PassivePilot(name, (float(gain),), (float(mass), float(damping), float(stiffness)),
                        source)
