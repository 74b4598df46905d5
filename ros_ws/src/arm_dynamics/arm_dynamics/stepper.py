r"""Validation study "stepper" (thesis section 3.6.2, Fig. 35, after Huang et al.). ROS-free.

The right hand holds the handlebar of a stepper (cockpit ``stepper``: grip 350 mm anterior and
100 mm lateral of the shoulder at shoulder height, 1200 mm bar hinged about a y-parallel axis
1200 mm below the grip). The bar is driven by a sinusoid of amplitude A = 8 deg at f = 1.25 Hz,
with the analytic rate and acceleration,

.. math::

    \theta(t) = \theta_0 - s A \cos\omega t,\quad \dot\theta = s A \omega \sin\omega t,\quad
    \ddot\theta = s A \omega^2 \cos\omega t,\qquad \omega = 2\pi f,

sampled at about 1 kHz (an even number of samples per cycle: 800 at 1.25 Hz, exactly 1 ms),
over several cycles; the first is discarded as transient. The sign s is chosen from the cockpit
so that every cycle starts with the handlebar at its most forward position (largest grip x):
the first half of the cycle is the **pull** (the hand moves toward the body, grip x
decreasing), the second half the **push** (hand forward), the thesis' order ("in the first part
of the cycle, i.e. with the hand pulling toward the body, [...] while in the second part, as
the hand pushes the handle forward"). The turning points belong to the half they start.

The inverse kinematics (an :class:`arm_ik.tracker.LeverIK`, built by the caller: a stage never
imports another stage) gives q, q̇, q̈; the static optimisation
(:class:`arm_dynamics.optimisation.StaticOptimisation`, gravity the only field, no handle force:
the hand follows the imposed motion) gives the 25 activations and the reserve torques. Per
Huang's four EMG bundles (the model's heads averaged for biceps and triceps) the study reports
the mean activation in each phase, over the retained cycles, and checks the phase order the
thesis states, recorded here as data (:data:`BUNDLES`): pull = deltoid anterior + triceps,
push = biceps + deltoid posterior. A bundle "activates in" the phase whose mean is higher by
more than :data:`ORDER_TOLERANCE`. The check is a report, not a gate.

The thesis' phases can also be read as halves of the handlebar's *position*: its figure's
cycle may start at mid travel with the hand moving toward the body, so that its "first part"
is the half cycle the hand spends behind its mid position. The study reports that split too
(:data:`BY_POSITION`, "pull side" = hand behind mid travel); the primary check is the split by
motion (:data:`BY_MOTION`), the thesis' literal words (docs/decisions.md).

The study's files, figure and printed table are ``arm_bringup.studies.stepper.files``'s: a stage
package computes, it writes no files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .optimisation import StaticOptimisation

#: Handlebar drive of thesis 3.6.2: +-8 deg at 1.25 Hz.
THESIS_AMPLITUDE_DEG = 8.0
THESIS_FREQUENCY_HZ = 1.25
#: Nominal sampling rate [Hz] (the pipeline's 1 kHz).
SAMPLE_RATE_HZ = 1000.0
#: Cycles simulated by default, and how many of them are discarded as transient.
CYCLES = 5
TRANSIENT_CYCLES = 1
#: A bundle activates in a phase if its mean there exceeds the other phase's by more than this.
ORDER_TOLERANCE = 1e-3

PULL, PUSH = "pull", "push"
PHASES = (PULL, PUSH)
#: How the cycle is split into its pull and push halves: by the hand's motion (pull = moving
#: toward the body; the primary check) or by its position (pull side = behind mid travel).
BY_MOTION, BY_POSITION = "motion", "position"
SPLITS = {BY_MOTION: "pull = hand moving toward the body, push = moving forward",
          BY_POSITION: "pull side = hand behind its mid position, push side = ahead of it"}

#: Nominal guess [rad] for the stepper's initial posture (the collective's
#: ``arm_ik.stage.NOMINAL_GUESS`` is for a left hand low beside the seat): the posture the
#: ``thesis_reference`` preset settles in at the handlebar's mid position, rounded to the
#: degree. Shoulder extension 46 deg (upper arm half-way from forward to hanging), abducted
#: 43 deg and internally rotated 18 deg (the elbow out to the side), elbow flexed 108 deg,
#: forearm 25 deg from full supination, wrist extended 37 deg and in 41 deg ulnar deviation;
#: every joint stays within its range over the cycle, for all four presets. Of the IK's minima
#: from 42 starting points (both nominal guesses and 40 uniform in the joint ranges) it has the
#: least configuration energy (springs + passive muscles 3.8 J); the next two, 4.4 J (forearm
#: pronated 155 deg, wrist flexed 74 deg) and 7.9 J (forearm thumb-up, 66 deg of ulnar
#: deviation, beyond the wrist's 45), are not used.
STEPPER_GUESS = np.radians([-18.0, 46.0, -43.0, -108.0, 25.0, 41.0, 37.0])

THESIS_STATEMENT = (
    "In the first part of the cycle, i.e. with the hand pulling toward the body, the Deltoid "
    "Anterior and the Triceps activate to flex the shoulder and the elbow, while in the second "
    "part, as the hand pushes the handle forward, the Biceps and the Deltoid Posterior activate "
    "to perform the opposite joint rotations. (thesis 3.6.2)")


@dataclass(frozen=True)
class Bundle:
    """One of Huang's four EMG bundles and the phase the thesis says it activates in.

    Attributes:
        key: Identifier, e.g. ``"triceps"``.
        label: Human-readable name.
        muscles: The model's muscles of the bundle (its heads); the bundle's activation is
            their mean.
        expected: The phase the thesis states (:data:`PULL` or :data:`PUSH`).
        action: What the bundle does anatomically (shoulder flexor, ...).
    """

    key: str
    label: str
    muscles: tuple[str, ...]
    expected: str
    action: str


#: Huang's bundles in the thesis' figure order, with the thesis' expected phase (3.6.2).
BUNDLES: tuple[Bundle, ...] = (
    Bundle("deltoid_anterior", "deltoid anterior", ("deltoid_anterior",), PULL,
           "shoulder flexor"),
    Bundle("deltoid_posterior", "deltoid posterior", ("deltoid_posterior",), PUSH,
           "shoulder extensor"),
    Bundle("biceps", "biceps", ("biceps_long", "biceps_short"), PUSH, "elbow flexor"),
    Bundle("triceps", "triceps", ("triceps_long", "triceps_lateral_medial"), PULL,
           "elbow extensor"),
)
#: The muscles reported (CSV, table, figure), bundle by bundle.
REPORTED_MUSCLES: tuple[str, ...] = tuple(m for b in BUNDLES for m in b.muscles)


def bundle(key: str) -> Bundle:
    for b in BUNDLES:
        if b.key == key:
            return b
    raise KeyError(f"unknown bundle {key!r} (known: {', '.join(b.key for b in BUNDLES)})")


@dataclass(frozen=True)
class StepperDrive:
    """The sinusoidal handlebar drive.

    Attributes:
        amplitude: Handlebar amplitude A [rad] (either way of the mid position).
        frequency: f [Hz].
        cycles: Cycles simulated (> transient_cycles).
        transient_cycles: Leading cycles discarded.
        sample_rate: Nominal sampling rate [Hz]; the step is adjusted to an integer number of
            samples per cycle.
    """

    amplitude: float = math.radians(THESIS_AMPLITUDE_DEG)
    frequency: float = THESIS_FREQUENCY_HZ
    cycles: int = CYCLES
    transient_cycles: int = TRANSIENT_CYCLES
    sample_rate: float = SAMPLE_RATE_HZ

    def __post_init__(self) -> None:
        for name in ("amplitude", "frequency", "sample_rate"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"stepper drive: {name} must be positive, got {value!r}")
        if self.transient_cycles < 0 or self.cycles <= self.transient_cycles:
            raise ValueError(f"stepper drive: {self.cycles} cycles leave none after "
                             f"{self.transient_cycles} transient")
        if self.samples_per_cycle < 8:
            raise ValueError(f"stepper drive: {self.frequency:g} Hz leaves "
                             f"{self.samples_per_cycle} samples per cycle at "
                             f"{self.sample_rate:g} Hz (need at least 8)")

    @property
    def samples_per_cycle(self) -> int:
        """Samples per cycle: the even number nearest sample_rate / frequency (each phase
        gets half of them)."""
        return 2 * int(round(self.sample_rate / (2.0 * self.frequency)))

    @property
    def dt(self) -> float:
        """Sampling step [s]: one cycle is exactly :attr:`samples_per_cycle` steps."""
        return 1.0 / (self.frequency * self.samples_per_cycle)

    @property
    def omega(self) -> float:
        return 2.0 * math.pi * self.frequency

    def time(self) -> NDArray[np.float64]:
        """Sample times [s], (cycles * samples_per_cycle,), from 0."""
        return np.arange(self.cycles * self.samples_per_cycle) * self.dt

    def motion(self, t: NDArray[np.float64], centre: float = 0.0, sign: int = 1
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Handlebar angle [rad], rate [rad/s], acceleration [rad/s^2] at ``t``: the cycle
        starts at ``centre - sign * amplitude``."""
        w = self.omega
        c, s = np.cos(w * t), np.sin(w * t)
        a = sign * self.amplitude
        return centre - a * c, a * w * s, a * w * w * c


