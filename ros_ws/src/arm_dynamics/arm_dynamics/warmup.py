"""Compile (or load from the cache) the dynamics kernels with the argument types the stage
uses."""

from __future__ import annotations

import numpy as np


def warm_up() -> None:
    """Solve one sample and a two-sample trajectory of the static optimisation."""
    from arm_model import ArmModel

    from .optimisation import StaticOptimisation

    so = StaticOptimisation(ArmModel.preset("collective_pilot", "left"))
    q = np.radians([-30.0, 88.0, -20.0, -30.0, 50.0, 20.0, 0.0])
    so.solve(q, np.zeros(7), np.zeros(7))
    so.solve_many(np.stack([q, q]), np.zeros((2, 7)), np.zeros((2, 7)))
