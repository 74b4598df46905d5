"""The IK stage: one input sample of the lever in, the arm's messages out (no rclpy).

The live node (:mod:`arm_ik.node`) and the batch path (``arm process``) both feed every
``/inceptor/collective`` sample, in order, to :meth:`IKStage.process`; the numbers they
publish are therefore the same to the last bit.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from arm_model import ArmModel

from . import messages
from .cockpit import load_cockpit
from .errors import IKError
from .solver import IKWeights
from .tracker import LeverIK

#: Nominal guess of the arm at the grip: upper arm alongside the trunk, elbow bent, forearm
#: half pronated; the first sample's posture is the energy minimum found from it.
NOMINAL_GUESS = np.radians([-30.0, 88.0, -20.0, -30.0, 50.0, 20.0, 0.0])
TOPIC_JOINT_STATES = "/arm/joint_states"
TOPIC_KINEMATICS = "/arm/joint_kinematics"
TOPIC_MARKERS = "/arm/muscles/markers"
TOPIC_DIAGNOSTICS = "/diagnostics"
DIAGNOSTIC_NAME = "arm_ik: redundant inverse kinematics"


@dataclass
class StageStats:
    """Counters and worst residuals since the start (and since the last report)."""

    received: int = 0
    solved: int = 0
    drops: int = 0
    worst: dict[str, float] = field(default_factory=lambda: {
        "position_residual": 0.0, "velocity_residual": 0.0, "acceleration_residual": 0.0})
    max_iterations: int = 0


class IKStage:
    """Turns lever samples into joint kinematics, markers and diagnostics.

    Args:
        preset: Arm preset (its side comes from the cockpit).
        cockpit: Cockpit name or YAML path.
        weights: IK weights.
        marker_period: Sample-time period of the marker output [s] (0: every sample).
        diagnostics_period: Sample-time period of the diagnostics [s].
        side: The arm expected to hold the cockpit's grip ("" = the cockpit's side); a
            mismatch is an error, not a silently mirrored pilot.
        sample_rate: Input sample rate [Hz] the drop count compares stamps against (0: the
            period between the first two samples).
    """

    def __init__(self, preset: str = "collective_pilot", cockpit: str = "collective",
                 weights: IKWeights = IKWeights(), marker_period: float = 1.0 / 30.0,
                 diagnostics_period: float = 1.0, side: str = "",
                 sample_rate: float = 0.0) -> None:
        self.cockpit = load_cockpit(cockpit)
        if side and side != self.cockpit.side:
            raise IKError(f"cockpit {self.cockpit.name!r} is held with the {self.cockpit.side} "
                          f"hand, not the {side} one")
        self.ik = LeverIK(ArmModel.preset(preset, self.cockpit.side), self.cockpit, weights)
        self.model = self.ik.model
        self.names = self.model.joint_names
        self.hardware_id = f"{preset}/{self.cockpit.side}/{self.cockpit.name}"
        self.marker_period_ns = int(round(marker_period * 1e9))
        self.diagnostics_period_ns = int(round(diagnostics_period * 1e9))
        self.stats = StageStats()
        self._started = False
        self._last_stamp: int | None = None
        self._period_ns: int | None = int(round(1e9 / sample_rate)) if sample_rate > 0 else None
        self._next_marker: int | None = None
        self._next_diag: int | None = None

    @property
    def last_stamp_ns(self) -> int | None:
        """Stamp of the last sample received."""
        return self._last_stamp

    def _count_drops(self, stamp_ns: int) -> None:
        if self._last_stamp is not None:
            gap = stamp_ns - self._last_stamp
            if gap <= 0:
                raise IKError(f"sample time not increasing at {stamp_ns * 1e-9:.6f} s")
            if self._period_ns is None:
                self._period_ns = gap
            elif gap > 1.5 * self._period_ns:
                self.stats.drops += int(round(gap / self._period_ns)) - 1
        self._last_stamp = stamp_ns

    def process(self, stamp_ns: int, angle: float, rate: float, acceleration: float
                ) -> list[tuple[str, object]]:
        """Solve one sample; returns (topic, message) pairs to publish, in order.

        Raises:
            IKError: the sample cannot be solved (unreachable grip, lever jump, Newton failure,
                time not increasing). Nothing of that sample is returned; :meth:`error_report`
                gives the diagnostics to publish.
        """
        self.stats.received += 1
        self._count_drops(stamp_ns)
        t = stamp_ns * 1e-9
        if not self._started:
            q0 = self.ik.initial_posture(angle, NOMINAL_GUESS)
            self.ik.reset(q0)
            self._started = True
        s = self.ik.step(t, angle, rate, acceleration)
        values = (s.q, s.qd, s.qdd)
        if not all(np.all(np.isfinite(v)) for v in values):
            raise IKError(f"non-finite joint kinematics at {t:.6f} s")
        self.stats.solved += 1
        for key in self.stats.worst:
            self.stats.worst[key] = max(self.stats.worst[key],
                                        float(np.max(np.abs(getattr(s, key)))))
        self.stats.max_iterations = max(self.stats.max_iterations, s.iterations)
        out: list[tuple[str, object]] = [
            (TOPIC_JOINT_STATES, messages.joint_state(stamp_ns, self.names, s.q, s.qd)),
            (TOPIC_KINEMATICS, messages.joint_kinematics(stamp_ns, self.names, s.q, s.qd, s.qdd)),
        ]
        if self._next_marker is None or stamp_ns >= self._next_marker:
            out.append((TOPIC_MARKERS, self.markers(stamp_ns, s.q)))
            self._next_marker = stamp_ns + self.marker_period_ns
        if self._next_diag is None or stamp_ns >= self._next_diag:
            out.append((TOPIC_DIAGNOSTICS, self.report(stamp_ns)))
            self._next_diag = stamp_ns + self.diagnostics_period_ns
        return out

    def markers(self, stamp_ns: int, q: np.ndarray):
        origins, rotations = self.model.body_poses(q)
        grip, _ = self.model.hand_pose(q)
        p = self.model.params
        wrist = origins[3] + rotations[3] @ np.array([p.forearm_length, -p.axis_offset, 0.0])
        chain = np.array([origins[1], origins[2], wrist, grip])
        ratio = self.model.muscle_lengths(q) / self.model.optimal_lengths
        return messages.arm_markers(stamp_ns, chain[:3], chain, self.model.muscle_points(q), ratio)

    def _values(self) -> dict[str, object]:
        st = self.stats
        return {"samples_received": st.received, "samples_solved": st.solved,
                "samples_dropped": st.drops, "max_newton_iterations": st.max_iterations,
                **{f"max_{k}": v for k, v in st.worst.items()}}

    def report(self, stamp_ns: int):
        level, message = ("OK", "tracking the grip")
        if self.stats.drops:
            level, message = "WARN", f"{self.stats.drops} input samples missing"
        return messages.diagnostics(stamp_ns, DIAGNOSTIC_NAME, self.hardware_id, level, message,
                                    self._values())

    def error_report(self, stamp_ns: int, error: Exception):
        return messages.diagnostics(stamp_ns, DIAGNOSTIC_NAME, self.hardware_id, "ERROR",
                                    str(error), self._values())
