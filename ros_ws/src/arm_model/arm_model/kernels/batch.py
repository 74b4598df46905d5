"""Compiled loops over many postures: (N, 7) joint arrays in, stacked results out.

For reports and studies that evaluate a whole trajectory at once; one call, no Python per
sample. Same units and internal frame as the single-posture kernels they loop over.
"""

from __future__ import annotations

import numpy as np

from .dynamics import gravity_torque, inverse_dynamics, mass_matrix
from .jit import kernel
from .kinematics import forward, grip_point
from .muscles import muscle_jacobian


@kernel
def hand_poses(arm, q):
    """Grip points [m] (N, 3) and hand orientations (N, 3, 3) at postures ``q`` (N, 7)."""
    n = q.shape[0]
    points, rotations = np.empty((n, 3)), np.empty((n, 3, 3))
    for k in range(n):
        f = forward(arm, q[k])
        points[k] = grip_point(arm, f)
        rotations[k] = f.rotation[4]
    return points, rotations


@kernel
def muscle_jacobians(arm, q):
    """Muscle lengths [m] (N, 25) and length Jacobians [m/rad] (N, 25, 7)."""
    n, m = q.shape[0], arm.optimal_length.shape[0]
    lengths, jacobians = np.empty((n, m)), np.empty((n, m, 7))
    for k in range(n):
        lengths[k], jacobians[k] = muscle_jacobian(arm, forward(arm, q[k]))
    return lengths, jacobians


@kernel
def mass_matrices(arm, q):
    """M(q) [kg m^2] (N, 7, 7)."""
    out = np.empty((q.shape[0], 7, 7))
    for k in range(q.shape[0]):
        out[k] = mass_matrix(arm, forward(arm, q[k]))
    return out


@kernel
def gravity_torques(arm, q, field):
    """g(q) [N m] (N, 7) for the field f [m/s^2] (3,)."""
    out = np.empty((q.shape[0], 7))
    for k in range(q.shape[0]):
        out[k] = gravity_torque(arm, forward(arm, q[k]), field)
    return out


@kernel
def inverse_dynamics_many(arm, q, qd, qdd, field):
    """Joint torques M qdd + h + g [N m] (N, 7); ``field`` (N, 3) [m/s^2], one row per sample."""
    out = np.empty((q.shape[0], 7))
    for k in range(q.shape[0]):
        out[k] = inverse_dynamics(arm, forward(arm, q[k]), qd[k], qdd[k], field[k])[0]
    return out
