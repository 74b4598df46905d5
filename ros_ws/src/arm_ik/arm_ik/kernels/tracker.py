r"""One IK sample along an imposed lever motion, compiled whole: positions, then velocities,
then accelerations (see :mod:`arm_ik.tracker` for the method and its first-sample rule).

At sample k (step h) with the imposed grip pose, twist and acceleration:

1. position level from the Taylor prediction :math:`q_{k-1} + h\dot q_{k-1} + h^2\ddot q_{k-1}/2`
   (the objective stays anchored at :math:`q_{k-1}`, M frozen there);
2. velocity level with :math:`\dot q_0 = (q_k - q_{k-1})/h`, :math:`\dot q_{prev} = \dot q_{k-1}`;
3. acceleration level with :math:`\ddot q_0 = (\dot q_k - \dot q_{k-1})/h`,
   :math:`\ddot q_{prev} = \ddot q_{k-1}`.

Failures come back as a status code (``STATUS_*``) with details in ``info``; the state is
updated only by a sample that succeeded.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from arm_model.kernels.dynamics import mass_matrix
from arm_model.kernels.kinematics import forward, hand_bias, hand_jacobian
from arm_model.kernels.linalg import dot, solve_kkt

from .jit import kernel
from .lever import grip_acceleration, grip_pose, grip_twist
from .solver import acceleration, lagrangian_hessian, position, velocity

#: The sample was solved.
STATUS_OK = 0
#: Newton did not converge (info[0]: the last max |task error|).
STATUS_NOT_CONVERGED = 1
#: The grip is beyond the arm's reach (info[0]: its distance from the shoulder [m]).
STATUS_UNREACHABLE = 2
#: The grip moved farther than max_grip_step in one sample (info[0]: the distance [m]).
STATUS_JUMP = 3
#: The sample time does not increase (info[0]: t, info[1]: the previous t [s]).
STATUS_TIME = 4
#: Non-finite joint kinematics came out.
STATUS_NOT_FINITE = 5


class IKState(NamedTuple):
    """The tracker's memory between samples, mutated in place by a successful sample.

    Attributes:
        q, qd, qdd: The last solved sample [rad, rad/s, rad/s^2] (7,).
        t: Its time [s] (1,) (nan: no history; the next sample is a first sample).
        grip: Its grip position [m] (3,).
        multipliers: Its position-level multipliers (6,).
        mass: M at its posture (7, 7).
        flags: (have grip, have multipliers, have mass) as 0/1 (3,).
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    t: np.ndarray
    grip: np.ndarray
    multipliers: np.ndarray
    mass: np.ndarray
    flags: np.ndarray


def new_state(q: np.ndarray) -> IKState:
    """A state at posture ``q`` [rad] with no history (zero rates, no multipliers)."""
    return IKState(np.array(q, dtype=np.float64), np.zeros(7), np.zeros(7), np.full(1, np.nan),
                   np.zeros(3), np.zeros(6), np.zeros((7, 7)), np.zeros(3, dtype=np.int64))


@kernel
def reach_status(arm, settings, target_position, info):
    """STATUS_UNREACHABLE (distance in info[0]) if the target is beyond the reach, else OK."""
    d = target_position - arm.shoulder
    distance = np.sqrt(dot(d, d))
    if distance > settings.reach:
        info[0] = distance
        return STATUS_UNREACHABLE
    return STATUS_OK


@kernel
def initial_posture(arm, settings, lever, angle, guess, out, info):
    """The energy minimum on the grip constraint at ``angle`` [rad] (no distance term), from
    ``guess`` [rad] (7,), written to ``out`` (7,). Returns a status."""
    target_position, target_rotation = grip_pose(lever, angle)
    status = reach_status(arm, settings, target_position, info)
    if status != STATUS_OK:
        return status
    mass = mass_matrix(arm, forward(arm, guess))
    ok, q, _, err, _ = position(arm, settings, target_position, target_rotation, guess, guess,
                                mass, np.zeros(6), False, 0.0)
    if not ok:
        info[0] = np.max(np.abs(err))
        return STATUS_NOT_CONVERGED
    out[:] = q
    return STATUS_OK


