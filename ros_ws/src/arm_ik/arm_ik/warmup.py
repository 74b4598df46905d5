"""Compile (or load from the cache) the IK kernels with the argument types the stage uses."""

from __future__ import annotations

import numpy as np


def warm_up() -> None:
    """Solve a few samples through ``step`` and ``track``, and touch the Python API's kernels."""
    from arm_model import ArmModel

    from .cockpit import load_cockpit
    from .solver import solve_kkt
    from .stage import NOMINAL_GUESS
    from .tracker import LeverIK

    cockpit = load_cockpit("collective")
    ik = LeverIK(ArmModel.preset("collective_pilot", cockpit.side), cockpit)
    ik.reset(ik.initial_posture(cockpit.reference_angle, NOMINAL_GUESS))
    a = cockpit.reference_angle
    ik.step(0.0, a, 0.0, 0.0)
    ik.step(0.001, a, 0.0, 0.0)
    ik.track(np.array([0.002, 0.003]), np.full(2, a), np.zeros(2), np.zeros(2))
    cockpit.grip_pose(a)
    cockpit.grip_twist(a, 0.1)
    cockpit.grip_acceleration(a, 0.1, 0.1)
    ik.springs.energy(np.zeros(7))
    ik.springs.gradient(np.zeros(7))
    ik.springs.hessian(np.zeros(7))
    solve_kkt(np.eye(7), np.eye(6, 7), np.ones(7), np.ones(6))
