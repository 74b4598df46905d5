"""Rigid-body dynamics of ArmModel: M, h, g against energies, Lagrange's equations, a pendulum.

kinetic_energy and potential_energy are computed body by body (m v^2 + w^T I w, m g . p_com),
independently of M, h and g, so they are the reference here.

Tolerances (stated per test): exact identities (quadratic forms) at 1e-12 relative; finite
differences in q with h = 1e-6 at 1e-8 absolute (torques ~1-20 N m, FD error ~1e-9);
time derivatives along trajectories by the 5-point (4th-order) central stencil with
dt = 5e-4 at 1e-8 of the power / torque scale (measured errors <= 5e-10 of it).
"""

import numpy as np
import pytest

from arm_model import GRAVITY, ArmModel
from arm_model.rotations import rot_y, rot_z

TRUNK = rot_y(np.radians(-10.0)) @ rot_z(np.radians(15.0))
SHOULDER = np.array([0.05, 0.2, -0.3])


def _models():
    return [
        ("thesis_reference-right", ArmModel.preset("thesis_reference", "right")),
        ("endomorph-left", ArmModel.preset("endomorph", "left")),
        ("collective_pilot-left-placed",
         ArmModel.preset("collective_pilot", "left", shoulder=SHOULDER, trunk_rotation=TRUNK)),
        ("ectomorph-right-placed",
         ArmModel.preset("ectomorph", "right", shoulder=SHOULDER, trunk_rotation=TRUNK)),
    ]


MODELS = _models()


@pytest.fixture(params=range(len(MODELS)), ids=[n for n, _ in MODELS])
def arm(request):
    return MODELS[request.param][1]


def postures(seed, n=5):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-np.pi, np.pi, 7) for _ in range(n)]


def test_mass_matrix_symmetric_positive_definite(arm):
    for q in postures(1):
        m = arm.mass_matrix(q)
        np.testing.assert_array_equal(m, m.T)
        eig = np.linalg.eigvalsh(m)
        assert eig[0] > 1e-6, eig  # kg m^2: every joint moves some inertia
        np.linalg.cholesky(m)


def test_mass_matrix_is_hessian_of_kinetic_energy(arm):
    # T(qd) = 1/2 qd^T M qd exactly, so by polarisation M_ii = 2 T(e_i) and
    # M_ij = T(e_i + e_j) - T(e_i) - T(e_j); no truncation error at all.
    eye = np.eye(7)
    for q in postures(2, 3):
        m = arm.mass_matrix(q)
        t = np.array([arm.kinetic_energy(q, eye[i]) for i in range(7)])
        ref = np.empty((7, 7))
        for i in range(7):
            for j in range(7):
                ref[i, j] = (2 * t[i] if i == j
                             else arm.kinetic_energy(q, eye[i] + eye[j]) - t[i] - t[j])
        np.testing.assert_allclose(m, ref, rtol=0, atol=1e-12 * np.max(np.abs(m)))
        qd = np.random.default_rng(3).normal(size=7)
        assert arm.kinetic_energy(q, qd) == pytest.approx(0.5 * qd @ m @ qd, rel=1e-12)


def test_gravity_torque_is_gradient_of_potential_energy(arm):
    h = 1e-6
    for q in postures(4):
        fd = np.array([(arm.potential_energy(q + h * e) - arm.potential_energy(q - h * e)) / (2 * h)
                       for e in np.eye(7)])
        g = arm.gravity_torque(q)
        np.testing.assert_allclose(g, fd, rtol=0, atol=1e-8)
        assert np.max(np.abs(g)) > 1.0  # N m: a real load, not a trivially zero vector
        tau = arm.inverse_dynamics(q, np.zeros(7), np.zeros(7))
        np.testing.assert_allclose(tau, g, rtol=0, atol=1e-12)


class Trajectory:
    """q(t) = q0 + sum_k A_k sin(w_k t + phi_k), with exact qd and qdd."""

    def __init__(self, seed):
        rng = np.random.default_rng(seed)
        self.q0 = rng.uniform(-1.0, 1.0, 7)
        self.amp = rng.uniform(-0.6, 0.6, (3, 7))
        self.w = rng.uniform(0.5, 6.0, (3, 7))
        self.phi = rng.uniform(0.0, 2 * np.pi, (3, 7))

    def q(self, t):
        return self.q0 + np.sum(self.amp * np.sin(self.w * t + self.phi), axis=0)

    def qd(self, t):
        return np.sum(self.amp * self.w * np.cos(self.w * t + self.phi), axis=0)

    def qdd(self, t):
        return -np.sum(self.amp * self.w**2 * np.sin(self.w * t + self.phi), axis=0)


