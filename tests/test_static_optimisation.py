"""Inverse dynamics and static optimisation (arm_dynamics.optimisation; thesis 3.4-3.5).

References are independent of the code under test: the model's own inverse dynamics and
energies (tests/test_dynamics.py checks those against Lagrange's equations), scipy's SLSQP and
bounded least squares on the same QP data assembled here with numpy from the model's public
API, and the KKT conditions of the QP checked from first principles.

Frames: every 100th sample of the IK trajectory recorded on the full shipped sample
(tests/data/ik_reference), i.e. real collective postures, rates and accelerations.
"""

import numpy as np
import pytest
from conftest import IK_REFERENCE
from scipy.optimize import lsq_linear, minimize

from arm_dynamics.errors import DynamicsInputError, OptimisationSettingsError
from arm_dynamics.optimisation import RESERVE_FALLBACK, RESERVES, SOLVED, StaticOptimisation
from arm_ik.cockpit import load_cockpit
from arm_model import ArmModel


@pytest.fixture(scope="module")
def model():
    return load_cockpit("collective").place(ArmModel.preset("collective_pilot", "left"))


@pytest.fixture(scope="module")
def frames():
    d = np.load(IK_REFERENCE)
    return d["q"][::2], d["qd"][::2], d["qdd"][::2]


def qp_data(model, q, qd, qdd):
    """B_a (7, 25) and c - c0 (7,) from the public API: c0 + B_a a = -L^T F(a)."""
    c = model.inverse_dynamics(q, qd, qdd)
    state = model.muscle_state(q, qd, np.zeros(25))
    jac = model.muscle_length_jacobian(q)
    return -jac.T * state.active, c + jac.T @ state.passive


def slsqp(b, d, w):
    res = minimize(lambda a: 0.5 * a @ (w * a), np.full(25, 0.1), jac=lambda a: w * a,
                   bounds=[(0.0, 1.0)] * 25, method="SLSQP",
                   constraints=[{"type": "eq", "fun": lambda a: b @ a - d, "jac": lambda a: b}],
                   options={"ftol": 1e-12, "maxiter": 1000})
    assert res.success, res.message
    return res.x


# -- torques -----------------------------------------------------------------------------------
def test_a_static_posture_needs_exactly_the_gravity_torques(model, frames):
    so = StaticOptimisation(model)
    for q in frames[0][::20]:
        s = so.solve(q, np.zeros(7), np.zeros(7))
        np.testing.assert_array_equal(s.torque, model.gravity_torque(q))


def test_torques_are_the_inverse_dynamics_of_the_sample(model, frames):
    so = StaticOptimisation(model)
    out = so.solve_many(*frames)
    np.testing.assert_allclose(out.torque, model.inverse_dynamics(*frames), rtol=0, atol=1e-12)


def sines(centre, amp, freq, phase):
    """q(t), q̇(t), q̈(t) of q = centre + amp sin(2π freq t + phase), per joint."""
    def q_of(t):
        return centre + amp * np.sin(2 * np.pi * freq * t + phase)

    def qd_of(t):
        return amp * 2 * np.pi * freq * np.cos(2 * np.pi * freq * t + phase)

    def qdd_of(t):
        return -amp * (2 * np.pi * freq) ** 2 * np.sin(2 * np.pi * freq * t + phase)

    return q_of, qd_of, qdd_of


