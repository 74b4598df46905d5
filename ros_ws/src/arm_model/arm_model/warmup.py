"""Compile (or load from the cache) every model kernel with the argument types the API uses.

Run by ``make setup`` through ``python -m arm_bringup.compile`` (its two halves, ``PARTS``, in
two processes); calling it again only loads the cached machine code.
"""

from __future__ import annotations

import numpy as np


def warm_up() -> None:
    """Call every :class:`~arm_model.ArmModel` entry point once, single and (N, 7)."""
    for part in PARTS:
        part()


def _model():
    from .model import ArmModel

    return ArmModel.preset("thesis_reference", "right")


def warm_up_kinematics() -> None:
    """The poses, Jacobians and muscle paths, single and (N, 7)."""
    model = _model()
    q, qd = np.full(7, 0.2), np.full(7, 0.1)
    stack = np.tile(q, (2, 1))
    model.body_poses(q)
    model.hand_pose(q)
    model.hand_pose(stack)
    model.hand_jacobian(q)
    model.hand_bias(q, qd)
    model.hand_jacobian_derivative(q)
    model.muscle_points(q)
    model.muscle_lengths(q)
    model.muscle_lengths(stack)
    model.muscle_geometry(q)
    model.muscle_length_jacobian(stack)
    model.weighted_length_hessian(q, np.ones(25))
    model.muscle_torques(q, qd, 0.5)


def warm_up_dynamics() -> None:
    """The rigid-body dynamics and energies, single and (N, 7), the muscle law, the rotations."""
    from . import muscle_law, rotations

    model = _model()
    q, qd = np.full(7, 0.2), np.full(7, 0.1)
    stack = np.tile(q, (2, 1))
    model.mass_matrix(q)
    model.mass_matrix(stack)
    model.gravity_torque(q)
    model.gravity_torque(stack)
    model.inverse_dynamics(q, qd, qd)
    model.inverse_dynamics(stack, stack, stack)
    model.kinetic_energy(q, qd)
    model.potential_energy(q)
    for f in (muscle_law.f1, muscle_law.df1, muscle_law.f2, muscle_law.df2, muscle_law.f3,
              muscle_law.df3):
        f(1.0)
    rotations.log_so3(rotations.rot_axis(np.array([0.0, 0.0, 1.0]), 0.3)
                      @ rotations.rot_x(0.1) @ rotations.rot_y(0.2) @ rotations.rot_z(0.3))
    rotations.skew(np.ones(3))


#: Halves of :func:`warm_up` that ``arm_bringup.compile`` runs in two processes at once: every
#: other kernel set calls the model's, so the model's compile is on the path of all of them.
#: Both compile the callees they share (the forward kinematics, the rotations).
PARTS = (warm_up_kinematics, warm_up_dynamics)