@dataclass(frozen=True)
class PhaseCheck:
    """The phase order of one bundle.

    Attributes:
        bundle: The bundle.
        means: Phase -> mean activation of the bundle over the retained cycles.
        head_means: Muscle -> phase -> mean activation.
        observed: The phase the bundle is more active in, or ``"neither"`` (means within
            :data:`ORDER_TOLERANCE`).
        peak_fraction: Where in the cycle (0..1, from the front turning point) the bundle's
            cycle-averaged activation peaks.
        peak: That peak activation.
    """

    bundle: Bundle
    means: dict[str, float]
    head_means: dict[str, dict[str, float]]
    observed: str
    peak_fraction: float
    peak: float

    @property
    def holds(self) -> bool:
        return self.observed == self.bundle.expected


@dataclass(frozen=True)
class StepperResult:
    """The study on one subject; arrays over the retained samples (M = retained cycles x
    samples per cycle), in time order.

    Attributes:
        preset, side, cockpit: Identification.
        drive: The drive; direction: its sign s (see the module docstring).
        initial_posture: The posture the trajectory starts from [rad] (7,).
        muscle_names: The model's 25 muscle names.
        t: Times [s] (M,); cycle: cycle index (M,) (the first retained is
            ``drive.transient_cycles``); fraction: position in the cycle, 0..1 (M,).
        angle, rate, acceleration: Handlebar drive [rad, rad/s, rad/s^2] (M,).
        grip: The grip point of the solved arm [m] (M, 3), world frame.
        q, qd, qdd: Joint kinematics (M, 7).
        ik_residual: Max |residual| per IK level (position, velocity, acceleration) (M, 3).
        activation: (M, 25); torque: c = M q̈ + h + g (M, 7); reserve: (M, 7) [N m];
            status: QP status (M,); residual: torque residual [N m] (M,).
    """

    preset: str
    side: str
    cockpit: str
    drive: StepperDrive
    direction: int
    initial_posture: NDArray[np.float64]
    muscle_names: tuple[str, ...]
    t: NDArray[np.float64]
    cycle: NDArray[np.int64]
    fraction: NDArray[np.float64]
    angle: NDArray[np.float64]
    rate: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    grip: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    ik_residual: NDArray[np.float64]
    activation: NDArray[np.float64]
    torque: NDArray[np.float64]
    reserve: NDArray[np.float64]
    status: NDArray[np.int64]
    residual: NDArray[np.float64]

    # -- phases and cycles -------------------------------------------------------------------
    @property
    def pull(self) -> NDArray[np.bool_]:
        """True in the pull half of each cycle (the grip moving toward the body)."""
        return self.fraction < 0.5

    @property
    def behind(self) -> NDArray[np.bool_]:
        """True while the grip is behind its mid position (nearer the body): the second and
        third quarters of the cycle."""
        return (self.fraction >= 0.25) & (self.fraction < 0.75)

    def pull_half(self, split: str = BY_MOTION) -> NDArray[np.bool_]:
        """The samples counted as pull by ``split`` (:data:`BY_MOTION` or :data:`BY_POSITION`)."""
        if split == BY_MOTION:
            return self.pull
        if split == BY_POSITION:
            return self.behind
        raise ValueError(f"unknown split {split!r} (known: {', '.join(SPLITS)})")

    @property
    def phase(self) -> NDArray[np.str_]:
        """``"pull"`` / ``"push"`` per sample."""
        return np.where(self.pull, PULL, PUSH)

    @property
    def cycle_grid(self) -> NDArray[np.float64]:
        """The normalised cycle, 0..1 (samples_per_cycle,)."""
        n = self.drive.samples_per_cycle
        return np.arange(n) / n

    def cycle_mean(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """(M,) values averaged over the retained cycles at each point of the cycle."""
        return np.asarray(values).reshape(-1, self.drive.samples_per_cycle).mean(axis=0)

    def phase_means(self, values: NDArray[np.float64], split: str = BY_MOTION
                    ) -> dict[str, float]:
        """Phase -> mean of (M,) values over that phase of every retained cycle."""
        values = np.asarray(values)
        pull = self.pull_half(split)
        return {PULL: float(values[pull].mean()), PUSH: float(values[~pull].mean())}

    # -- muscles -----------------------------------------------------------------------------
    def muscle(self, name: str) -> NDArray[np.float64]:
        """Activation of one muscle (M,)."""
        return self.activation[:, list(self.muscle_names).index(name)]

    def bundle_activation(self, key: str) -> NDArray[np.float64]:
        """Mean activation of a bundle's heads (M,)."""
        return np.mean([self.muscle(m) for m in bundle(key).muscles], axis=0)

    @property
    def reserve_max(self) -> NDArray[np.float64]:
        """max_j |r_j| per sample [N m] (M,)."""
        return np.abs(self.reserve).max(axis=1)

    def check(self, key: str, split: str = BY_MOTION) -> PhaseCheck:
        """The phase order of bundle ``key`` with the cycle split by ``split``."""
        b = bundle(key)
        values = self.bundle_activation(key)
        means = self.phase_means(values, split)
        heads = {m: self.phase_means(self.muscle(m), split) for m in b.muscles}
        if abs(means[PULL] - means[PUSH]) <= ORDER_TOLERANCE:
            observed = "neither"
        else:
            observed = PULL if means[PULL] > means[PUSH] else PUSH
        curve = self.cycle_mean(values)
        k = int(np.argmax(curve))
        return PhaseCheck(b, means, heads, observed, float(self.cycle_grid[k]), float(curve[k]))

    def checks_by(self, split: str) -> tuple[PhaseCheck, ...]:
        return tuple(self.check(b.key, split) for b in BUNDLES)

    @property
    def checks(self) -> tuple[PhaseCheck, ...]:
        """The primary check (split by motion), bundle by bundle."""
        return self.checks_by(BY_MOTION)

    @property
    def order_holds(self) -> bool:
        """The thesis' phase order holds for all four bundles (split by motion)."""
        return all(c.holds for c in self.checks)


def forward_sign(cockpit, centre: float, amplitude: float) -> int:
    """The drive sign s for which the cycle starts with the grip farthest forward (largest
    cockpit x), so that its first half is the pull."""
    ahead = cockpit.grip_pose(centre - amplitude).position[0]
    behind = cockpit.grip_pose(centre + amplitude).position[0]
    if ahead == behind:
        raise ValueError(f"cockpit {cockpit.name!r}: the handlebar does not move the grip in x")
    return 1 if ahead > behind else -1


def run_study(ik, drive: StepperDrive = StepperDrive(), guess: NDArray = STEPPER_GUESS,
              optimisation: StaticOptimisation | None = None) -> StepperResult:
    """Run the study.

    Args:
        ik: A lever tracker on the stepper cockpit (an :class:`arm_ik.tracker.LeverIK`: its
            ``model`` is the arm placed in the cockpit, ``cockpit``, ``initial_posture``,
            ``reset`` and ``track``). Its errors (unreachable grip, no convergence) propagate.
        drive: The handlebar drive.
        guess: Nominal guess of the initial posture [rad] (7,).
        optimisation: The static optimisation (default: :class:`StaticOptimisation` of
            ``ik.model``, gravity only, identity weights).
    """
    cockpit, model = ik.cockpit, ik.model
    centre = float(cockpit.reference_angle)
    sign = forward_sign(cockpit, centre, drive.amplitude)
    t = drive.time()
    angle, rate, acc = drive.motion(t, centre, sign)
    q0 = ik.initial_posture(angle[0], guess)
    ik.reset(q0)
    traj = ik.track(t, angle, rate, acc)
    so = optimisation or StaticOptimisation(model)
    n = drive.samples_per_cycle
    keep = slice(drive.transient_cycles * n, None)
    # the transient cycle is optimised too: it warms the QP's active set up like the rest
    sol = so.solve_many(traj.q, traj.qd, traj.qdd)
    index = np.arange(t.size)
    grip, _ = model.hand_pose(traj.q[keep])
    return StepperResult(
        preset=model.name, side=model.side, cockpit=cockpit.name, drive=drive, direction=sign,
        initial_posture=q0, muscle_names=tuple(model.muscle_names),
        t=t[keep], cycle=(index // n)[keep], fraction=((index % n) / n)[keep],
        angle=angle[keep], rate=rate[keep], acceleration=acc[keep], grip=grip,
        q=traj.q[keep], qd=traj.qd[keep], qdd=traj.qdd[keep],
        ik_residual=np.abs(traj.residuals[keep]).max(axis=2),
        activation=sol.activation[keep], torque=sol.torque[keep], reserve=sol.reserve[keep],
        status=sol.status[keep], residual=sol.residual[keep])


__all__ = ["BUNDLES", "BY_MOTION", "BY_POSITION", "Bundle", "CYCLES", "ORDER_TOLERANCE",
           "PHASES", "PULL", "PUSH", "PhaseCheck", "REPORTED_MUSCLES", "SAMPLE_RATE_HZ", "SPLITS",
           "STEPPER_GUESS", "StepperDrive", "StepperResult", "THESIS_AMPLITUDE_DEG",
           "THESIS_FREQUENCY_HZ", "THESIS_STATEMENT", "TRANSIENT_CYCLES", "bundle",
           "forward_sign", "run_study"]
