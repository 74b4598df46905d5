"""Compile (or load from the cache) the impedance kernels with the argument types the API uses."""

from __future__ import annotations

import numpy as np


def warm_up() -> None:
    """Linearise one instant and a two-instant stack, with and without a lever twist; call the
    bordered solve and the transport once."""
    from arm_model import ArmModel

    from .linearisation import hand_matrix, linearise, transport

    model = ArmModel.preset("collective_pilot", "left")
    q = np.radians([-30.0, 88.0, -20.0, -30.0, 50.0, 20.0, 0.0])
    a = np.full(25, 0.05)
    twist = np.array([0.0, 0.0, 0.2, 0.0, -1.0, 0.0])
    one = linearise(model, q, np.zeros(7), a, twist)
    linearise(model, np.stack([q, q]), np.zeros((2, 7)), np.stack([a, a]))
    hand_matrix(one.joint.stiffness, one.hand.jacobian)
    transport(one.hand.stiffness, np.array([0.0, 0.0, 0.1]))
