"""Benchmark: the impedance linearisation per frozen instant and over every sample, against a
numpy composition of the model's API measured in the same run.

Frames: the first ``--seconds`` of ``bags/liverpool_collective_sample.csv`` through the IK and
the static optimisation (collective pilot, left arm, 1 kHz), with the hand twist per unit lever
rotation of the collective cockpit. Printed, in instants/s and as ratios to the reference:

* ``linearise`` on the whole stack in one compiled call (what an every-sample impedance
  stream costs): joint K_θ, R_θ, the geometric and gravity terms, hand K, R, Λ, the lever model;
* ``linearise`` called once per instant (what the stage does at its frozen instants);
* the reference: numpy on the model's public API per instant (muscle state and length
  Jacobian, hand Jacobian, mass matrix, explicit inverses), the same quantities but the
  geometric and gravity terms; the largest relative difference of hand K to it is printed;
* the TLAM sweep per frozen instant (A, its SVD and null space, the daqp QP for b, k_max and
  the 11-level linearisation), at 12 instants evenly spread over the trace;
* the impedance stage's per-sample path (``ImpedanceStage.offer`` of the kinematics and the
  activations, bytes in, the labelled messages out) over the trace, in samples/s: as the
  pipeline runs it (frozen instants only) and with ``every_samples=1`` (the impedance of every
  sample), beside the dynamics stage that feeds it.

Run: ``make bench`` or ``.venv/bin/python bench/bench_impedance.py [--seconds 5]``.
"""

from __future__ import annotations

import argparse

import numpy as np
from lever_trace import dynamics_stage, ik_trajectory, lever_trace, pipeline_stage
from lever_trace import timed as _timed

from arm_dynamics.optimisation import StaticOptimisation
from arm_impedance.linearisation import linearise
from arm_impedance.tlam import sweep
from arm_pipeline import topics


def _reference(model, q, qd, a, g):
    """Hand K, R, Λ and the lever k, r, m by numpy on the model's API."""
    jac_l = model.muscle_length_jacobian(q)
    state = model.muscle_state(q, qd, a)
    k_theta = jac_l.T @ (state.dforce_dlength[:, None] * jac_l)
    r_theta = jac_l.T @ (state.dforce_dvelocity[:, None] * jac_l)
    jac = model.hand_jacobian(q)
    k = np.linalg.inv(jac @ np.linalg.solve(k_theta, jac.T))
    r = np.linalg.inv(jac @ np.linalg.solve(r_theta, jac.T))
    inertia = np.linalg.inv(jac @ np.linalg.solve(model.mass_matrix(q), jac.T))
    return k, r, inertia, g @ k @ g, g @ r @ g, g @ inertia @ g


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="seconds of log")
    parser.add_argument("--reference-instants", type=int, default=500,
                        help="instants for the numpy reference")
    args = parser.parse_args()
    trace = lever_trace(args.seconds)
    n, angle = len(trace), trace.angle
    ik_stage, traj = ik_trajectory(trace)
    cockpit = ik_stage.cockpit
    model = dynamics_stage().model
    a = StaticOptimisation(model).solve_many(traj.q, traj.qd, traj.qdd).activation
    a = np.clip(a, 0.0, 1.0)
    twist = np.array([cockpit.grip_twist(x, 1.0) for x in angle])  # per unit lever rate
    linearise(model, traj.q[:2], traj.qd[:2], a[:2], twist[:2])  # load the kernels
    linearise(model, traj.q[0], traj.qd[0], a[0], twist[0])

    out = None

    def batch():
        nonlocal out
        out = linearise(model, traj.q, traj.qd, a, twist)
    rates = {"linearise, all instants in one call": n / _timed(batch)}
    m = min(n, args.reference_instants)
    picks = np.linspace(0, n - 1, m).astype(int)
    rates["linearise, one call per instant"] = m / _timed(
        lambda: [linearise(model, traj.q[k], traj.qd[k], a[k], twist[k]) for k in picks])
    refs = []
    reference = m / _timed(lambda: refs.extend(
        _reference(model, traj.q[k], traj.qd[k], a[k], twist[k]) for k in picks))
    worst = max(float(np.abs(out.hand.stiffness[k] - ref[0]).max()
                      / np.abs(ref[0]).max()) for k, ref in zip(picks, refs))
    print(f"bench_impedance: {n} instants ({args.seconds:g} s of the sample at 1 kHz), "
          f"numpy reference on {m}")
    print(f"  {'numpy on the model API (reference)':40s} {reference:9.0f} instants/s")
    for name, r in rates.items():
        print(f"  {name:40s} {r:9.0f} instants/s  {r / reference:6.1f}x the reference")
    lever = out.lever
    print(f"  hand K against the reference: max relative difference {worst:.1e}")
    print(f"  lever: k {lever.stiffness.mean():.3g} N m/rad, r {lever.damping.mean():.3g} "
          f"N m s/rad, m {lever.inertia.mean():.3g} kg m^2, natural frequency "
          f"{lever.natural_frequency_hz.mean():.3g} Hz, damping ratio "
          f"{lever.damping_ratio.mean():.3g} (means over the instants)")

    # the TLAM sweep, once per frozen instant
    frozen = np.linspace(0, n - 1, 12).astype(int)
    gains = []
    tlam = len(frozen) / _timed(lambda: gains.extend(
        sweep(model, traj.q[k], traj.qd[k], a[k], twist[k]).mean_stiffness_gain[-1]
        for k in frozen))
    print(f"  {'TLAM sweep (11 levels), per instant':40s} {tlam:9.0f} instants/s  "
          f"{tlam / reference:6.2f}x the reference's one linearisation  (stiffness x"
          f"{np.mean(gains):.2f} at k_max, mean of {len(frozen)})")

    # the stage, bytes in and out, as the node runs it
    dynamics = dynamics_stage()
    feed = []
    kin = [data for t, data in ik_stage_outputs(trace) if t == topics.JOINT_KINEMATICS]
    for data in kin:
        for topic, out_data in dynamics.process(data):
            if topic == topics.MUSCLE_ACTIVATIONS:
                feed.append((topics.JOINT_KINEMATICS, data))
                feed.append((topic, out_data))
    fresh = dynamics_stage()
    base = len(kin) / _timed(lambda: [fresh.process(d) for d in kin])
    print(f"  {'DynamicsStage.process (its input)':40s} {base:9.0f} samples/s")
    for label, extra in (("ImpedanceStage, frozen instants", {}),
                         ("ImpedanceStage, every sample", {"every_samples": 1})):
        st = pipeline_stage("arm_impedance", **extra)
        rate = len(kin) / _timed(lambda st=st: [st.offer(topic, d) for topic, d in feed])
        print(f"  {label:40s} {rate:9.0f} samples/s  {rate / base:6.2f}x the dynamics stage "
              f"({st.instants} instants)")


def ik_stage_outputs(trace):
    """(topic, bytes) the pipeline's IK stage publishes for ``trace``."""
    ik = pipeline_stage("arm_ik")
    out = []
    for data in trace.payloads:
        out += ik.process(data)
    return out

if __name__ == "__main__":
    main()
