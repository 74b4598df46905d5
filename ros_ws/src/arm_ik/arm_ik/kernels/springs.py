r"""Ergonomic joint springs (thesis eqs. 3.16-3.19), compiled (see :mod:`arm_ik.springs`).

With :math:`\varepsilon_i = (q_i - \theta_{M,i})/\Delta\theta_i` (mid-range :math:`\theta_M`,
half range :math:`\Delta\theta`), linear weights :math:`w_1` and power weights :math:`w_2` [J]
and an even exponent n:

.. math::

    E_p(q) = \sum_i w_{1,i} \varepsilon_i^2/2 + w_{2,i} \varepsilon_i^n/n.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .jit import kernel


class SpringData(NamedTuple):
    """Lower and upper joint limits [rad] (n,), linear and power weights [J] (n,), exponent."""

    lower: np.ndarray
    upper: np.ndarray
    linear: np.ndarray
    power: np.ndarray
    exponent: int


@kernel
def _normalised(springs, q):
    mid = 0.5 * (springs.upper + springs.lower)
    half = 0.5 * (springs.upper - springs.lower)
    return (q - mid) / half, half


@kernel
def energy(springs, q):
    """E_p(q) [J]."""
    e, _ = _normalised(springs, q)
    n = springs.exponent
    return np.sum(springs.linear * e**2 / 2 + springs.power * e**n / n)


@kernel
def gradient(springs, q):
    """dE_p/dq [J/rad] (n,)."""
    e, half = _normalised(springs, q)
    return (springs.linear * e + springs.power * e ** (springs.exponent - 1)) / half


@kernel
def hessian_diagonal(springs, q):
    """Diagonal of d2E_p/dq2 [J/rad^2] (n,), positive for w1 > 0."""
    e, half = _normalised(springs, q)
    n = springs.exponent
    return (springs.linear + (n - 1) * springs.power * e ** (n - 2)) / half**2
