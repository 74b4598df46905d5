r"""A lever trace for the impedance studies: read from a log or a bag, its frozen instants, and a
pilot's inverse kinematics along it (``arm study tlam`` and ``arm study body-types``).

The stages' ROS-free cores are called directly, as the pipeline's stages call them:

1. the log (CSV, imported and filtered as ``arm process`` does, or a bag of
   ``/inceptor/collective``) gives the lever angle θ [rad], rate and acceleration at 1 kHz;
2. per pilot, the collective cockpit with the seat moved for that pilot
   (:meth:`arm_ik.cockpit.LeverCockpit.seated`) and :class:`arm_ik.tracker.LeverIK` started as
   the IK stage starts it (the energy minimum from :data:`arm_ik.stage.NOMINAL_GUESS` at the
   first sample), tracking the log up to the last instant needed (the tracker is time-marching:
   an instant's posture depends on the samples before it);
3. the frozen instants of thesis 4.3.3 (every 5 s from 2.5 s) as rows of the trace's grid
   (:func:`frozen_rows`, :func:`row_at`); the static optimisation is solved at those rows only
   (:mod:`.tlam.compute`, :mod:`.body_types.compute`): its QP is strictly convex, so solving
   only those samples gives the same activations as solving every sample;
4. the lever twist g = ``cockpit.grip_twist(θ, 1)`` [m/rad; rad/rad] of the seated cockpit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_ik.cockpit import LeverCockpit
from arm_ik.stage import NOMINAL_GUESS
from arm_ik.tracker import LeverIK
from arm_impedance.errors import ImpedanceInputError
from arm_model import ArmModel

from ..inputs import read_collective, samples_to_trace
from ..logs import CollectiveTrace, import_log
from ..logs.formats import is_log_file
from .errors import StudyError
from .thesis import FROZEN_FIRST_S, FROZEN_PERIOD_S

#: The cockpit of both studies (the thesis' collective, its pilot's left arm).
COCKPIT = "collective"


def load_trace(path: str | Path) -> CollectiveTrace:
    """The lever trace of a log (CSV or .mat; imported at 1 kHz, zero-phase, as ``arm
    process``) or of a bag's ``/inceptor/collective``.

    Raises:
        LogFormatError: A malformed CSV log. StudyError: no such file, or an empty bag.
    """
    p = Path(path)
    if not p.exists():
        raise StudyError(f"{p}: no such file or bag")
    if is_log_file(p):  # CSV or .mat
        return import_log(p)
    samples = [s for s, _ in read_collective(p).messages]
    if len(samples) < 2:
        raise StudyError(f"{p}: fewer than 2 samples on /inceptor/collective")
    trace = samples_to_trace(samples, {"source_path": str(p)})
    return trace


def describe_source(path: str | Path, trace: CollectiveTrace) -> str:
    """One provenance line for the CSV comments."""
    src = trace.source
    return (f"log {path} ({src.get('source_sha256', 'bag')[:12]}), {len(trace)} samples "
            f"{trace.t[0]:g} .. {trace.t[-1]:g} s; {src.get('filter', '')}; IK from "
            "arm_ik.stage.NOMINAL_GUESS; static optimisation with gravity only")


def frozen_rows(t: ArrayLike, first: float = FROZEN_FIRST_S, period: float = FROZEN_PERIOD_S
                ) -> NDArray[np.int64]:
    """Rows of a uniform time grid ``t`` [s] (n,) nearest to ``first + i * period`` [s] for
    every such instant within [t_0, t_end]; each must lie within half a step of its row.

    Raises:
        ImpedanceInputError: ``t`` not increasing, no instant in it, or an instant off the grid.
    """
    times = np.asarray(t, dtype=float)
    if times.ndim != 1 or times.size < 2 or np.any(np.diff(times) <= 0.0):
        raise ImpedanceInputError("the sample times must be an increasing (n,) array, n >= 2")
    if not (period > 0.0 and math.isfinite(first)):
        raise ImpedanceInputError(f"bad frozen-instant schedule: first {first}, period {period}")
    step = float(np.median(np.diff(times)))
    start = math.ceil((times[0] - first) / period - 1e-9)  # the first instant at or after t_0
    instants = first + period * np.arange(max(start, 0), math.floor(
        (times[-1] - first) / period + 1e-9) + 1)
    if instants.size == 0:
        raise ImpedanceInputError(f"no frozen instant ({first:g} s + k x {period:g} s) within "
                                  f"the log's {times[0]:g} .. {times[-1]:g} s")
    return np.array([row_at(times, s, step) for s in instants], dtype=np.int64)


def row_at(t: ArrayLike, time: float, step: float | None = None) -> int:
    """The row of the uniform grid ``t`` [s] nearest to ``time`` [s], which must lie within
    [t_0, t_end] and within half a step of it.

    Raises:
        ImpedanceInputError: ``time`` outside the log, or not on its grid.
    """
    times = np.asarray(t, dtype=float)
    if not (math.isfinite(time) and times[0] <= time <= times[-1]):
        raise ImpedanceInputError(f"t = {time:g} s is outside the log ({times[0]:g} .. "
                                  f"{times[-1]:g} s)")
    h = float(np.median(np.diff(times))) if step is None else step
    row = int(np.argmin(np.abs(times - time)))
    if abs(times[row] - time) > 0.5 * h * (1.0 + 1e-9):
        raise ImpedanceInputError(f"t = {time:g} s falls in a gap of the log (nearest sample "
                                  f"{times[row]:g} s)")
    return row


@dataclass(frozen=True)
class Tracked:
    """One pilot tracked on a trace: the seated cockpit, the placed arm, the IK trajectory."""

    cockpit: LeverCockpit
    ik: LeverIK
    t: NDArray[np.float64]
    angle: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]

    @property
    def model(self) -> ArmModel:
        return self.ik.model


def track(model: ArmModel, base: LeverCockpit, trace: CollectiveTrace, last_row: int | None = None
          ) -> Tracked:
    """The IK of ``model`` in ``base`` seated for it, from the first sample to ``last_row``
    (default: the whole trace), started as the IK stage starts."""
    cockpit = base.seated(model)
    ik = LeverIK(model, cockpit)
    n = len(trace) if last_row is None else last_row + 1
    ik.reset(ik.initial_posture(float(trace.angle[0]), NOMINAL_GUESS))
    traj = ik.track(trace.t[:n], trace.angle[:n], trace.rate[:n], trace.acceleration[:n])
    return Tracked(cockpit, ik, traj.t, np.asarray(trace.angle[:n]), traj.q, traj.qd, traj.qdd)


def lever_twists(cockpit: LeverCockpit, angles: NDArray[np.float64]) -> NDArray[np.float64]:
    """g (n, 6) [m/rad; rad/rad]: the grip twist per unit lever rate at each angle [rad]."""
    return np.array([cockpit.grip_twist(float(a), 1.0) for a in np.atleast_1d(angles)])


def grip_error(tracked: Tracked, rows: NDArray[np.int64]) -> float:
    """Largest distance [m] between the model's grip and the lever's grip at ``rows``: an
    independent check that the hand holds the grip (forward kinematics, not the IK residual)."""
    grip = tracked.model.hand_pose(tracked.q[rows])[0]
    target = np.array([tracked.cockpit.grip_pose(float(a)).position
                       for a in tracked.angle[rows]])
    return float(np.linalg.norm(grip - target, axis=1).max())