@kernel.inlined
def step(arm, settings, lever, state, t, angle, rate, acc, out_q, out_qd, out_qdd, residuals,
         info):
    """Solve the sample at time ``t`` [s] for lever angle [rad], rate [rad/s] and acceleration
    [rad/s^2]. Writes q, qd, qdd (7,) and the residuals (3, 6) (position, velocity,
    acceleration level, internal frame); ``info[2]`` holds the Newton iterations. Returns a
    status; ``state`` advances only on STATUS_OK."""
    target_position, target_rotation = grip_pose(lever, angle)
    if state.flags[0]:
        d = target_position - state.grip
        jump = np.sqrt(dot(d, d))
        if jump > settings.max_grip_step:
            info[0] = jump
            return STATUS_JUMP
    status = reach_status(arm, settings, target_position, info)
    if status != STATUS_OK:
        return status
    first = np.isnan(state.t[0])
    h = 0.0
    if not first:
        h = t - state.t[0]
        if not h > 0.0:
            info[0], info[1] = t, state.t[0]
            return STATUS_TIME
    q_prev = state.q
    if state.flags[2]:
        mass_prev = state.mass
    else:
        mass_prev = mass_matrix(arm, forward(arm, q_prev))
    if first:
        q_start = q_prev.copy()
    else:
        q_start = q_prev + h * state.qd + (0.5 * h * h) * state.qdd
    ok, q, iterations, err, lam = position(arm, settings, target_position, target_rotation,
                                           q_start, q_prev, mass_prev, state.multipliers,
                                           state.flags[1] != 0, settings.w_q)
    info[2] = iterations
    if not ok:
        info[0] = np.max(np.abs(err))
        return STATUS_NOT_CONVERGED
    frames = forward(arm, q)
    mass = mass_matrix(arm, frames)
    jac = hand_jacobian(arm, frames)
    twist = grip_twist(lever, angle, rate)
    task_acc = grip_acceleration(lever, angle, rate, acc)
    zeros = np.zeros(7)
    # The first sample's references are the rates of the energy optimum itself (arm_ik.tracker).
    hess = lagrangian_hessian(arm, settings, q, frames, mass, lam) if first else mass
    if first:
        qd_ref, _ = solve_kkt(hess, jac, zeros, twist)
        qd_prev = qd_ref
    else:
        qd_ref, qd_prev = (q - q_prev) / h, state.qd
    qd, vres = velocity(settings, mass, jac, twist, qd_ref, qd_prev)
    bias = hand_bias(arm, frames, qd)
    if first:
        qdd_ref, _ = solve_kkt(hess, jac, zeros, task_acc - bias)
        qdd_prev = qdd_ref
    else:
        qdd_ref, qdd_prev = (qd - state.qd) / h, state.qdd
    qdd, ares = acceleration(settings, mass, jac, bias, task_acc, qdd_ref, qdd_prev)
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)) and np.all(np.isfinite(qdd))):
        return STATUS_NOT_FINITE
    out_q[:], out_qd[:], out_qdd[:] = q, qd, qdd
    residuals[0], residuals[1], residuals[2] = err, vres, ares
    state.q[:], state.qd[:], state.qdd[:] = q, qd, qdd
    state.t[0] = t
    state.grip[:] = target_position
    state.multipliers[:] = lam
    state.mass[:, :] = mass
    state.flags[:] = 1
    return STATUS_OK


@kernel
def track(arm, settings, lever, state, t, angle, rate, acc, q, qd, qdd, residuals,
          iterations, info):
    """:func:`step` over N samples (arrays (N,)), writing q, qd, qdd (N, 7), residuals
    (N, 3, 6) and Newton iterations (N,). Stops at the first failure.

    Returns (samples solved, status of the last one attempted)."""
    for k in range(t.shape[0]):
        status = step(arm, settings, lever, state, t[k], angle[k], rate[k], acc[k], q[k], qd[k],
                      qdd[k], residuals[k], info)
        if status != STATUS_OK:
            return k, status
        iterations[k] = info[2]
    return t.shape[0], STATUS_OK
