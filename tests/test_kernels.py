"""The compiled model kernels against the tests' numpy oracle (tests/oracle): every quantity
at random postures, both sides, all four presets, to 1e-12 (SI units; relative to the largest
entry where that exceeds 1); and the (N, 7) batch entry points against the single-posture
ones."""

import numpy as np
import pytest
from oracle import muscle_law as oracle_ml
from oracle import oracle_model

from arm_model import ArmModel, preset_names
from arm_model import muscle_law as ml

TOL = 1e-12
CASES = [(p, s) for p in ("thesis_reference", "collective_pilot", "ectomorph", "endomorph")
         for s in ("left", "right")]


def test_the_four_presets_are_the_shipped_ones():
    assert sorted(p for p, _ in CASES[::2]) == sorted(preset_names())


def _placed(preset, side):
    # an arbitrary placement, so that shoulder and trunk enter every world quantity
    rng = np.random.default_rng(abs(hash((preset, side))) % 2**32)
    a = rng.normal(size=3)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]]) * 0.3
    rot = np.linalg.qr(np.eye(3) + k)[0]
    rot *= np.sign(np.diag(rot))
    if np.linalg.det(rot) < 0:
        rot[:, 0] *= -1
    return ArmModel.preset(preset, side, shoulder=rng.normal(size=3) * 0.2, trunk_rotation=rot)


