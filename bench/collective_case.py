"""The collective case beside the thesis (4.3.1-4.3.2): posture at 50 % and most active muscles.

Prints, as markdown, the table of the README section "The collective case beside the thesis":

* the posture of the ``collective_pilot`` left arm holding the collective at 50 % of travel
  (the IK's initial posture, ``arm model posture --cockpit collective``), in anatomical words;
* the mean activation of every muscle over the whole shipped sample
  (``bags/liverpool_collective_sample.csv``, 60 001 samples at 1 kHz): the IK's q, q̇, q̈, the
  inverse dynamics with gravity the only external field (thesis 4.3.1: airframe motion
  disregarded), shared among the muscles by the production static optimisation
  (:class:`arm_dynamics.optimisation.StaticOptimisation`, thesis eq. 3.58 with reserves);
  the five most active of the shoulder muscles (1-8, trunk to humerus, thesis Fig. 41) and the
  four most active of the others (9-25, Fig. 42), the counts the thesis names;

for two configurations: ``before`` (the model data and cockpit before issue 9 point 5: AAOS
wrist ranges, Tables 5-6 read in the Table 4 frames, pivot (-0.038, 0.109, -0.587) m, hand z
horizontal) and ``after`` (the shipped data). The "before" data are the shipped files with
exactly those fields replaced, written to a temporary folder and read through the model's
``data_dir`` and the cockpit loader, so nothing else differs.

``--design`` re-derives the shipped pivot and grip roll instead: the pivot that puts the IK's
posture at 50 % at shoulder_extension 90, shoulder_adduction 0, elbow_extension -30 deg, and the
roll of the hand about the handle that minimises the configuration energy there, iterated to a
fixed point (docs/decisions.md, "The collective pivot").

Run: ``.venv/bin/python bench/collective_case.py [--design]`` (about 30 s).
"""

from __future__ import annotations

import argparse
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from arm_bringup.inputs import read_collective
from arm_ik.cockpit import cockpit_path, load_cockpit
from arm_ik.stage import NOMINAL_GUESS
from arm_ik.tracker import LeverIK
from arm_model import ArmModel
from arm_model.data import data_path
from arm_model.muscle_law import passive_energy

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "bags" / "liverpool_collective_sample.csv"
PRESET = "collective_pilot"

#: Thesis 4.3.2, in its order ("the more active shoulder muscles are ..."; "in the forearm,
#: the most active muscles are ...").
THESIS_SHOULDER = ("coracobrachialis", "deltoid_anterior", "pectoralis_major", "infraspinatus",
                   "latissimus_dorsi")
THESIS_FOREARM = ("brachialis", "brachioradialis", "flexor_carpi_radialis",
                  "flexor_carpi_ulnaris")
SHOULDER_MUSCLES = slice(0, 8)  # Table 5 "muscles connecting humerus to the rest of the body"

#: The fields issue 9 point 5 changed, with their values before it.
BEFORE_JOINT_RANGES = {"wrist_ulnar_deviation": [-20, 30], "wrist_extension": [-80, 70]}
BEFORE_GEOMETRY = {"muscle_points_from": "body_frame"}
BEFORE_COCKPIT = {"pivot_m": [-0.038, 0.109, -0.587], "hand_z_at_zero": [0.0, -1.0, 0.0]}


@dataclass
class Case:
    """One configuration on the shipped sample."""

    name: str
    model: ArmModel  # placed in the cockpit
    posture: np.ndarray  # (7,) rad, at 50 %
    activation: np.ndarray  # (N, 25)
    reserve_max: float  # N m, largest reserve torque over the sample
    lowest_percent: int  # lowest lever setting [% of travel] the IK solves, in 1 % steps


def _write_yaml(path: Path, doc: dict) -> Path:
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return path


def before_files(folder: Path) -> tuple[Path, Path]:
    """(model data folder, cockpit YAML) of the configuration before issue 9 point 5."""
    joints = yaml.safe_load(data_path("joints.yaml").read_text(encoding="utf-8"))
    for joint in joints["joints"]:
        if joint["name"] in BEFORE_JOINT_RANGES:
            joint["range_deg"] = BEFORE_JOINT_RANGES[joint["name"]]
            joint["range_source"] = "AAOS 1965 (Norkin & White 2016, App. A)"
    geometry = yaml.safe_load(data_path("geometry.yaml").read_text(encoding="utf-8"))
    geometry.update(BEFORE_GEOMETRY)
    cockpit = yaml.safe_load(cockpit_path("collective").read_text(encoding="utf-8"))
    cockpit.update(BEFORE_COCKPIT)
    data = folder / "model_data"
    data.mkdir()
    _write_yaml(data / "joints.yaml", joints)
    _write_yaml(data / "geometry.yaml", geometry)
    return data, _write_yaml(folder / "collective_before.yaml", cockpit)


