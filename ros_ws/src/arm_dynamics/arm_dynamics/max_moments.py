r"""Validation study "maximum isometric joint moments" (thesis section 3.6.1, Tables 8-13,
Figs. 28-33). ROS-free; numpy only.

For each of six joint motions one joint coordinate is swept slowly, at
:math:`\omega = 0.12217` rad/s (7 deg/s, thesis 3.6.1), with every other coordinate held in a
fixed posture. At each sample the agonist group of one direction is fully activated (a = 1),
every other muscle is passive (a = 0), there is no gravity and no inertia: the moment is the
muscle torque alone, :math:`\tau_m = -L^T F` (:meth:`arm_model.ArmModel.muscle_torques`),
component of the swept joint, with the sign of that direction. The same sweep with every
muscle passive gives the passive moment, so the active part of a curve is
``moment - sign * passive``.

Choices (the thesis is silent or self-contradictory; see each :class:`Motion`'s ``note``):

* Sweep direction and velocity: each motion is swept once in the thesis' direction
  (abduction 0 -> 90 deg, flexion 0 -> 90 deg, elbow 0 -> 140 deg flexion, from supination to
  pronation, wrist from flexion to extension, from radial to ulnar deviation); the joint
  velocity :math:`\dot q_j = \pm\omega` enters the muscle law (f2), so the agonists of the
  swept direction shorten slowly and the antagonist group lengthens slowly (f2 differs from its
  isometric value 1.011 by about 2 % at most here).
* Table 8's two headings are swapped in the thesis (it lists deltoid middle, infraspinatus and
  supraspinatus as adductors). Here abductors = deltoid middle, supraspinatus, infraspinatus
  and adductors = deltoid anterior, pectoralis major, latissimus dorsi; with the model's
  geometry the first group does produce an abduction moment and the second an adduction moment
  (``tests/test_max_moments.py`` checks it), and the peaks land on the thesis' 71 / 82 N m.
* Postures: shoulder motions start from the arm hanging (q2 = +90 deg) with q1 = q5 = 0: the
  forearm fully supinated, so with the elbow straight the palm faces forward (thesis 3.6.1.2).
  Elbow flexion keeps that forearm (q5 = 0, supinated). Forearm and wrist motions start from the
  thesis reference posture q = 0 (humerus horizontal and forward, elbow straight, palm up).
* Thesis-convention angles: abduction angle = -q3, shoulder flexion angle = 90 deg - q2,
  elbow flexion angle = -q4, pronation angle = q5 - 90 deg (-90 = fully supinated, Fig. 31),
  wrist angle = q7 (extension positive, Fig. 32), deviation angle = q6 (ulnar positive, Fig. 33).
* Abduction is swept to 90 deg as in the thesis, beyond the model's capped range of motion
  (80 deg): the muscle torques are smooth there (the Cardan singularity at |q3| = 90 deg only
  affects orientation/angular-velocity maps, not muscle lengths).

Moments are reported positive in their own direction (an abduction moment for the abductor
group, an adduction moment for the adductor group, ...), like the thesis' peak values.

The study's CSVs, figures and printed table are ``arm_bringup.studies.max_moments.files``'s: a
stage package computes, it writes no files.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

#: Sweep rate of every motion [rad/s] (7 deg/s, thesis 3.6.1).
OMEGA = 0.12217
#: Default sampling step of the sweeps [deg].
STEP_DEG = 1.0


@dataclass(frozen=True)
class Direction:
    """One direction of a joint motion and the agonist group that drives it.

    Attributes:
        name: Direction name, e.g. ``"abduction"``.
        sign: The moment in this direction is ``sign * tau[joint]`` (tau = muscle torques).
        muscles: Agonist muscle names (model names, thesis Tables 8-13).
        thesis_peak: The thesis' peak moment [N m], or None where it gives only a curve.
        thesis_note: Where the thesis states it (or which figure has the curve).
        group: Name of the agonist group, e.g. ``"abductors"``.
    """

    name: str
    sign: int
    muscles: tuple[str, ...]
    thesis_peak: float | None
    thesis_note: str
    group: str = ""


@dataclass(frozen=True)
class Motion:
    """One joint motion of the study.

    Attributes:
        key: Identifier, also the CSV/PNG file stem, e.g. ``"shoulder_abduction"``.
        title: Human-readable title.
        section: Thesis section, e.g. ``"3.6.1.1"``.
        figure: Thesis figure with the reference curves, e.g. ``"Fig. 28"``.
        joint: Model joint name of the swept coordinate.
        posture_deg: The fixed posture [deg], 7 values in model joint order; the swept
            coordinate's entry is overwritten by the sweep.
        start_deg, stop_deg: Sweep of the joint coordinate [deg] (model convention), in the
            order it is swept.
        angle_name: Name of the thesis-convention angle (CSV column stem).
        angle_label: Axis label of the thesis-convention angle.
        angle_offset_deg, angle_scale: thesis angle = offset + scale * q_joint [deg].
        directions: The two directions (agonist group, antagonist group).
        note: Posture and convention choices.
    """

    key: str
    title: str
    section: str
    figure: str
    joint: str
    posture_deg: tuple[float, ...]
    start_deg: float
    stop_deg: float
    angle_name: str
    angle_label: str
    angle_offset_deg: float
    angle_scale: float
    directions: tuple[Direction, Direction]
    note: str = ""

    def thesis_angle_deg(self, q_joint_rad: NDArray[np.float64]) -> NDArray[np.float64]:
        """Thesis-convention angle [deg] of joint coordinate values [rad]."""
        return self.angle_offset_deg + self.angle_scale * np.degrees(q_joint_rad)

    def direction(self, name: str) -> Direction:
        for d in self.directions:
            if d.name == name:
                return d
        raise KeyError(f"motion {self.key!r} has no direction {name!r}")


_HANGING = (0.0, 90.0, 0.0, 0.0, 0.0, 0.0, 0.0)
_REFERENCE = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
_WRIST_FLEXORS = ("flexor_carpi_radialis", "flexor_carpi_ulnaris",
                  "flexor_digitorum_superficialis", "abductor_pollicis_longus")
_WRIST_EXTENSORS = ("extensor_carpi_radialis", "extensor_carpi_ulnaris", "extensor_digitorum")

#: The six motions of thesis 3.6.1 with their agonist groups (Tables 8-13).
MOTIONS: tuple[Motion, ...] = (
    Motion(
        key="shoulder_abduction", title="Shoulder abduction / adduction", section="3.6.1.1",
        figure="Fig. 28", joint="shoulder_adduction", posture_deg=_HANGING,
        start_deg=0.0, stop_deg=-90.0,
        angle_name="abduction_angle", angle_label="abduction angle [deg] (0 = arm hanging)",
        angle_offset_deg=0.0, angle_scale=-1.0,
        directions=(
            Direction("abduction", -1, ("deltoid_middle", "supraspinatus", "infraspinatus"),
                      71.0, "thesis 3.6.1.1, Fig. 28 (Table 8 headings swapped in the thesis)",
                      group="abductors"),
            Direction("adduction", +1,
                      ("deltoid_anterior", "pectoralis_major", "latissimus_dorsi"),
                      82.0, "thesis 3.6.1.1, Fig. 28 (Table 8 headings swapped in the thesis)",
                      group="adductors"),
        ),
        note="arm hanging (q2 = +90 deg), q1 = q5 = 0 (palm forward), elbow straight; "
             "q3 from 0 to -90 deg",
    ),
    Motion(
        key="shoulder_flexion", title="Shoulder flexion / extension", section="3.6.1.2",
        figure="Fig. 29", joint="shoulder_extension", posture_deg=_HANGING,
        start_deg=90.0, stop_deg=0.0,
        angle_name="flexion_angle", angle_label="shoulder flexion angle [deg] (0 = arm hanging)",
        angle_offset_deg=90.0, angle_scale=-1.0,
        directions=(
            Direction("flexion", -1, ("deltoid_anterior", "deltoid_middle", "pectoralis_major"),
                      107.0, "thesis 3.6.1.2, Fig. 29", group="flexors"),
            Direction("extension", +1, ("deltoid_posterior", "latissimus_dorsi"),
                      None, "curve as thesis Fig. 29", group="extensors"),
        ),
        note="from the arm hanging, palm forward (q1 = q5 = 0: forearm fully supinated), elbow "
             "straight; q2 from 90 to 0 deg (humerus horizontal, forward)",
    ),
    Motion(
        key="elbow_flexion", title="Elbow flexion / extension", section="3.6.1.3",
        figure="Fig. 30", joint="elbow_extension",
        posture_deg=(0.0, 80.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        start_deg=0.0, stop_deg=-140.0,
        angle_name="elbow_flexion_angle",
        angle_label="elbow flexion angle [deg] (0 = fully extended)",
        angle_offset_deg=0.0, angle_scale=-1.0,
        directions=(
            Direction("flexion", -1, ("brachialis", "brachioradialis", "biceps_long",
                                      "biceps_short", "pronator_teres"),
                      73.0, "thesis 3.6.1.3, Fig. 30 (literature 75-80 N m)", group="flexors"),
            Direction("extension", +1, ("triceps_long", "triceps_lateral_medial"),
                      None, "curve as thesis Fig. 30", group="extensors"),
        ),
        note="upper arm at 10 deg flexion (q2 = 80 deg), forearm supinated (q5 = 0); "
             "q4 from 0 to -140 deg",
    ),
    Motion(
        key="forearm_pronation", title="Forearm pronation / supination", section="3.6.1.4",
        figure="Fig. 31", joint="forearm_pronation", posture_deg=_REFERENCE,
        start_deg=0.0, stop_deg=110.0,
        angle_name="pronation_angle",
        angle_label="pronation angle [deg] (-90 = fully supinated)",
        angle_offset_deg=-90.0, angle_scale=1.0,
        directions=(
            Direction("pronation", +1,
                      ("brachioradialis", "pronator_quadratus", "pronator_teres"),
                      None, "curve as thesis Fig. 31", group="pronators"),
            Direction("supination", -1, ("supinator", "biceps_long", "biceps_short"),
                      None, "curve as thesis Fig. 31", group="supinators"),
        ),
        note="humerus horizontal and forward, elbow straight, palm up (q = 0); q5 from 0 "
             "to 110 deg",
    ),
    Motion(
        key="wrist_flexion", title="Wrist flexion / extension", section="3.6.1.5",
        figure="Fig. 32", joint="wrist_extension", posture_deg=_REFERENCE,
        start_deg=-50.0, stop_deg=50.0,
        angle_name="wrist_angle", angle_label="wrist angle [deg] (extension positive)",
        angle_offset_deg=0.0, angle_scale=1.0,
        directions=(
            Direction("flexion", -1, _WRIST_FLEXORS, None, "curve as thesis Fig. 32",
                      group="flexors"),
            Direction("extension", +1, _WRIST_EXTENSORS, None, "curve as thesis Fig. 32",
                      group="extensors"),
        ),
        note="humerus horizontal and forward, elbow straight, palm up (q = 0); q7 from -50 "
             "to +50 deg",
    ),
    Motion(
        key="wrist_deviation", title="Wrist ulnar / radial deviation", section="3.6.1.6",
        figure="Fig. 33", joint="wrist_ulnar_deviation", posture_deg=_REFERENCE,
        start_deg=-20.0, stop_deg=20.0,
        angle_name="deviation_angle", angle_label="wrist deviation angle [deg] (ulnar positive)",
        angle_offset_deg=0.0, angle_scale=1.0,
        directions=(
            Direction("ulnar_deviation", +1,
                      ("flexor_carpi_ulnaris", "extensor_carpi_ulnaris", "extensor_digitorum",
                       "flexor_digitorum_superficialis"),
                      None, "curve as thesis Fig. 33", group="ulnar deviators"),
            Direction("radial_deviation", -1,
                      ("extensor_carpi_radialis", "flexor_carpi_radialis",
                       "abductor_pollicis_longus"),
                      None, "curve as thesis Fig. 33", group="radial deviators"),
        ),
        note="humerus horizontal and forward, elbow straight, palm up (q = 0); q6 from -20 "
             "to +20 deg",
    ),
)

MOTION_KEYS = tuple(m.key for m in MOTIONS)


def motion(key: str) -> Motion:
    """The motion with identifier ``key``."""
    for m in MOTIONS:
        if m.key == key:
            return m
    raise KeyError(f"unknown motion {key!r} (known: {', '.join(MOTION_KEYS)})")


@dataclass(frozen=True)
class MotionResult:
    """Moment curves of one motion.

    Attributes:
        motion: The motion description.
        joint_index: Index of the swept coordinate in the model's joint order.
        q: Swept joint coordinate [rad], shape (n,), in sweep order.
        angle_deg: Thesis-convention angle [deg], shape (n,).
        postures: Full joint vectors [rad], shape (n, 7).
        qd: Joint velocity vector used in the muscle law [rad/s], shape (7,).
        moments: Direction name -> moment [N m] in that direction with its agonist group at
            a = 1 (all other muscles passive), shape (n,).
        passive: Moment [N m] with every muscle passive (a = 0), positive in the first
            direction, shape (n,).
    """

    motion: Motion
    joint_index: int
    q: NDArray[np.float64]
    angle_deg: NDArray[np.float64]
    postures: NDArray[np.float64]
    qd: NDArray[np.float64]
    moments: dict[str, NDArray[np.float64]]
    passive: NDArray[np.float64]

    def passive_in(self, direction: str) -> NDArray[np.float64]:
        """The passive moment [N m] expressed positive in ``direction``."""
        first = self.motion.directions[0]
        return self.passive * (self.motion.direction(direction).sign * first.sign)

    def active(self, direction: str) -> NDArray[np.float64]:
        """The active part [N m] of ``direction``'s moment (its curve minus the passive one)."""
        return self.moments[direction] - self.passive_in(direction)

    def peak(self, direction: str) -> tuple[float, float]:
        """(peak moment [N m], thesis angle at the peak [deg]) of ``direction``."""
        m = self.moments[direction]
        i = int(np.argmax(m))
        return float(m[i]), float(self.angle_deg[i])


