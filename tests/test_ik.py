"""Redundant IK (thesis 3.1-3.3): the planar 3-link robot, the arm on the collective.

The thesis' planar 3-link robot (section 3.3) runs through the generic numpy solver of the
tests' oracle (tests/oracle): it checks the method. The arm runs through the compiled tracker
(arm_ik.kernels), which tests/test_ik_core.py checks against that same oracle.
"""

import numpy as np
import pytest
from oracle import oracle_model
from oracle.chains import ArmHandChain, PlanarChain
from oracle.solver import IKWeights as OracleWeights
from oracle.solver import RedundantIK

from arm_ik.cockpit import Pose, load_cockpit
from arm_ik.errors import IKConvergenceError, TrajectoryJumpError, UnreachableTargetError
from arm_ik.solver import IKWeights, solve_kkt
from arm_ik.springs import ErgonomicSprings
from arm_ik.tracker import LeverIK
from arm_model import ArmModel

THESIS_Q0 = np.array([np.pi / 6, np.pi / 6, np.pi / 6])  # Table 7: absolute pi/6, pi/3, pi/2


def _fd(f, x, h=1e-6):
    return np.stack([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(len(x))], axis=-1)


# ------------------------------------------------------------------ springs
def test_springs_gradient_and_hessian_match_finite_differences():
    sp = ErgonomicSprings.from_limits(np.radians([[-70, 90], [-90, 150], [0, 170]]),
                                      linear=[1.0, 2.0, 0.5], power=[1.0, 0.5, 3.0])
    q = np.radians([80.0, -60.0, 150.0])
    assert np.allclose(sp.gradient(q), _fd(sp.energy, q), atol=1e-8)
    assert np.allclose(sp.hessian(q), _fd(sp.gradient, q), atol=1e-6)
    # Minimum at mid-range, where the Hessian is the linear term alone (never singular).
    assert np.allclose(sp.gradient(sp.mid), 0.0)
    assert np.allclose(np.diag(sp.hessian(sp.mid)), sp.linear / sp.half_range**2)


def test_kkt_solution_satisfies_both_block_rows():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(7, 7))
    h = a @ a.T + np.eye(7)
    j = rng.normal(size=(6, 7))
    g, b = rng.normal(size=7), rng.normal(size=6)
    x, lam = solve_kkt(h, j, g, b)
    assert np.allclose(h @ x + j.T @ lam, g, atol=1e-12)
    assert np.max(np.abs(j @ x - b)) < 1e-13


# ------------------------------------------------------------------ planar robot (thesis 3.3)
def test_planar_chain_derivatives():
    ch = PlanarChain.thesis_table7()
    q, qd = THESIS_Q0 + [0.1, -0.2, 0.3], np.array([0.3, -0.2, 0.5])
    assert np.allclose(ch.task_jacobian(q), _fd(ch.end_point, q), atol=1e-9)
    jd = _fd(ch.task_jacobian, q)  # (2, 3, 3): d J[k, i] / d q_j
    assert np.allclose(ch.task_bias(q, qd), jd @ qd @ qd, atol=1e-9)
    lam = np.array([0.7, -1.3])
    assert np.allclose(ch.task_curvature(q, lam), np.einsum("k,kij->ij", lam, jd), atol=1e-8)
    m = ch.mass_matrix(q)
    assert np.allclose(m, m.T) and np.all(np.linalg.eigvalsh(m) > 0)


def test_planar_initial_configuration_matches_thesis_eq_3_31():
    ch = PlanarChain.thesis_table7()
    l2 = 0.32  # 2L
    expected = [l2 * (np.cos(np.pi / 6) + np.cos(np.pi / 3)),
                l2 * (np.sin(np.pi / 6) + np.sin(np.pi / 3)) + l2]
    assert np.allclose(ch.end_point(THESIS_Q0), expected, atol=1e-15)