def test_torques_satisfy_the_energy_balance_on_random_trajectories(model):
    # d/dt (T + V) = c . qd along any trajectory (gravity the only field, no other force);
    # T and V are computed body by body, independently of M, h and g. 4th-order stencil.
    rng = np.random.default_rng(7)
    dt = 5e-4
    so = StaticOptimisation(model)
    for _ in range(3):
        amp, freq, phase = rng.uniform(0.1, 0.6, 7), rng.uniform(0.5, 3.0, 7), rng.uniform(0, 6, 7)
        centre = np.radians([-30.0, 80.0, -20.0, -40.0, 60.0, 5.0, -10.0])
        q_of, qd_of, qdd_of = sines(centre, amp, freq, phase)

        def energy(t, q_of=q_of, qd_of=qd_of):
            return model.kinetic_energy(q_of(t), qd_of(t)) + model.potential_energy(q_of(t))

        for t in rng.uniform(0.0, 2.0, 4):
            power = so.solve(q_of(t), qd_of(t), qdd_of(t)).torque @ qd_of(t)
            de = (energy(t - 2 * dt) - 8 * energy(t - dt) + 8 * energy(t + dt)
                  - energy(t + 2 * dt)) / (12 * dt)
            assert abs(de - power) < 1e-7 * max(1.0, abs(power)), (de, power)


def test_a_base_acceleration_is_an_inertial_field(model, frames):
    # the cockpit accelerating up at a adds m a to every body's weight: a static posture then
    # needs (g + a)/g times the gravity torques; in free fall (a = -g) none at all
    so = StaticOptimisation(model)
    q, zero = frames[0][0], np.zeros(7)
    g = model.gravity_torque(q)
    up = so.solve(q, zero, zero, base_acceleration=[0.0, 0.0, 4.0]).torque
    np.testing.assert_allclose(up, g * (9.80665 + 4.0) / 9.80665, rtol=1e-12, atol=1e-14)
    fall = so.solve(q, zero, zero, base_acceleration=[0.0, 0.0, -9.80665])
    np.testing.assert_allclose(fall.torque, 0.0, atol=1e-14)
    # per sample in solve_many: (N, 3) rows, equal to one solve each
    acc = np.zeros((3, 3))
    acc[:, 2] = [0.0, 2.0, -1.0]
    many = so.solve_many(np.stack([q] * 3), np.zeros((3, 7)), np.zeros((3, 7)), acc)
    for k in range(3):
        np.testing.assert_array_equal(many.torque[k],
                                      so.solve(q, zero, zero, acc[k]).torque)


# -- the QP --------------------------------------------------------------------------------------
def test_optimum_equals_slsqp_and_satisfies_the_kkt_conditions(model, frames):
    so = StaticOptimisation(model)
    w = so.weights
    for q, qd, qdd in list(zip(*frames))[::60]:
        s = so.solve(q, qd, qdd)
        assert s.status == SOLVED and s.exitflag == 1
        b, d = qp_data(model, q, qd, qdd)
        ref = slsqp(b, d, w)
        assert abs(s.cost - 0.5 * ref @ (w * ref)) < 1e-6
        np.testing.assert_allclose(s.activation, ref, rtol=0, atol=1e-5)
        # KKT: W a + B^T mu - nu_lo + nu_up = 0 with nu >= 0 on the active bounds only
        a = s.activation
        free = (a > 1e-9) & (a < 1 - 1e-9)
        mu = np.linalg.lstsq(b[:, free].T, -(w * a)[free], rcond=None)[0]
        grad = w * a + b.T @ mu
        np.testing.assert_allclose(grad[free], 0.0, atol=1e-9)
        assert np.all(grad[a <= 1e-9] >= -1e-9)  # at a = 0: the lower multiplier is >= 0
        assert np.all(grad[a >= 1 - 1e-9] <= 1e-9)
        assert np.all((a >= 0) & (a <= 1))
        np.testing.assert_allclose(b @ a, d, atol=1e-9)


def test_without_reserves_needed_the_muscles_produce_the_torque_to_1e_8(model, frames):
    out = StaticOptimisation(model).solve_many(*frames)
    assert np.all(out.status == SOLVED)
    np.testing.assert_array_equal(out.reserve, 0.0)
    assert np.abs(out.muscle_torque - out.torque).max() < 1e-8
    assert out.residual.max() < 1e-8
    # and the forces are the muscle law's at those activations, the torques -L^T F
    q, qd, _ = frames
    for k in range(0, len(q), 97):
        np.testing.assert_allclose(out.force[k], model.muscle_forces(q[k], qd[k],
                                                                     out.activation[k]),
                                   rtol=1e-13, atol=1e-9)
        np.testing.assert_allclose(model.muscle_torques(q[k], qd[k], out.activation[k]),
                                   out.muscle_torque[k], atol=1e-10)