def _energy(arm, traj, t):
    q = traj.q(t)
    return arm.kinetic_energy(q, traj.qd(t)) + arm.potential_energy(q)


def d_dt(fun, t, dt=5e-4):
    """4th-order central difference: error dt^4 f^(5) / 30 + O(eps f / dt)."""
    return (fun(t - 2 * dt) - 8 * fun(t - dt) + 8 * fun(t + dt) - fun(t + 2 * dt)) / (12 * dt)


def test_energy_balance_along_trajectories(arm):
    # d(T + V)/dt = qd . tau(q, qd, qdd): power of the joint torques.
    for seed in (5, 6, 7):
        traj = Trajectory(seed)
        for t in np.linspace(0.0, 2.0, 7):
            de = d_dt(lambda s, traj=traj: _energy(arm, traj, s), t)
            tau = arm.inverse_dynamics(traj.q(t), traj.qd(t), traj.qdd(t))
            power = traj.qd(t) @ tau
            scale = np.abs(traj.qd(t)) @ np.abs(tau)
            assert power == pytest.approx(de, abs=1e-8 * scale), (seed, t)


def test_lagrange_equations_along_trajectories(arm):
    # tau = d/dt dT/dqd - dT/dq + dV/dq, every term from the energies only. T is quadratic in
    # qd, so dT/dqd_i = (T(qd + e_i) - T(qd - e_i)) / 2 exactly; the rest by central FD.
    eye = np.eye(7)
    h = 1e-6

    def momentum(q, qd):
        return np.array([(arm.kinetic_energy(q, qd + e) - arm.kinetic_energy(q, qd - e)) / 2
                         for e in eye])

    for seed in (8, 9):
        traj = Trajectory(seed)
        for t in (0.3, 1.1):
            q, qd, qdd = traj.q(t), traj.qd(t), traj.qdd(t)
            dp = d_dt(lambda s, traj=traj: momentum(traj.q(s), traj.qd(s)), t)
            dtdq = np.array([(arm.kinetic_energy(q + h * e, qd) - arm.kinetic_energy(q - h * e, qd))
                             / (2 * h) for e in eye])
            dvdq = np.array([(arm.potential_energy(q + h * e) - arm.potential_energy(q - h * e))
                             / (2 * h) for e in eye])
            tau_ref = dp - dtdq + dvdq
            tau, m, hb, g = arm.inverse_dynamics_terms(q, qd, qdd)
            np.testing.assert_allclose(tau, tau_ref, rtol=0, atol=1e-8 * np.max(np.abs(tau_ref)))
            np.testing.assert_allclose(tau, m @ qdd + hb + g, rtol=0, atol=1e-12)
            np.testing.assert_allclose(arm.bias_torque(q, qd), hb, rtol=0, atol=1e-12)