def _lever_log():
    samples = [s for s, _ in read_collective(SAMPLE).messages]
    t = np.array([s.stamp_ns for s in samples]) * 1e-9
    return t, *(np.array([getattr(s, k) for s in samples])
                for k in ("angle", "rate", "acceleration"))


def run_case(name: str, data_dir: Path | None, cockpit_file: str | Path, log) -> Case:
    from arm_dynamics.optimisation import StaticOptimisation

    cockpit = load_cockpit(cockpit_file)
    ik = LeverIK(ArmModel.preset(PRESET, cockpit.side, data_dir=data_dir), cockpit)
    q50 = ik.initial_posture(cockpit.reference_angle, NOMINAL_GUESS)
    # reach: lower the lever in 1 % steps, each solve starting from the last posture
    lowest, guess = 0, q50
    for percent in range(-1, -50, -1):
        try:
            guess = ik.initial_posture(cockpit.angle_from_percent(percent), guess)
        except Exception:  # unreachable or no convergence: the reach limit
            break
        lowest = percent
    t, angle, rate, acc = log
    ik.reset(ik.initial_posture(angle[0], NOMINAL_GUESS))
    trajectory = ik.track(t, angle, rate, acc)  # raises on any failing sample
    solution = StaticOptimisation(ik.model).solve_many(trajectory.q, trajectory.qd,
                                                       trajectory.qdd)
    return Case(name, ik.model, q50, solution.activation, float(np.abs(solution.reserve).max()),
                lowest)


def cases() -> list[Case]:
    log = _lever_log()
    with tempfile.TemporaryDirectory() as tmp:
        data, cockpit = before_files(Path(tmp))
        before = run_case("before", data, cockpit, log)
    return [before, run_case("after", None, "collective", log)]


def anatomical(q: np.ndarray) -> list[str]:
    """The 7 angles [rad] in words (docs/interfaces.md: thesis angles in model coordinates)."""
    d = np.degrees(q)

    def signed(value, positive, negative):
        return f"{abs(value):.1f}° {positive if value >= 0 else negative}"

    return [signed(d[0], "external rotation", "internal rotation"),
            signed(90.0 - d[1], "flexion (forward of the trunk line)",
                   "extension (behind the trunk line)"),
            signed(d[2], "adduction", "abduction"),
            f"{-d[3]:.1f}° flexion",
            signed(d[4] - 90.0, "pronation from neutral", "supination from neutral"),
            signed(d[5], "ulnar deviation", "radial deviation"),
            signed(d[6], "extension", "flexion")]


def _ranked(case: Case, muscles: slice | np.ndarray, count: int) -> str:
    names = np.array(case.model.muscle_names)[muscles]
    mean = case.activation.mean(axis=0)[muscles]
    order = np.argsort(-mean)[:count]
    return ", ".join(f"{names[i].replace('_', ' ')} {mean[i]:.3f}" for i in order)


def table(before: Case, after: Case) -> str:
    joints = ("shoulder rotation", "shoulder flexion/extension", "shoulder abduction/adduction",
              "elbow", "forearm", "wrist deviation", "wrist flexion/extension")
    thesis = ("—", "upper arm \"almost alongside the body\"", "(same)",
              "\"slightly flexed\"", "—", "—", "\"flexed\" (to grasp the handle)")
    lines = ["| at 50 % of travel | before | after | thesis 4.3.1-4.3.2 |",
             "|---|---|---|---|"]
    for row in zip(joints, anatomical(before.posture), anatomical(after.posture), thesis):
        lines.append("| " + " | ".join(row) + " |")
    others = np.arange(8, 25)
    lines += [
        "| most active shoulder muscles (1-8), mean a | " + _ranked(before, SHOULDER_MUSCLES, 5)
        + " | " + _ranked(after, SHOULDER_MUSCLES, 5) + " | "
        + ", ".join(n.replace("_", " ") for n in THESIS_SHOULDER) + " |",
        "| most active arm and forearm muscles (9-25), mean a | " + _ranked(before, others, 4)
        + " | " + _ranked(after, others, 4) + " | "
        + ", ".join(n.replace("_", " ") for n in THESIS_FOREARM) + " |",
        "| most active of all 25, mean a | " + _ranked(before, np.arange(25), 6) + " | "
        + _ranked(after, np.arange(25), 6) + " | — |",
    ]
    return "\n".join(lines)