@pytest.mark.parametrize("chain_name", ["planar", "arm"])
def test_isotropic_springs_give_the_minimum_norm_step(chain_name):
    """Thesis eq. 3.12: with K = gamma I and no previous-step term, the position step from the
    springs' rest point is the pseudo-inverse solution J+ e."""
    if chain_name == "planar":
        chain, q0 = PlanarChain.thesis_table7(), THESIS_Q0
        target = chain.end_point(q0) + [0.01, -0.02]
    else:
        arm = ArmModel.preset("collective_pilot", "left")
        chain = ArmHandChain(oracle_model(arm), passive_muscles=False)
        q0 = np.radians([-30, 80, -20, -40, 60, 10, 5])
        p, r = arm.hand_pose(q0)
        target = Pose(p + [0.004, -0.003, 0.005], r)
    springs = ErgonomicSprings.from_limits(np.c_[q0 - 1.0, q0 + 1.0], linear=3.7, power=0.0)
    ik = RedundantIK(chain, springs, OracleWeights(w_q=0.0))
    dq, _, err = ik.newton_step(q0, target, q0, chain.mass_matrix(q0))
    assert np.allclose(dq, np.linalg.pinv(chain.task_jacobian(q0)) @ err, atol=1e-14)


def test_planar_robot_tracks_a_circle_through_the_same_solver():
    ch = PlanarChain.thesis_table7()
    springs = ErgonomicSprings.from_limits(np.c_[THESIS_Q0 - np.pi, THESIS_Q0 + np.pi],
                                           linear=1.0, power=1.0)
    ik = RedundantIK(ch, springs, OracleWeights(w_q=1.0))
    centre, radius, w, h = ch.end_point(THESIS_Q0), 0.05, 2 * np.pi, 1e-3
    q = ik.position(centre, THESIS_Q0, w_q=0.0).q
    qd_prev = np.zeros(3)
    qdd_prev = np.zeros(3)
    for k in range(1, 400):
        t = k * h
        target = centre + radius * np.array([np.cos(w * t) - 1, np.sin(w * t)])
        vel = radius * w * np.array([-np.sin(w * t), np.cos(w * t)])
        acc = -radius * w * w * np.array([np.cos(w * t), np.sin(w * t)])
        sol = ik.position(target, q, q_prev=q)
        qd, vres = ik.velocity(sol.q, vel, (sol.q - q) / h, qd_prev)
        qdd, ares = ik.acceleration(sol.q, qd, acc, (qd - qd_prev) / h, qdd_prev)
        assert np.max(np.abs(sol.residual)) < 1e-12
        assert np.max(np.abs(vres)) < 1e-12 and np.max(np.abs(ares)) < 1e-11
        q, qd_prev, qdd_prev = sol.q, qd, qdd


def test_newton_failure_raises_instead_of_returning_a_posture():
    ch = PlanarChain.thesis_table7()
    springs = ErgonomicSprings.from_limits(np.c_[THESIS_Q0 - 1, THESIS_Q0 + 1])
    ik = RedundantIK(ch, springs, OracleWeights(max_iterations=2))
    with pytest.raises(IKConvergenceError, match="did not converge"):
        ik.position(np.array([0.2, 0.9]), THESIS_Q0)  # reachable, but not in 2 iterations


def test_compiled_newton_failure_raises_instead_of_returning_a_posture():
    cockpit = load_cockpit("collective")
    ik = LeverIK(ArmModel.preset("collective_pilot", "left"), cockpit, IKWeights(max_iterations=2))
    with pytest.raises(IKConvergenceError, match="did not converge in 2 Newton iterations"):
        ik.initial_posture(cockpit.reference_angle, np.radians([0, 60, 0, 0, 90, 0, 0]))


# ------------------------------------------------------------------ the arm on the collective
@pytest.fixture(scope="module")
def collective_run():
    """2 s of a +-2 deg, 0.5 Hz lever motion at 1 kHz through the three levels."""
    cockpit = load_cockpit("collective")
    ik = LeverIK(ArmModel.preset("collective_pilot", "left"), cockpit)
    q0 = ik.initial_posture(cockpit.reference_angle,
                            np.radians([-34.5, 88, -21.3, -30, 49.6, 21.5, 2.8]))
    ik.reset(q0)
    h, w, amp = 1e-3, np.pi, np.radians(2.0)
    samples = []
    for k in range(2000):
        t = k * h
        samples.append(ik.step(t, cockpit.reference_angle + amp * np.sin(w * t),
                               amp * w * np.cos(w * t), -amp * w * w * np.sin(w * t)))
    return ik, samples, h