def test_warm_start_changes_nothing_but_the_iterations(model, frames):
    q, qd, qdd = (f[:40] for f in frames)
    warm = StaticOptimisation(model).solve_many(q, qd, qdd)
    cold = StaticOptimisation(model)
    for k in range(len(q)):
        cold.reset()
        s = cold.solve(q[k], qd[k], qdd[k])
        np.testing.assert_allclose(warm.activation[k], s.activation, atol=1e-10)
    assert warm.iterations[1:].mean() < 3  # consecutive frames share their active set


def test_a_torque_the_muscles_cannot_produce_engages_the_reserves(model, frames):
    q, qd, qdd = (f[0] for f in frames)
    qdd = qdd + np.array([0.0, 300.0, 0.0, 500.0, 0.0, 0.0, 0.0])  # far beyond the muscles
    s = StaticOptimisation(model).solve(q, qd, qdd)
    assert s.status == RESERVES and s.exitflag == 1
    b, d = qp_data(model, q, qd, qdd)
    deficit = lsq_linear(b, d, bounds=(0.0, 1.0), method="bvls", tol=1e-14)
    # the reserves are the smallest deficit the muscles leave (box-constrained least squares)
    assert abs(np.linalg.norm(s.reserve) - np.linalg.norm(b @ deficit.x - d)) \
        < 1e-9 * np.linalg.norm(d)
    assert np.linalg.norm(s.reserve) > 10.0
    assert s.residual < 1e-9  # torque = muscles + reserves
    assert np.all((s.activation >= 0) & (s.activation <= 1))
    assert np.any(s.activation == 1.0)  # some muscles saturated


def test_a_qp_failure_gives_the_reserve_solution(model, frames):
    # a real failure: daqp stopped by its iteration limit (a cold start needs about 10)
    so = StaticOptimisation(model, iteration_limit=1)
    q, qd, qdd = (f[3] for f in frames)
    s = so.solve(q, qd, qdd)
    assert s.status == RESERVE_FALLBACK and s.exitflag == -4 and s.iterations == 0
    np.testing.assert_array_equal(s.activation, 0.0)
    np.testing.assert_allclose(s.reserve, s.torque - s.passive_torque, atol=1e-12)
    np.testing.assert_allclose(s.force, model.muscle_forces(q, qd, np.zeros(25)), rtol=1e-13)
    assert s.residual < 1e-12
    # the next sample starts cold again and, given the iterations, is solved
    ok = StaticOptimisation(model).solve(q, qd, qdd)
    assert ok.status == SOLVED and ok.iterations > 1


def test_the_compiled_daqp_call_equals_daqps_own_python_interface(model, frames):
    # the C structs mirrored in arm_dynamics.kernels.daqp_c against daqp's Cython wrapper
    import daqp

    so = StaticOptimisation(model)
    sense = np.r_[np.zeros(25), np.full(7, 5)].astype(np.int32)
    for q, qd, qdd in list(zip(*frames))[::50]:
        s = so.solve(q, qd, qdd)
        b, d = so.qp_rows()
        x, fval, flag, info = daqp.solve(np.eye(25), np.zeros(25), b, np.r_[np.ones(25), d],
                                         np.r_[np.zeros(25), d], sense, primal_tol=1e-9,
                                         eq_reduction=-1)
        assert flag == 1
        np.testing.assert_allclose(s.activation, np.clip(x, 0, 1), atol=1e-12)
        assert abs(s.cost - fval) < 1e-12


