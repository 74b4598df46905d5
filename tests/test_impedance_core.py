"""The impedance core (arm_impedance.linearisation) at the collective pilot's real postures:
the joint matrices against finite differences of the muscle law with frozen activation and
moment arms, the hand matrices against a numerical equilibrium experiment, the bordered system
against numpy, the transport, the lever's second-order model and the mirror of the left arm."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from arm_impedance.errors import ImpedanceInputError, SingularLinearisationError
from arm_impedance.linearisation import HandImpedance, hand_matrix, linearise, transport
from arm_model import ArmModel, muscle_law
from arm_model.model import MIRROR, MIRROR6


@pytest.fixture(scope="module")
def model(instants):
    return instants[0]


@pytest.fixture(scope="module")
def frames(instants):
    """(t, q, qd, a, g) at the 12 frozen instants of the shipped sample."""
    return instants[1]


@pytest.fixture(scope="module")
def impedance(model, frames):
    _, q, qd, a, g = frames
    return linearise(model, q, qd, a, g)


def rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


# ---------------------------------------------------------------------------- joints
def test_joint_stiffness_and_damping_are_finite_differences_of_the_muscle_forces(
        model, frames, impedance):
    """K_θ = -∂τ_m/∂q and R_θ = -∂τ_m/∂q̇ with τ_m = -L0ᵀ F: activation, moment arms L0 and
    (for K_θ) the lengthening velocity L0 q̇ frozen, the forces from the muscle law at the
    perturbed lengths and velocities."""
    _, q, qd, a, _ = frames
    l0s, f0s = model.optimal_lengths, model.peak_forces
    h = 1e-5
    for k in range(len(q)):
        jac0 = model.muscle_length_jacobian(q[k])
        ldot0 = jac0 @ qd[k]
        k_fd, r_fd = np.empty((7, 7)), np.empty((7, 7))
        for j in range(7):
            e = np.zeros(7)
            e[j] = h
            tau = [-jac0.T @ muscle_law.evaluate(model.muscle_lengths(q[k] + s * e), ldot0,
                                                 a[k], l0s, f0s).force for s in (1, -1)]
            k_fd[:, j] = -(tau[0] - tau[1]) / (2 * h)
            lk = model.muscle_lengths(q[k])
            tau = [-jac0.T @ muscle_law.evaluate(lk, jac0 @ (qd[k] + s * e), a[k], l0s,
                                                 f0s).force for s in (1, -1)]
            r_fd[:, j] = -(tau[0] - tau[1]) / (2 * h)
        assert rel(impedance.joint.stiffness[k], k_fd) < 1e-6
        assert rel(impedance.joint.damping[k], r_fd) < 1e-6
        # the sign: the wrong one (+∂τ_m/∂q) is far off, and a motion along the stiffest
        # direction meets a muscle torque against it
        assert rel(-impedance.joint.stiffness[k], k_fd) > 1.0
        v = np.linalg.eigh(impedance.joint.stiffness[k])[1][:, -1]
        dtau = -jac0.T @ (muscle_law.evaluate(model.muscle_lengths(q[k] + 1e-4 * v), ldot0, a[k],
                                              l0s, f0s).force
                          - muscle_law.evaluate(model.muscle_lengths(q[k]), ldot0, a[k], l0s,
                                                f0s).force)
        assert v @ dtau < 0.0


def test_geometric_and_gravity_terms_are_finite_differences(model, frames, impedance):
    """G = ∂(Lᵀ F)/∂q with the forces F held (moment arms perturbed), K_g = ∂g/∂q of
    ArmModel.gravity_torque."""
    _, q, _, _, _ = frames
    h = 1e-5
    for k in range(len(q)):
        force = impedance.joint.forces[k]
        g_fd, kg_fd = np.empty((7, 7)), np.empty((7, 7))
        for j in range(7):
            e = np.zeros(7)
            e[j] = h
            g_fd[:, j] = (model.muscle_length_jacobian(q[k] + e).T @ force
                          - model.muscle_length_jacobian(q[k] - e).T @ force) / (2 * h)
            kg_fd[:, j] = (model.gravity_torque(q[k] + e)
                           - model.gravity_torque(q[k] - e)) / (2 * h)
        assert rel(impedance.joint.geometric[k], g_fd) < 1e-6
        assert rel(impedance.joint.gravity[k], kg_fd) < 1e-6
        # never inside the default
        assert not np.allclose(impedance.joint.stiffness[k],
                               impedance.joint.stiffness_with_geometric[k])


def test_the_geometric_term_makes_the_joint_stiffness_indefinite_along_the_elbow(model,
                                                                                 impedance):
    """The issue's independent finding, reproduced (reported, not hidden): K_θ alone is
    positive definite at every collective frame, K_θ + G is not, its lowest mode is the elbow,
    and through the hand that gives negative diagonal terms."""
    joint, hand = impedance.joint, impedance.hand
    assert np.all(joint.stiffness_eigenvalues > 0) and not np.any(joint.negative_stiffness)
    for k in range(len(joint.q)):
        values, vectors = np.linalg.eigh(joint.stiffness_with_geometric[k])
        assert values[0] < 0
        assert np.argmax(np.abs(vectors[:, 0])) == model.joint_names.index("elbow_extension")
        with_g = HandImpedance(hand.point[k], hand.jacobian[k],
                               hand_matrix(joint.stiffness_with_geometric[k], hand.jacobian[k]),
                               hand.damping[k], hand.inertia[k])
        assert with_g.negative_eigenvalue and np.diag(with_g.stiffness).min() < 0
        assert not HandImpedance(hand.point[k], hand.jacobian[k], hand.stiffness[k],
                                 hand.damping[k], hand.inertia[k]).negative_eigenvalue


# ---------------------------------------------------------------------------- hand
def hand_wrench_experiment(model, q0, qd0, a, displacement):
    """The wrench [N; N m] at the grip (world frame) that holds the frozen arm at a small hand
    displacement twist [m; rad]: the joints q0 + δq put the hand at the displaced pose (exact
    forward kinematics, rotation exp(δφ) R0) and are in static equilibrium along the one joint
    motion the hand constraint leaves free (null space n of J0: nᵀ Δτ_m = 0, Δτ_m = -L0ᵀ ΔF
    with the muscle law at the actual lengths, frozen activation, moment arms and l̇); the
    wrench then balances the rest: J0ᵀ w = -Δτ_m. Newton with a numerical Jacobian: no K_θ, no
    bordered system."""
    l0s, f0s = model.optimal_lengths, model.peak_forces
    jac0 = model.muscle_length_jacobian(q0)
    ldot0 = jac0 @ qd0
    force0 = muscle_law.evaluate(model.muscle_lengths(q0), ldot0, a, l0s, f0s).force
    hand_j = model.hand_jacobian(q0)
    null = np.linalg.svd(hand_j)[2][-1]
    p0, r0 = model.hand_pose(q0)
    target_p = p0 + displacement[:3]
    target_r = Rotation.from_rotvec(displacement[3:]).as_matrix() @ r0

    def torque(dq):
        return -jac0.T @ (muscle_law.evaluate(model.muscle_lengths(q0 + dq), ldot0, a, l0s,
                                              f0s).force - force0)

    def residual(dq):
        p, r = model.hand_pose(q0 + dq)
        rot = Rotation.from_matrix(r @ target_r.T).as_rotvec()
        return np.concatenate([p - target_p, rot, [null @ torque(dq)]])

    dq = np.zeros(7)
    for _ in range(20):
        res = residual(dq)
        if np.max(np.abs(res)) < 1e-15:
            break
        step = 1e-7
        jn = np.column_stack([(residual(dq + step * np.eye(7)[j]) - res) / step
                              for j in range(7)])
        dq = dq - np.linalg.solve(jn, res)
    assert np.max(np.abs(residual(dq))) < 1e-13
    tau = torque(dq)
    wrench, *_ = np.linalg.lstsq(hand_j.T, -tau, rcond=None)
    assert np.max(np.abs(hand_j.T @ wrench + tau)) < 1e-6 * np.max(np.abs(tau))
    return wrench


def experiment_matrix(model, q0, qd0, a, directions, h):
    """Columns: central differences of the measured wrench along each direction."""
    return np.column_stack([
        (hand_wrench_experiment(model, q0, qd0, a, h * d)
         - hand_wrench_experiment(model, q0, qd0, a, -h * d)) / (2 * h) for d in directions])


@pytest.mark.parametrize("k", [0, 4, 9])  # t = 2.5, 22.5, 47.5 s
def test_hand_stiffness_agrees_with_a_numerical_equilibrium_experiment(model, frames,
                                                                       impedance, k):
    _, q, qd, a, _ = frames
    measured = experiment_matrix(model, q[k], qd[k], a[k], np.eye(6), 1e-5)
    stiffness = impedance.hand.stiffness[k]
    for c in range(6):
        assert np.linalg.norm(measured[:, c] - stiffness[:, c]) \
            < 1e-2 * np.linalg.norm(stiffness[:, c]), c


def test_hand_matrices_are_symmetric_positive_definite_and_equal_the_explicit_inverse(
        frames, impedance):
    joint, hand = impedance.joint, impedance.hand
    assert np.all(hand.asymmetry < 1e-12)
    assert np.all(hand.stiffness_eigenvalues > 0) and np.all(hand.damping_eigenvalues > 0)
    assert np.all(np.linalg.eigvalsh(hand.inertia) > 0)
    assert not np.any(hand.negative_eigenvalue)
    for k in range(len(joint.q)):
        jac = hand.jacobian[k]
        for joint_matrix, hand_level in ((joint.stiffness[k], hand.stiffness[k]),
                                         (joint.damping[k], hand.damping[k]),
                                         (joint.mass_matrix[k], hand.inertia[k])):
            explicit = np.linalg.inv(jac @ np.linalg.inv(joint_matrix) @ jac.T)
            assert rel(hand_level, explicit) < 1e-8
        # singular values are |eigenvalues| of a symmetric positive definite matrix
        assert np.allclose(hand.stiffness_singular_values[k],
                           hand.stiffness_eigenvalues[k][::-1], rtol=1e-9)


def test_the_hand_jacobian_is_the_model_s_world_frame_jacobian(model, frames, impedance):
    _, q, _, _, _ = frames
    for k in range(len(q)):
        assert np.allclose(impedance.hand.jacobian[k], model.hand_jacobian(q[k]), atol=1e-14)
        assert np.allclose(impedance.hand.point[k], model.hand_pose(q[k])[0], atol=1e-14)
    assert impedance.hand.frame == "cockpit"


def test_operational_space_inertia_is_the_least_kinetic_energy_of_a_hand_twist(model, frames,
                                                                               impedance):
    """½ gᵀΛg = min ½ q̇ᵀ M q̇ subject to J q̇ = g, here with the kinetic energy summed body
    by body (ArmModel.kinetic_energy, not M) along the one free joint rate."""
    _, q, _, _, g = frames
    for k in (0, 5, 11):
        jac = model.hand_jacobian(q[k])
        particular = np.linalg.pinv(jac) @ g[k]
        null = np.linalg.svd(jac)[2][-1]
        e = [model.kinetic_energy(q[k], particular + z * null) for z in (-1.0, 0.0, 1.0)]
        curvature, slope = e[0] + e[2] - 2 * e[1], (e[2] - e[0]) / 2
        least = e[1] - slope ** 2 / (2 * curvature)
        assert abs(2 * least - impedance.lever.inertia[k]) < 1e-9 * impedance.lever.inertia[k]


# ---------------------------------------------------------------------------- transport
def test_transport_is_consistent(model, frames, impedance):
    hand, joint = impedance.hand, impedance.joint
    stiffness, point = hand.stiffness[4], hand.point[4]
    r = np.array([0.03, -0.12, 0.25])
    moved = transport(stiffness, r)
    assert rel(transport(moved, -r), stiffness) < 1e-12
    assert np.allclose(moved, moved.T, atol=1e-12 * np.abs(moved).max())
    # a pure rotation δφ about A reads [δφ × r; δφ] at B: the same energy
    dphi = np.array([0.01, -0.02, 0.015])
    at_a, at_b = np.concatenate([np.zeros(3), dphi]), np.concatenate([np.cross(dphi, r), dphi])
    assert np.isclose(at_a @ stiffness @ at_a, at_b @ moved @ at_b, rtol=1e-12)
    # a pure translation has the same energy at every point
    assert np.allclose(moved[:3, :3], stiffness[:3, :3], rtol=1e-13)
    # and the matrix at B is the joint stiffness seen through B's Jacobian
    x = np.eye(6)
    x[:3, 3:] = -np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    jac_b = x @ hand.jacobian[4]
    assert rel(moved, hand_matrix(joint.stiffness[4], jac_b)) < 1e-9
    single = HandImpedance(point, hand.jacobian[4], stiffness, hand.damping[4], hand.inertia[4])
    at_b_imp = single.at(point + r)
    assert np.allclose(at_b_imp.point, point + r) and np.allclose(at_b_imp.jacobian, jac_b)
    assert np.allclose(at_b_imp.stiffness, moved)
    # B rigidly attached to the hand: its Jacobian is the derivative of that point
    q0 = joint.q[4]
    rot = model.hand_pose(q0)[1]
    local = rot.T @ r

    def point_b(qq):
        position, rotation = model.hand_pose(qq)
        return position + rotation @ local

    fd = np.column_stack([(point_b(q0 + 1e-6 * e) - point_b(q0 - 1e-6 * e)) / 2e-6
                          for e in np.eye(7)])
    assert np.allclose(fd, jac_b[:3], atol=1e-8)


# ---------------------------------------------------------------------------- lever
def test_lever_stiffness_is_the_work_of_a_small_lever_rotation(model, frames, impedance):
    """gᵀKg against the measured wrench of the equilibrium experiment along g; r and m as
    the quadratic forms; ω_n and ζ from the roots of m s² + r s + k."""
    _, q, qd, a, g = frames
    lever, hand = impedance.lever, impedance.hand
    for k in (0, 5):
        wrench_per_rad = experiment_matrix(model, q[k], qd[k], a[k], [g[k]], 1e-5)[:, 0]
        assert abs(g[k] @ wrench_per_rad - lever.stiffness[k]) < 1e-2 * lever.stiffness[k]
    for name in ("damping", "inertia"):
        quadratic = np.einsum("ni,nij,nj->n", g, getattr(hand, name), g)
        assert np.allclose(getattr(lever, name), quadratic, rtol=1e-12)
    for k in range(len(q)):
        roots = np.roots([lever.inertia[k], lever.damping[k], lever.stiffness[k]])
        assert np.isclose(abs(roots[0]), lever.natural_frequency[k], rtol=1e-10)
        assert np.isclose(-roots[0].real / abs(roots[0]), lever.damping_ratio[k], rtol=1e-10)
    assert np.allclose(lever.natural_frequency_hz, lever.natural_frequency / (2 * np.pi))
    assert np.all(lever.stiffness > 0) and np.all(lever.damping > 0) and np.all(lever.inertia > 0)


def test_the_left_arm_is_the_mirror_of_the_right_arm(model, frames, impedance):
    """A right arm in the mirrored cockpit, same q, q̇, a and the mirrored lever twist: joint
    matrices equal, hand matrices Σ K_R Σ, lever scalars equal, grip point S p."""
    _, q, qd, a, g = frames
    right = ArmModel(model.params, "right", MIRROR @ model.shoulder,
                     MIRROR @ model.trunk_rotation @ MIRROR, MIRROR @ model.gravity)
    mirrored = linearise(right, q, qd, a, g @ MIRROR6)
    assert np.allclose(mirrored.joint.stiffness, impedance.joint.stiffness, rtol=1e-12, atol=0)
    for name in ("stiffness", "damping", "inertia"):
        left_m, right_m = getattr(impedance.hand, name), getattr(mirrored.hand, name)
        assert rel(MIRROR6 @ right_m @ MIRROR6, left_m) < 1e-12
        assert not np.allclose(right_m, left_m)  # the mirror is not the identity here
    assert np.allclose(mirrored.hand.point @ MIRROR, impedance.hand.point, atol=1e-14)
    for name in ("stiffness", "damping", "inertia", "natural_frequency", "damping_ratio"):
        assert np.allclose(getattr(mirrored.lever, name), getattr(impedance.lever, name),
                           rtol=1e-12)


# ---------------------------------------------------------------------------- API
def test_one_instant_equals_its_row_of_the_stack(model, frames, impedance):
    _, q, qd, a, g = frames
    one = linearise(model, q[3], qd[3], a[3], g[3])
    assert one.hand.stiffness.shape == (6, 6) and isinstance(one.lever.stiffness, float)
    assert np.array_equal(one.hand.stiffness, impedance.hand.stiffness[3])
    assert np.array_equal(one.joint.damping, impedance.joint.damping[3])
    assert one.lever.stiffness == impedance.lever.stiffness[3]
    assert linearise(model, q[3], qd[3], a[3]).lever is None
    # a base acceleration changes gravity's stiffness only: in free fall it vanishes, and
    # accelerating upwards at 1 g doubles it
    falling = linearise(model, q[3], qd[3], a[3], base_acceleration=model.gravity)
    assert np.allclose(falling.joint.gravity, 0.0, atol=1e-12)
    rising = linearise(model, q[3], qd[3], a[3], base_acceleration=-model.gravity)
    assert np.allclose(rising.joint.gravity, 2 * one.joint.gravity, rtol=1e-12, atol=1e-12)
    accelerated = rising
    assert np.array_equal(accelerated.hand.stiffness, one.hand.stiffness)


def test_bad_input_raises(model, frames):
    _, q, qd, a, g = frames
    with pytest.raises(ImpedanceInputError, match="q must"):
        linearise(model, q[0][:6], qd[0], a[0])
    with pytest.raises(ImpedanceInputError, match="qd"):
        linearise(model, q[:2], qd[:3], a[:2])
    with pytest.raises(ImpedanceInputError, match="finite"):
        linearise(model, q[0], np.full(7, np.nan), a[0])
    with pytest.raises(ImpedanceInputError, match=r"\[0, 1\]"):
        linearise(model, q[0], qd[0], np.full(25, 1.1))
    with pytest.raises(ImpedanceInputError, match="lever_twist"):
        linearise(model, q[0], qd[0], a[0], g[0][:3])
    with pytest.raises(ImpedanceInputError, match="matrix"):
        transport(np.eye(5), np.zeros(3))
    with pytest.raises(ImpedanceInputError, match="offset"):
        transport(np.eye(6), np.zeros(2))
    rank_deficient = model.hand_jacobian(q[0])
    rank_deficient[5] = rank_deficient[4]
    with pytest.raises(SingularLinearisationError):
        hand_matrix(np.eye(7), rank_deficient)


def test_zero_activation_leaves_only_the_passive_stiffness(model, frames):
    """Without activation the damping vanishes (∂F/∂l̇ ∝ a) and the stiffness is the passive
    muscles' alone, so the hand damping does not exist: said, not returned as inf."""
    _, q, qd, _, _ = frames
    with pytest.raises(SingularLinearisationError, match="damping"):
        linearise(model, q[0], qd[0], np.zeros(25))