def test_hand_constraint_residuals_at_all_three_levels(collective_run):
    _, samples, _ = collective_run
    for level in ("position_residual", "velocity_residual", "acceleration_residual"):
        worst = max(np.max(np.abs(getattr(s, level))) for s in samples)
        assert worst <= 1e-9, (level, worst)


def test_hand_follows_the_grip(collective_run):
    ik, samples, _ = collective_run
    s = samples[777]
    angle = ik.cockpit.reference_angle + np.radians(2.0) * np.sin(np.pi * s.t)
    target = ik.cockpit.grip_pose(angle)
    p, r = ik.model.hand_pose(s.q)
    assert np.allclose(p, target.position, atol=1e-12)
    assert np.allclose(r, target.rotation, atol=1e-12)


def test_rates_agree_with_numerical_derivatives(collective_run):
    """qd against the central difference of q, qdd against that of qd. Both levels take their
    null-space reference from backward differences (thesis eq. 3.21, rho = 0), which lag by
    about h/2, so the agreement is O(h * |next derivative|): we require 3 h max|qdd| for qd and
    3 h max|qddd| for qdd, with qddd estimated from the data; the first samples are skipped
    because np.gradient is one-sided there."""
    _, samples, h = collective_run
    q = np.array([s.q for s in samples])
    qd = np.array([s.qd for s in samples])
    qdd = np.array([s.qdd for s in samples])
    inner = slice(10, -10)
    err_qd = np.max(np.abs(np.gradient(q, h, axis=0) - qd)[inner])
    err_qdd = np.max(np.abs(np.gradient(qd, h, axis=0) - qdd)[inner])
    qddd = np.max(np.abs(np.gradient(qdd, h, axis=0)[inner]))
    assert err_qd <= 3 * h * np.max(np.abs(qdd)), err_qd
    assert err_qdd <= max(3 * h * qddd, 1e-3 * np.max(np.abs(qdd))), err_qdd
    assert np.max(np.abs(qd)) > 0.05  # the arm actually moves


def test_each_sample_needs_few_newton_iterations(collective_run):
    _, samples, _ = collective_run
    assert max(s.iterations for s in samples[1:]) <= 4


def test_unreachable_grip_is_an_error_not_a_posture():
    cockpit = load_cockpit("collective")
    far = type(cockpit)(**{**cockpit.__dict__, "pivot": cockpit.pivot + [0.4, 0.0, 0.0]})
    ik = LeverIK(ArmModel.preset("collective_pilot", "left"), far)
    with pytest.raises(UnreachableTargetError, match="beyond the arm's reach"):
        ik.initial_posture(far.reference_angle, np.radians([0, 60, 0, 0, 90, 0, 0]))


def test_lever_jump_is_an_error():
    cockpit = load_cockpit("collective")
    ik = LeverIK(ArmModel.preset("collective_pilot", "left"), cockpit)
    q0 = ik.initial_posture(cockpit.reference_angle,
                            np.radians([-34.5, 88, -21.3, -30, 49.6, 21.5, 2.8]))
    ik.reset(q0)
    ik.step(0.0, cockpit.reference_angle, 0.0, 0.0)
    with pytest.raises(TrajectoryJumpError, match="lever jump"):
        ik.step(0.001, cockpit.reference_angle + np.radians(10.0), 0.0, 0.0)
    assert ik.last.t == 0.0  # the failed sample left no state behind