def test_weights_shift_the_load(model, frames):
    q, qd, qdd = (f[5] for f in frames)
    plain = StaticOptimisation(model).solve(q, qd, qdd)
    top = int(np.argmax(plain.activation))
    w = np.ones(25)
    w[top] = 10.0
    weighted = StaticOptimisation(model, w).solve(q, qd, qdd)
    assert weighted.activation[top] < 0.8 * plain.activation[top]
    np.testing.assert_allclose(weighted.muscle_torque, weighted.torque, atol=1e-8)


@pytest.mark.parametrize("kwargs, message", [
    ({"weights": np.ones(24)}, "25 positive"), ({"weights": -1.0}, "25 positive"),
    ({"reserve_optimal_torque": 0.0}, "positive"), ({"iteration_limit": 0}, "at least 1")])
def test_bad_settings_are_refused(model, kwargs, message):
    with pytest.raises(OptimisationSettingsError, match=message):
        StaticOptimisation(model, **kwargs)


def test_bad_kinematics_are_refused(model):
    so = StaticOptimisation(model)
    q = np.zeros(7)
    with pytest.raises(DynamicsInputError, match="not finite"):
        so.solve(q, np.r_[np.nan, np.zeros(6)], q)
    with pytest.raises(DynamicsInputError, match="shape"):
        so.solve(np.zeros(6), q, q)
    rows = np.zeros((5, 7))
    bad = rows.copy()
    bad[3, 2] = np.inf
    with pytest.raises(DynamicsInputError, match="row 3"):
        so.solve_many(rows, bad, rows)


# -- the per-sample arrays ---------------------------------------------------------------------
def test_solve_keeps_its_arrays_and_solve_sample_s_are_read_only_views_of_the_last_sample(
        model, frames):
    """What the docstrings say: solve() returns copies a later sample leaves alone;
    solve_sample() leaves views that the next sample overwrites, which nobody may write."""
    q, qd, qdd = frames
    so = StaticOptimisation(model)
    kept = so.solve(q[0], qd[0], qdd[0])
    first = {name: getattr(kept, name).copy() for name in ARRAYS}
    so.solve_sample(q[1], qd[1], qdd[1])
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(kept, name), first[name], err_msg=name)
    # the attributes are views: a reference taken at one sample shows the next one's values
    view = so.activation
    again = StaticOptimisation(model)
    again.solve(q[0], qd[0], qdd[0])
    expected = again.solve(q[1], qd[1], qdd[1])
    np.testing.assert_array_equal(view, expected.activation)
    assert not np.array_equal(view, first["activation"])
    for name in ARRAYS:
        with pytest.raises(ValueError, match="read-only"):
            getattr(so, name)[0] = 1.0


def test_the_dynamics_stage_serializes_each_sample_before_the_next_overwrites_it(frames):
    """The one caller of solve_sample (arm_dynamics.stage) keeps nothing of its views: each
    sample's published bytes are those of the sample alone, whatever comes after it."""
    from arm_dynamics.stage import DynamicsStage
    from arm_pipeline import topics
    from arm_pipeline.codecs.kinematics import JointKinematics, encode

    q, qd, qdd = (f[:6] for f in frames)
    st = DynamicsStage()
    messages = [encode(JointKinematics((k + 1) * 10**6, st.joints, q[k], qd[k], qdd[k]))
                for k in range(len(q))]
    together = [st.process(m) for m in messages]
    for k, m in enumerate(messages):
        alone = DynamicsStage()
        for earlier in messages[:k]:  # the same warm start
            alone.process(earlier)
        per_sample = [(t, d) for t, d in alone.process(m) if t != topics.DIAGNOSTICS]
        assert [(t, d) for t, d in together[k] if t != topics.DIAGNOSTICS] == per_sample


ARRAYS = ("torque", "passive_torque", "activation", "force", "muscle_torque", "reserve")