@dataclass(frozen=True)
class StudyResult:
    """The whole study for one model."""

    preset: str
    side: str
    motions: tuple[MotionResult, ...]
    omega: float = OMEGA
    step_deg: float = STEP_DEG

    def __getitem__(self, key: str) -> MotionResult:
        for r in self.motions:
            if r.motion.key == key:
                return r
        raise KeyError(key)


@dataclass(frozen=True)
class SummaryRow:
    """One row of the peak table."""

    motion: str
    direction: str
    peak_Nm: float
    angle_at_peak_deg: float
    thesis_peak_Nm: float | None
    thesis_note: str = field(default="")


def sweep_degrees(m: Motion, step_deg: float = STEP_DEG) -> NDArray[np.float64]:
    """Joint coordinate samples [deg] of a motion, from start to stop inclusive, every
    ``step_deg`` (the last step is shortened if the range is not a multiple)."""
    if not step_deg > 0:
        raise ValueError("step_deg must be positive")
    span = m.stop_deg - m.start_deg
    n = int(math.floor(abs(span) / step_deg + 1e-9))
    deg = m.start_deg + math.copysign(step_deg, span) * np.arange(n + 1)
    if abs(deg[-1] - m.stop_deg) > 1e-9:
        deg = np.append(deg, m.stop_deg)
    return deg


