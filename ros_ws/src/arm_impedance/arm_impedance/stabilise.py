r"""The co-contraction that makes the frozen arm statically stable on the lever (issue 20 item 2).

Along the torque-less co-contraction of :mod:`arm_impedance.tlam`,
:math:`a(f) = a_{min} + f\,k_{max}\,d` (f the fraction of the instant's k_max, d = V b the
smallest direction that raises every muscle by at least 1 per unit k), every joint torque stays
what the static optimisation found, while the muscles' forces, hence K_θ and the geometric term
G = Σ F ∂²l/∂q², grow. :func:`stabilising_level` finds the smallest f at which a variant's
reduced stiffness on the lever's free motions (:func:`arm_impedance.variants.variants`; by
default the full K_θ + G + K_g) becomes positive definite:

1. one compiled batch of :func:`~arm_impedance.tlam.sweep` over ``grid`` evenly spaced f in
   [0, 1] gives the lowest eigenvalue λ(f) of the reduced stiffness at each;
2. f = 0 when λ(0) > 0; none when λ stays ≤ 0 up to k_max (the co-contraction cannot do it
   before a muscle saturates);
3. otherwise bisection between the last grid level with λ ≤ 0 and the first with λ > 0, to
   ``tolerance`` in f. (λ need not be monotonic in f, G grows with the forces too: the grid
   finds the *first* crossing at its resolution, and the result says so with the grid.)

The mean activation increase at f is :math:`f\,k_{max}\,\overline{d}` (the mean over the 25
muscles of d, in activation units). No published value exists to compare this with.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_model import ArmModel

from .errors import ImpedanceInputError
from .linearisation import linearise
from .short_range import short_range_stiffness
from .tlam import sweep
from .variants import VARIANTS, variants

#: Grid levels f in [0, 1] scanned for the first sign change, and the bisection tolerance in f.
DEFAULT_GRID = 41
DEFAULT_TOLERANCE = 1e-6


@dataclass(frozen=True)
class StabilisingLevel:
    """The smallest stabilising co-contraction of one frozen instant.

    Attributes:
        variant: The joint stiffness whose reduced stiffness is made positive (``VARIANTS``).
        k_max: The instant's largest torque-less k before a muscle saturates [activation].
        level: The smallest f = k/k_max with a positive-definite reduced stiffness (0: stable
            at a_min already; None: not stable up to k_max).
        mean_activation_increase: Mean over the muscles of a(f) - a_min (None with level).
        grid: The scanned f (n,) and ``lowest``: λ(f) at each [N m/rad] (n,).
        tolerance: The bisection's tolerance in f.
    """

    variant: str
    k_max: float
    level: float | None
    mean_activation_increase: float | None
    grid: NDArray[np.float64]
    lowest: NDArray[np.float64]
    tolerance: float

    @property
    def stable_at_minimum(self) -> bool:
        return bool(self.lowest[0] > 0.0)


def stabilising_level(model: ArmModel, q: ArrayLike, qd: ArrayLike,
                      minimal_activation: ArrayLike, lever_twist: ArrayLike,
                      variant: str = "full", grid: int = DEFAULT_GRID,
                      tolerance: float = DEFAULT_TOLERANCE,
                      srs_gamma: float = 0.0,
                      base_acceleration: ArrayLike | None = None) -> StabilisingLevel:
    """The smallest TLAM level that makes ``variant`` statically stable (module docstring).

    Args:
        model: The placed arm.
        q, qd: Joint angles [rad] and rates [rad/s] (7,) of the frozen instant.
        minimal_activation: a_min (25,), the static optimisation's.
        lever_twist: g (6,) [m/rad; rad/rad], world frame.
        variant: One of :data:`~arm_impedance.variants.VARIANTS`.
        grid: Evenly spaced levels scanned (≥ 2).
        tolerance: Bisection tolerance in f (> 0).
        srs_gamma: With γ > 0 the short-range stiffness of the active fibres at each level's
            activations is added (:mod:`arm_impedance.short_range`; it grows with f).
        base_acceleration: The cockpit's acceleration [m/s²] (3,) at the instant: gravity's
            stiffness in g − a (:func:`~arm_impedance.linearisation.linearise`); None: g.

    Raises:
        ImpedanceInputError: An unknown variant, a bad grid or tolerance, or the sweep's own.
        TorquelessModeInfeasibleError, SingularLinearisationError: From the sweep.
    """
    return stabilising_levels(model, q, qd, minimal_activation, lever_twist, (variant,), grid,
                              tolerance, srs_gamma, base_acceleration)[0]


def stabilising_levels(model: ArmModel, q: ArrayLike, qd: ArrayLike,
                       minimal_activation: ArrayLike, lever_twist: ArrayLike,
                       variant_names: tuple[str, ...] = VARIANTS, grid: int = DEFAULT_GRID,
                       tolerance: float = DEFAULT_TOLERANCE,
                       srs_gamma: float = 0.0,
                       base_acceleration: ArrayLike | None = None
                       ) -> tuple[StabilisingLevel, ...]:
    """:func:`stabilising_level` of several variants, from one sweep and one evaluation of
    every variant at each grid level (the bisections are each variant's own)."""
    unknown = [v for v in variant_names if v not in VARIANTS]
    if unknown or not variant_names:
        raise ImpedanceInputError(f"unknown variant {unknown[0] if unknown else None!r} (one "
                                  f"of {', '.join(VARIANTS)})")
    if int(grid) != grid or grid < 2 or not (np.isfinite(tolerance) and tolerance > 0.0):
        raise ImpedanceInputError(f"grid must be an integer >= 2 and tolerance > 0, got {grid} "
                                  f"and {tolerance}")
    s = sweep(model, q, qd, minimal_activation, lever_twist, levels=int(grid),
              base_acceleration=base_acceleration)
    direction, k_max = s.combination.direction, s.k_max

    def lowest_of(imp) -> NDArray[np.float64]:
        extra = short_range_stiffness(model, imp.joint, srs_gamma) if srs_gamma else None
        return variants(imp, extra=extra).lowest_stiffness

    def lowest_at(f: float, column: int) -> float:
        a = s.minimal_activation + f * k_max * direction  # the sweep's a(k), unclipped
        return float(lowest_of(linearise(model, s.q, s.qd, a, lever_twist,
                                         base_acceleration=base_acceleration))[column])

    scanned = np.array([lowest_of(s.impedance.instant(i)) for i in range(len(s.levels))])
    out = []
    for name in variant_names:
        column = VARIANTS.index(name)
        lowest = scanned[:, column].copy()
        positive = np.flatnonzero(lowest > 0.0)
        if positive.size == 0:
            level = None
        elif positive[0] == 0:
            level = 0.0
        else:
            lo, hi = float(s.levels[positive[0] - 1]), float(s.levels[positive[0]])
            while hi - lo > tolerance:
                mid = 0.5 * (lo + hi)
                lo, hi = (lo, mid) if lowest_at(mid, column) > 0.0 else (mid, hi)
            level = hi
        increase = None if level is None else float(level * k_max * direction.mean())
        out.append(StabilisingLevel(name, float(k_max), level, increase, s.levels.copy(),
                                    lowest, float(tolerance)))
    return tuple(out)