def _postures(model, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = model.joint_limits.T
    return [(lo + (hi - lo) * rng.random(7), rng.normal(size=7), rng.normal(size=7) * 3,
             rng.random(25)) for _ in range(n)]


def _worst(a, b):
    """Largest difference, relative to the largest magnitude where that exceeds 1 (forces are
    O(1e3) N, torques O(10) N m; angles, lengths and Jacobians O(1))."""
    if isinstance(a, tuple):
        return max(_worst(x, y) for x, y in zip(a, b))
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


@pytest.mark.parametrize("preset,side", CASES)
def test_every_kernel_equals_the_numpy_oracle(preset, side):
    model = _placed(preset, side)
    oracle = oracle_model(model)
    base = np.array([0.3, -0.2, 1.1])
    for q, qd, qdd, a in _postures(model, 6, 7):
        calls = {
            "body_poses": (q,), "hand_pose": (q,), "hand_jacobian": (q,),
            "hand_bias": (q, qd), "hand_jacobian_derivative": (q,), "muscle_points": (q,),
            "muscle_lengths": (q,), "muscle_length_jacobian": (q,),
            "muscle_length_hessian": (q,), "muscle_velocities": (q, qd),
            "muscle_forces": (q, qd, a), "muscle_torques": (q, qd, a), "mass_matrix": (q,),
            "gravity_torque": (q, base), "bias_torque": (q, qd),
            "inverse_dynamics": (q, qd, qdd, base), "kinetic_energy": (q, qd),
            "potential_energy": (q,),
        }
        for name, args in calls.items():
            got, want = getattr(model, name)(*args), getattr(oracle, name)(*args)
            assert _worst(got, want) <= TOL, (name, _worst(got, want))
        s, o = model.muscle_state(q, qd, a), oracle.muscle_state(q, qd, a)
        for field in ("force", "active", "passive", "dforce_dlength", "dforce_dvelocity"):
            # forces are O(1e3) N, stiffnesses O(1e5) N/m: compare relatively
            got, want = getattr(s, field), getattr(o, field)
            assert np.max(np.abs(got - want)) <= TOL * max(1.0, np.max(np.abs(want))), field
        # the weighted contraction is the sum of the full Hessians
        f = model.muscle_forces(q, qd, a)
        want = np.einsum("n,nij->ij", f, oracle.muscle_length_hessian(q))
        assert _worst(model.weighted_length_hessian(q, f), want) <= TOL * np.max(np.abs(f))


def test_muscle_law_factors_equal_the_oracle_over_their_range():
    x = np.linspace(0.0, 2.5, 2001)
    v = np.linspace(-1.5, 1.5, 2001)
    for name, arg in (("f1", x), ("df1", x), ("f3", x), ("df3", x), ("f2", v), ("df2", v)):
        got, want = getattr(ml, name)(arg), getattr(oracle_ml, name)(arg)
        assert np.max(np.abs(got - want)) <= TOL * max(1.0, np.max(np.abs(want))), name
    # any shape, scalars included
    assert ml.f1(np.ones((2, 3))).shape == (2, 3) and np.ndim(ml.f3(1.0)) == 0


@pytest.mark.parametrize("side", ["left", "right"])
def test_batch_entry_points_equal_the_single_posture_ones(side):
    model = _placed("collective_pilot", side)
    rows = _postures(model, 9, 11)
    q, qd, qdd = (np.array([r[k] for r in rows]) for k in range(3))
    base = np.random.default_rng(2).normal(size=(9, 3))
    p, r = model.hand_pose(q)
    for k in range(9):
        pk, rk = model.hand_pose(q[k])
        assert np.array_equal(p[k], pk) and np.array_equal(r[k], rk)
    assert np.array_equal(model.muscle_lengths(q)[4], model.muscle_lengths(q[4]))
    assert np.array_equal(model.muscle_length_jacobian(q)[5], model.muscle_length_jacobian(q[5]))
    assert np.array_equal(model.mass_matrix(q)[6], model.mass_matrix(q[6]))
    assert np.array_equal(model.gravity_torque(q, base[1])[2], model.gravity_torque(q[2], base[1]))
    tau = model.inverse_dynamics(q, qd, qdd, base)
    for k in range(9):
        assert np.array_equal(tau[k], model.inverse_dynamics(q[k], qd[k], qdd[k], base[k]))
    with pytest.raises(Exception, match=r"must have shape \(9, 7\)"):
        model.inverse_dynamics(q, qd[:3], qdd)


def _sample_values() -> dict[str, list]:
    """A few model quantities and IK samples (run compiled here, uncompiled in a subprocess)."""
    from arm_ik.cockpit import load_cockpit
    from arm_ik.stage import NOMINAL_GUESS
    from arm_ik.tracker import LeverIK

    m = ArmModel.preset("collective_pilot", "left")
    q = np.linspace(-0.5, 0.6, 7)
    c = load_cockpit("collective")
    ik = LeverIK(m, c)
    ik.reset(ik.initial_posture(c.reference_angle, NOMINAL_GUESS))
    s = [ik.step(k * 1e-3, c.reference_angle + 1e-3 * k, 1.0, 0.0) for k in range(3)]
    return {"J": m.hand_jacobian(q).tolist(), "tau": m.inverse_dynamics(q, q, q).tolist(),
            "H": m.muscle_geometry(q).hessian.tolist(), "q": s[-1].q.tolist(),
            "qdd": s[-1].qdd.tolist()}


def test_the_kernels_run_uncompiled_and_agree():
    """With NUMBA_DISABLE_JIT=1 the kernels are plain Python (for debugging and coverage):
    the same source gives the compiled results."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    code = (f"import json, sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); "
            "import numba; assert numba.config.DISABLE_JIT; "
            "from test_kernels import _sample_values; json.dump(_sample_values(), sys.stdout)")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=300, check=True).stdout
    plain = {k: np.array(v) for k, v in json.loads(out).items()}
    compiled = {k: np.array(v) for k, v in _sample_values().items()}
    for key, tol in (("J", 1e-14), ("tau", 1e-12), ("H", 1e-14), ("q", 1e-12), ("qdd", 1e-6)):
        assert np.max(np.abs(plain[key] - compiled[key])) <= tol, key


def test_a_missing_kernel_cache_is_detected(tmp_path):
    """`arm run` compiles first when the cache for the current kernel sources is missing
    (arm_bringup.compile.missing); after set-up nothing is missing."""
    import os
    import subprocess
    import sys

    code = "from arm_bringup.compile import missing; print(','.join(missing()))"
    env = {**os.environ, "ARM_KERNEL_CACHE": str(tmp_path / "empty")}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=120, check=True).stdout.strip()
    assert out == "arm_model,arm_ik,arm_dynamics,arm_impedance"
    from arm_bringup.compile import missing

    assert missing() == []
