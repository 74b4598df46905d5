"""Record ``collective_pilot_sample.npz``: the IK trajectory of the shipped sample, every 50th
sample (and the last), for ``tests/test_ik_core.py``.

The first recording came from the numpy IK before the compiled core replaced it. Model data or
cockpit changes move the trajectory itself (issue 9 point 5: the thesis' wrist ranges, Tables
5-6 read from the proximal condyles, the new pivot and grip roll), so it is re-recorded from
the compiled tracker and, in the same run, checked against the tests' numpy oracle
(``tests/oracle``, the verbatim pre-numba code) on every one of the 60 001 samples; the
largest differences are printed and the file is written only if they are within the bounds
``test_ik_core.py`` applies to its oracle comparisons (q 1e-12 rad, q̇ 1e-10 rad/s,
q̈ 1e-7 rad/s², equal Newton iterations).

Run: ``.venv/bin/python tests/data/ik_reference/record.py`` (about 70 s: the oracle runs at
about 1,000 samples/s).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
sys.path.insert(0, str(ROOT / "tests"))

from oracle import oracle_model  # noqa: E402
from oracle.tracker import LeverIK as OracleLeverIK  # noqa: E402

from arm_bringup.inputs import read_collective  # noqa: E402
from arm_ik.cockpit import load_cockpit  # noqa: E402
from arm_ik.stage import NOMINAL_GUESS  # noqa: E402
from arm_ik.tracker import LeverIK  # noqa: E402
from arm_model import ArmModel  # noqa: E402

SAMPLE = ROOT / "bags" / "liverpool_collective_sample.csv"
OUTPUT = HERE / "collective_pilot_sample.npz"
EVERY = 50
BOUNDS = {"q": 1e-12, "qd": 1e-10, "qdd": 1e-7}


def main() -> int:
    samples = [s for s, _ in read_collective(SAMPLE).messages]
    t = np.array([s.stamp_ns for s in samples]) * 1e-9
    angle, rate, acc = (np.array([getattr(s, k) for s in samples])
                        for k in ("angle", "rate", "acceleration"))
    cockpit = load_cockpit("collective")
    model = ArmModel.preset("collective_pilot", cockpit.side)
    ik = LeverIK(model, cockpit)
    q0 = ik.initial_posture(angle[0], NOMINAL_GUESS)
    ik.reset(q0)
    traj = ik.track(t, angle, rate, acc)

    oracle = OracleLeverIK(oracle_model(model), cockpit)
    assert np.max(np.abs(oracle.initial_posture(angle[0], NOMINAL_GUESS) - q0)) <= 1e-12
    oracle.reset(q0)
    worst = dict.fromkeys(BOUNDS, 0.0)
    same_iterations = True
    for k, args in enumerate(zip(t, angle, rate, acc)):
        s = oracle.step(*args)
        for key in BOUNDS:
            worst[key] = max(worst[key],
                             float(np.max(np.abs(getattr(s, key) - getattr(traj, key)[k]))))
        same_iterations &= s.iterations == traj.iterations[k]
    print(f"{len(t)} samples; compiled vs oracle: max |dq| {worst['q']:.1e} rad, "
          f"|dqd| {worst['qd']:.1e} rad/s, |dqdd| {worst['qdd']:.1e} rad/s^2, "
          f"same Newton iterations: {same_iterations}; "
          f"max residual {np.max(np.abs(traj.residuals)):.1e}")
    if not same_iterations or any(worst[k] > BOUNDS[k] for k in BOUNDS):
        print("compiled IK and oracle disagree: not written", file=sys.stderr)
        return 1
    index = np.r_[np.arange(0, len(t), EVERY), [len(t) - 1]]
    index = np.unique(index)
    np.savez(OUTPUT, index=index, samples=np.int64(len(t)),
             stamp_ns=np.array([samples[i].stamp_ns for i in index], dtype=np.int64),
             q=traj.q[index], qd=traj.qd[index], qdd=traj.qdd[index],
             iterations=traj.iterations[index].astype(np.int64))
    print(f"wrote {OUTPUT.relative_to(ROOT)} ({len(index)} samples)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