def test_cockpit_twist_and_acceleration_are_derivatives_of_the_pose():
    cockpit = load_cockpit("collective")
    th, rate, acc, h = 0.31, 0.4, -1.3, 1e-6
    def pos(a): return cockpit.grip_pose(a).position
    tw = cockpit.grip_twist(th, rate)
    assert np.allclose(tw[:3], (pos(th + h) - pos(th - h)) / (2 * h) * rate, atol=1e-9)
    from arm_model.rotations import log_so3
    dr = log_so3(cockpit.grip_pose(th + h).rotation @ cockpit.grip_pose(th - h).rotation.T)
    assert np.allclose(tw[3:], dr / (2 * h) * rate, atol=1e-9)
    # a = d2p/dth2 rate^2 + dp/dth acc
    d2 = (pos(th + 1e-4) - 2 * pos(th) + pos(th - 1e-4)) / 1e-8
    d1 = (pos(th + h) - pos(th - h)) / (2 * h)
    assert np.allclose(cockpit.grip_acceleration(th, rate, acc)[:3], d2 * rate**2 + d1 * acc,
                       atol=1e-6)
    # Hand axes of the collective: y along the handle, z toward the medial plane (-y for the
    # left arm) rolled 13 deg upward about the handle (collective.yaml).
    r = cockpit.grip_pose(cockpit.reference_angle).rotation
    lever = cockpit.grip_pose(cockpit.reference_angle).position - cockpit.pivot
    u, medial = lever / np.linalg.norm(lever), np.array([0.0, -1.0, 0.0])
    assert np.allclose(r[:, 1], u)
    roll = np.radians(13.0)
    assert np.allclose(r[:, 2], np.cos(roll) * medial + np.sin(roll) * np.cross(medial, u),
                       atol=1e-5)  # the YAML prints cos and sin to 5 digits


# ------------------------------------------------------------------ the IK stage (node core)
def _lever(stamp_ns: int, angle: float) -> bytes:
    """Serialized /inceptor/collective sample, as the node's raw subscription hands it over."""
    from arm_pipeline.codecs import collective

    return collective.encode(collective.CollectiveSample(stamp_ns, angle, 0.0, 0.0))


def _decoded(outputs):
    from rclpy.serialization import deserialize_message

    from arm_pipeline.topics import contract
    from arm_rostools.msgtypes import message_class

    return [(t, deserialize_message(data, message_class(contract(t).type_name)))
            for t, data in outputs]


def test_stage_lever_jump_gives_error_diagnostics_and_publishes_nothing():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.serialization import deserialize_message

    from arm_ik.errors import IKError
    from arm_ik.stage import IKStage
    from arm_pipeline.topics import DIAGNOSTICS, JOINT_KINEMATICS

    stage = IKStage()
    ref = stage.cockpit.reference_angle
    out = _decoded(stage.process(_lever(0, ref)))
    topics = [t for t, _ in out]
    assert JOINT_KINEMATICS in topics and DIAGNOSTICS in topics
    with pytest.raises(IKError, match="lever jump") as info:
        stage.process(_lever(1_000_000, ref + np.radians(15.0)))
    report = deserialize_message(stage.error_report(info.value), DiagnosticArray)
    status = report.status[0]
    assert status.level == DiagnosticStatus.ERROR and "lever jump" in status.message
    assert report.header.stamp.nanosec == 1_000_000  # at the failed sample's time
    assert stage.stats.processed == 1 and stage.stats.received == 2
    # every published number is finite
    for _, msg in out:
        if hasattr(msg, "points"):
            p = msg.points[0]
            assert np.all(np.isfinite(np.r_[p.positions, p.velocities, p.accelerations]))


def test_stage_counts_missing_input_samples():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from rclpy.serialization import deserialize_message

    from arm_ik.stage import IKStage

    stage = IKStage()
    ref = stage.cockpit.reference_angle
    for k in (0, 1, 2, 5, 6):  # samples 3 and 4 missing at 1 kHz
        stage.process(_lever(k * 1_000_000, ref))
    assert stage.stats.drops == 2
    status = deserialize_message(stage.report(), DiagnosticArray).status[0]
    assert status.level == DiagnosticStatus.WARN and "2 input samples missing" in status.message


def test_stage_rejects_time_going_backwards():
    from arm_ik.stage import IKStage
    from arm_pipeline.errors import SampleTimeError

    stage = IKStage()
    ref = stage.cockpit.reference_angle
    stage.process(_lever(2_000_000, ref))
    with pytest.raises(SampleTimeError, match="not increasing at 0.001000 s"):
        stage.process(_lever(1_000_000, ref))
    assert stage.stats.processed == 1