def summary(case: Case) -> str:
    x = case.model.muscle_lengths(case.posture) / case.model.optimal_lengths
    passive = case.model.muscle_state(case.posture, np.zeros(7), np.zeros(25)).passive
    pq = case.model.muscle_names.index("pronator_quadratus")
    found_s = len(set(THESIS_SHOULDER) & set(
        np.array(case.model.muscle_names)[np.argsort(-case.activation.mean(0)[:8])[:5]]))
    mean = case.activation.mean(axis=0)
    others = [case.model.muscle_names[8 + i] for i in np.argsort(-mean[8:])[:4]]
    found_f = len(set(THESIS_FOREARM) & set(others))
    return (f"{case.name}: q at 50 % = {np.round(np.degrees(case.posture), 1).tolist()} deg; "
            f"pronator quadratus l/L0 {x[pq]:.3f}, passive {passive[pq]:.1f} N; "
            f"thesis muscles among the top 5 shoulder / top 4 others: {found_s}/5, {found_f}/4; "
            f"largest reserve {case.reserve_max:.1e} N m; lever reachable down to "
            f"{case.lowest_percent} % of travel")


# ----------------------------------------------------------------------------- the design
def configuration_energy(ik: LeverIK, q: np.ndarray) -> float:
    """The IK's position-level energy without the distance term [J]: ergonomic springs plus
    the muscles' passive elastic energy."""
    m = ik.model
    return float(ik.springs.energy(q) + passive_energy(m.muscle_lengths(q), m.optimal_lengths,
                                                       m.peak_forces).sum())


def design(targets_deg=(90.0, 0.0, -30.0)) -> None:
    """Re-derive the shipped pivot and roll (module docstring)."""
    from dataclasses import replace

    from scipy.optimize import least_squares, minimize_scalar

    from arm_ik.cockpit import _frame_from_axes

    base = load_cockpit("collective")
    model = ArmModel.preset(PRESET, base.side)

    def cockpit(pivot, roll_deg):
        r = np.radians(roll_deg)
        return replace(base, pivot=np.asarray(pivot, dtype=float), hand_rotation=_frame_from_axes(
            np.array([1.0, 0.0, 0.0]), np.array([0.0, -np.cos(r), np.sin(r)])))

    def solve(pivot, roll_deg):
        ik = LeverIK(model, cockpit(pivot, roll_deg))
        return ik, ik.initial_posture(base.reference_angle, NOMINAL_GUESS)

    def residual(pivot, roll_deg):
        q = np.degrees(solve(pivot, roll_deg)[1])
        return q[[1, 2, 3]] - np.asarray(targets_deg)

    pivot, roll = np.array(base.pivot), 0.0
    for _ in range(10):
        pivot = least_squares(residual, pivot, args=(roll,), diff_step=1e-3, xtol=1e-12).x
        best = minimize_scalar(lambda r, pivot=pivot: configuration_energy(*solve(pivot, r)),
                               bounds=(-30.0, 60.0), method="bounded", options={"xatol": 0.01})
        print(f"pivot {np.round(pivot, 5).tolist()} m, energy-optimal roll {best.x:.2f} deg")
        converged = abs(best.x - roll) < 0.02
        roll = best.x
        if converged:
            break
    shipped_pivot, shipped_roll = np.round(pivot, 3), round(roll)
    for label, p, r in (("fixed point", pivot, roll), ("rounded (shipped)", shipped_pivot,
                                                       shipped_roll)):
        ik, q = solve(p, r)
        print(f"{label}: pivot {np.round(p, 4).tolist()} m, roll {r:.2f} deg, q = "
              f"{np.round(np.degrees(q), 2).tolist()} deg, energy "
              f"{configuration_energy(ik, q):.4f} J")
    ik, q = solve(shipped_pivot, 0.0)
    print(f"same pivot, hand z horizontal (roll 0): q = {np.round(np.degrees(q), 2).tolist()} "
          f"deg, energy {configuration_energy(ik, q):.4f} J")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--design", action="store_true",
                        help="re-derive the shipped pivot and grip roll instead")
    args = parser.parse_args()
    if args.design:
        design()
        return
    before, after = cases()
    print(table(before, after))
    print()
    print(summary(before))
    print(summary(after))


if __name__ == "__main__":
    main()