def sweep_coordinates(m: Motion, step_deg: float = STEP_DEG) -> NDArray[np.float64]:
    """Joint coordinate samples [rad] of a motion (:func:`sweep_degrees` in radians)."""
    return np.radians(sweep_degrees(m, step_deg))


def _activation(model, muscles: Iterable[str]) -> NDArray[np.float64]:
    names = list(model.muscle_names)
    a = np.zeros(len(names))
    for name in muscles:
        a[names.index(name)] = 1.0
    return a


def run_motion(model, m: Motion, step_deg: float = STEP_DEG,
               omega: float = OMEGA) -> MotionResult:
    """Sweep one motion on ``model`` (an :class:`arm_model.ArmModel`)."""
    j = list(model.joint_names).index(m.joint)
    deg = sweep_degrees(m, step_deg)
    q_j = np.radians(deg)
    base = np.radians(np.asarray(m.posture_deg, dtype=float))
    postures = np.repeat(base[None, :], q_j.size, axis=0)
    postures[:, j] = q_j
    qd = np.zeros(len(model.joint_names))
    qd[j] = math.copysign(omega, m.stop_deg - m.start_deg)
    acts = {d.name: _activation(model, d.muscles) for d in m.directions}
    relaxed = np.zeros(len(model.muscle_names))
    moments = {d.name: np.empty(q_j.size) for d in m.directions}
    passive = np.empty(q_j.size)
    first = m.directions[0]
    for k, q in enumerate(postures):
        for d in m.directions:
            moments[d.name][k] = d.sign * model.muscle_torques(q, qd, acts[d.name])[j]
        passive[k] = first.sign * model.muscle_torques(q, qd, relaxed)[j]
    angle = m.angle_offset_deg + m.angle_scale * deg + 0.0  # exact on the degree grid, no -0.0
    return MotionResult(m, j, q_j, angle, postures, qd, moments, passive)


def run_study(model, motions: Sequence[Motion] = MOTIONS, step_deg: float = STEP_DEG,
              omega: float = OMEGA) -> StudyResult:
    """Run every motion of the study on ``model``."""
    return StudyResult(model.name, model.side,
                       tuple(run_motion(model, m, step_deg, omega) for m in motions),
                       omega, step_deg)


def summary_rows(study: StudyResult) -> list[SummaryRow]:
    """The peak table: one row per motion and direction."""
    rows = []
    for r in study.motions:
        for d in r.motion.directions:
            peak, at = r.peak(d.name)
            rows.append(SummaryRow(r.motion.key, d.name, peak, at, d.thesis_peak, d.thesis_note))
    return rows