def test_stage_rejects_a_pilot_on_the_wrong_side_and_uses_the_stated_sample_rate():
    from arm_ik.errors import IKError
    from arm_ik.stage import IKStage

    with pytest.raises(IKError, match="held with the left hand"):
        IKStage.from_parameters(side="right")
    stage = IKStage.from_parameters(side="left", sample_rate=1000.0)
    ref = stage.cockpit.reference_angle
    for k in (0, 2, 3):  # sample 1 missing: detected although the first gap is the only one
        stage.process(_lever(k * 1_000_000, ref))
    assert stage.stats.drops == 1


def test_stage_parameters_are_typed():
    from arm_ik.stage import IKStage
    from arm_pipeline.errors import StageConfigError

    with pytest.raises(StageConfigError, match="'w_q': 'big' is not a float"):
        IKStage.from_parameters(w_q="big")
    with pytest.raises(StageConfigError, match="unknown parameter"):
        IKStage.from_parameters(presets="collective_pilot")
    assert IKStage.from_parameters(w_q=1).config.w_q == 1.0  # ints are fine for floats


def test_samples_solved_ahead_equal_the_samples_stepped_one_by_one_up_to_an_error():
    """IKStage.prepare (the batch path: a chunk in one compiled call) gives the very bytes of
    sample-by-sample stepping (the live node), and the same error at the same sample."""
    from arm_ik.stage import IKStage
    from arm_pipeline.codecs import collective
    from arm_pipeline.codecs.collective import CollectiveSample

    cockpit = load_cockpit("collective")
    t = np.arange(600) * 1e-3
    angle = cockpit.reference_angle + 0.02 * np.sin(2 * np.pi * 1.5 * t)
    angle[400:] += 0.3  # a jump the tracker refuses at sample 400
    payloads = [collective.encode(CollectiveSample(int(round(k * 1e6)), float(angle[k]), 0.0,
                                                   0.0)) for k in range(len(t))]

    def run(prepare):
        stage, out = IKStage(), []
        if prepare:
            stage.prepare("/inceptor/collective", payloads[:250])
            assert len(stage._prepared) == 250  # solved ahead, not left to compute
        for k, data in enumerate(payloads):
            if prepare and k == 250:
                stage.prepare("/inceptor/collective", payloads[250:])
                assert len(stage._prepared) == 150 and stage._prepared_error[0] == 400_000_000
            try:
                out.append(stage.process(data))
            except stage.sample_errors() as exc:
                return out, k, str(exc)
        return out, None, ""

    stepped, prepared = run(False), run(True)
    assert stepped[1] == prepared[1] == 400
    assert "lever jump" in stepped[2] and prepared[2] == stepped[2]
    assert prepared[0] == stepped[0]


def test_the_batch_path_decodes_each_input_once(monkeypatch):
    """A payload IKStage.prepare decoded is not decoded again when it is offered (the batch
    path offers the very payloads it prepared); another payload at a prepared stamp is."""
    from arm_ik import stage as ik_stage
    from arm_ik.stage import IKStage
    from arm_pipeline.codecs import collective
    from arm_pipeline.codecs.collective import CollectiveSample

    reference = load_cockpit("collective").reference_angle
    payloads = [collective.encode(CollectiveSample(k * 1_000_000, reference, 0.0, 0.0))
                for k in range(50)]
    calls, decode = [], collective.decode

    def counted(data):
        calls.append(data)
        return decode(data)

    monkeypatch.setattr(ik_stage.collective, "decode", counted)
    stage = IKStage()
    stage.prepare("/inceptor/collective", payloads)
    for data in payloads[:-1]:
        stage.process(data)
    assert len(calls) == len(payloads)
    # equal bytes (not the same object) are the same message; other bytes are decoded
    assert stage.decode(bytes(bytearray(payloads[-1])))[1].angle == reference
    other = collective.encode(CollectiveSample(49_000_000, reference + 1e-3, 0.0, 0.0))
    assert stage.decode(other)[1].angle == reference + 1e-3
    assert len(calls) == len(payloads) + 1