def test_elbow_pendulum_by_hand():
    # thesis_reference, upper arm hanging (q2 = 90 deg), q1 = q3 = 0, forearm palm up with
    # straight wrist (q5 = q6 = q7 = 0): ulna, radius and hand form one rigid body swinging
    # about the elbow axis (humerus y, horizontal, through the elbow centre). Every CoM lies on
    # the ulna-frame x axis: ulna 78 mm, radius 159 mm, hand 250 + 51 = 301 mm; all three body
    # frames are parallel to the ulna frame, so J_yy (Table 3) are about axes parallel to the
    # elbow axis. Parallel axes:
    masses = np.array([0.87, 0.66, 0.53])          # ulna, radius, hand [kg]
    jyy = np.array([5352.0, 3568.0, 3949.0]) * 1e-6  # [kg m^2]
    r = np.array([0.078, 0.159, 0.301])             # [m]
    inertia = np.sum(jyy + masses * r**2)
    moment = np.sum(masses * r)                     # [kg m]
    g0 = 9.80665
    # Forearm direction (-sin q4, 0, -cos q4): CoM height -L_h - r cos q4, V = -m g r cos q4 + c,
    # so the holding torque is dV/dq4 = m g r sin q4 and tau4 = I qdd4 + m g r sin q4
    # (a fixed-axis rotation has no velocity term about its own axis).
    arm = ArmModel.preset("thesis_reference")
    for q4, qd4, qdd4 in [(0.0, 0.0, 3.0), (-np.pi / 2, 0.0, 0.0), (-np.pi / 2, 2.5, -4.0),
                          (-0.7, -1.5, 10.0), (-2.4, 3.0, 1.0)]:
        q = np.array([0.0, np.pi / 2, 0.0, q4, 0.0, 0.0, 0.0])
        qd = np.zeros(7)
        qd[3] = qd4
        qdd = np.zeros(7)
        qdd[3] = qdd4
        tau = arm.inverse_dynamics(q, qd, qdd)
        expected = inertia * qdd4 + moment * g0 * np.sin(q4)
        assert tau[3] == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert arm.mass_matrix(q)[3, 3] == pytest.approx(inertia, rel=1e-12)
    # forearm horizontal forward: the elbow must hold m g r (flexing torque, negative q4)
    hold = arm.gravity_torque(np.array([0.0, np.pi / 2, 0.0, -np.pi / 2, 0.0, 0.0, 0.0]))[3]
    assert hold == pytest.approx(-(0.87 * 0.078 + 0.66 * 0.159 + 0.53 * 0.301) * g0, rel=1e-12)


def test_shoulder_pendulum_by_hand():
    # Straight arm (q4..q7 = 0) swinging in the sagittal plane about the shoulder y axis (q2):
    # all CoMs on one line from the shoulder: humerus 150, ulna 300 + 78, radius 300 + 159,
    # hand 300 + 250 + 51 mm; J_yy about parallel axes. Height z = -r sin q2.
    masses = np.array([2.09, 0.87, 0.66, 0.53])
    jyy = np.array([18325.0, 5352.0, 3568.0, 3949.0]) * 1e-6
    r = np.array([0.150, 0.378, 0.459, 0.601])
    inertia = np.sum(jyy + masses * r**2)
    moment = np.sum(masses * r)
    arm = ArmModel.preset("thesis_reference", "left")
    for q2, qdd2 in [(0.0, 0.0), (0.3, 2.0), (np.pi / 2, -1.0), (2.0, 5.0)]:
        q = np.array([0.0, q2, 0.0, 0.0, 0.0, 0.0, 0.0])
        qdd = np.zeros(7)
        qdd[1] = qdd2
        qd = np.zeros(7)
        qd[1] = 1.7
        tau = arm.inverse_dynamics(q, qd, qdd)
        # V = -m g r sin q2: holding torque dV/dq2 = -m g r cos q2
        assert tau[1] == pytest.approx(inertia * qdd2 - moment * 9.80665 * np.cos(q2),
                                       rel=1e-12, abs=1e-11)


@pytest.mark.parametrize("a", [[0.0, 0.0, 3.0], [1.5, -2.0, -4.0]])
def test_base_acceleration_is_a_gravity_change(arm, a):
    a = np.array(a)
    shifted = ArmModel(arm.params, arm.side, arm.shoulder, arm.trunk_rotation,
                       gravity=GRAVITY - a)
    rng = np.random.default_rng(10)
    for q in postures(11, 3):
        qd, qdd = rng.normal(size=7), rng.normal(size=7)
        tau = arm.inverse_dynamics(q, qd, qdd, base_acceleration=a)
        np.testing.assert_allclose(tau, shifted.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-12)
        np.testing.assert_allclose(arm.gravity_torque(q, a), shifted.gravity_torque(q),
                                   rtol=0, atol=1e-12)
        # and it does change the torque: by -sum m J_v^T a, here of order m |a| r
        assert np.max(np.abs(tau - arm.inverse_dynamics(q, qd, qdd))) > 0.1


def test_upward_base_acceleration_adds_weight():
    # cockpit accelerating up at 1 g doubles the apparent weight: holding torques double
    arm = ArmModel.preset("collective_pilot", "left")
    q = np.radians([10.0, 60.0, -20.0, -70.0, 80.0, 5.0, -10.0])
    g1 = arm.gravity_torque(q)
    g2 = arm.gravity_torque(q, base_acceleration=[0.0, 0.0, 9.80665])
    np.testing.assert_allclose(g2, 2 * g1, rtol=1e-13, atol=1e-13)
