"""The IK stage: one ``/inceptor/collective`` sample in, the arm's joint motion out (no rclpy).

Outputs per sample: ``/arm/joint_states`` (q, q̇) and ``/arm/joint_kinematics`` (q, q̇, q̈);
decimated: ``/arm/muscles/markers`` (``marker_rate`` Hz of sample time) and ``/diagnostics``
(residuals, Newton iterations, counters). The node (:mod:`arm_ik.node`) and the batch path
run this same object on the same bytes (:class:`arm_pipeline.stage.SampleStage`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from arm_model import ArmModel
from arm_model.errors import ArmModelError
from arm_pipeline import topics
from arm_pipeline.codecs import collective, wire
from arm_pipeline.codecs.kinematics import JointKinematics, encode, encode_joint_state
from arm_pipeline.decimation import Decimator
from arm_pipeline.errors import MessageContractError
from arm_pipeline.markers import encode_arm_markers
from arm_pipeline.stage import SampleStage, StageConfig

from .cockpit import load_cockpit
from .errors import IKError
from .solver import IKWeights
from .tracker import IKSample, LeverIK

#: Nominal guess of the arm at the grip: upper arm alongside the trunk, elbow bent, forearm
#: half pronated; the first sample's posture is the energy minimum found from it.
NOMINAL_GUESS = np.radians([-30.0, 88.0, -20.0, -30.0, 50.0, 20.0, 0.0])
DIAGNOSTIC_NAME = "arm_ik: redundant inverse kinematics"
_DEFAULT_WEIGHTS = IKWeights()


@dataclass(frozen=True)
class IKConfig(StageConfig):
    """Parameters of the IK stage (also the IK node's ROS parameters).

    Attributes:
        preset: Arm preset (its side comes from the cockpit).
        side: The arm expected to hold the cockpit's grip ("" = the cockpit's side); a
            mismatch is an error, not a silently mirrored pilot.
        cockpit: Cockpit name or YAML path.
        w_q, w_qd, w_qdd: IK weights (thesis eqs. 3.14, 3.22, 3.27).
        markers: Publish ``/arm/muscles/markers`` coloured by l/L0 (the pipeline turns this
            off: there the dynamics stage publishes them coloured by activation).
        marker_rate: Marker output rate [Hz of sample time] (0: every sample).
    """

    preset: str = "collective_pilot"
    side: str = ""
    cockpit: str = "collective"
    w_q: float = _DEFAULT_WEIGHTS.w_q
    w_qd: float = _DEFAULT_WEIGHTS.w_qd
    w_qdd: float = _DEFAULT_WEIGHTS.w_qdd
    markers: bool = True
    marker_rate: float = 30.0


class _Ahead(NamedTuple):
    """A sample :meth:`IKStage.prepare` solved: its bytes, their decoding, the solution."""

    payload: bytes
    sample: collective.CollectiveSample
    solution: IKSample


class IKStage(SampleStage):
    """Lever samples -> joint kinematics, markers and diagnostics (see the module docstring)."""

    name = "arm_ik"
    diagnostic_name = DIAGNOSTIC_NAME
    input_topic = topics.COLLECTIVE
    output_topics = (topics.JOINT_STATES, topics.JOINT_KINEMATICS, topics.MARKERS)
    Config = IKConfig
    errors = (IKError, ArmModelError)

    def __init__(self, config: IKConfig = IKConfig()) -> None:
        super().__init__(config)
        cockpit = load_cockpit(config.cockpit)
        if config.side and config.side != cockpit.side:
            raise IKError(f"cockpit {cockpit.name!r} is held with the {cockpit.side} "
                          f"hand, not the {config.side} one")
        weights = IKWeights(w_q=config.w_q, w_qd=config.w_qd, w_qdd=config.w_qdd)
        model = ArmModel.preset(config.preset, cockpit.side)
        # the seat adjusted for this pilot (the cockpit's rule; the reference pilot's is as built)
        self.cockpit = cockpit.seated(model)
        self.ik = LeverIK(model, self.cockpit, weights)
        # compiled code loaded before the node subscribes, not inside the first sample
        self.ik.load_kernels(NOMINAL_GUESS)
        self.model = self.ik.model
        self.names = tuple(self.model.joint_names)
        self.hardware_id = f"{config.preset}/{self.cockpit.side}/{self.cockpit.name}"
        self._markers = Decimator.at_rate(config.marker_rate)
        self._started = False
        #: Samples solved ahead by :meth:`prepare` (stamp -> sample), and the first error.
        self._prepared: dict[int, _Ahead] = {}
        self._prepared_error: tuple[int, Exception] | None = None
        self.worst = {"position_residual": 0.0, "velocity_residual": 0.0,
                      "acceleration_residual": 0.0}
        self.max_iterations = 0

    def decode(self, data: bytes) -> tuple[int, collective.CollectiveSample]:
        """The lever sample of ``data``; the bytes :meth:`prepare` decoded already are not
        decoded a second time (the batch path offers the very payloads it prepared)."""
        ahead = self._prepared.get(wire.header_stamp(data))
        if ahead is not None and ahead.payload == data:
            return ahead.sample.stamp_ns, ahead.sample
        sample = collective.decode(data)
        return sample.stamp_ns, sample

    def _start(self, angle: float) -> None:
        """At the first sample: the tracker starts at rest in the posture of lever angle
        ``angle`` [rad] (raises the IK's error if there is none)."""
        if not self._started:
            self.ik.reset(self.ik.initial_posture(angle, NOMINAL_GUESS))
            self._started = True

    def prepare(self, topic: str, payloads: list[bytes]) -> None:
        """Solve the next samples in one compiled call (the batch path knows them in advance):
        :meth:`compute` then takes each one's solution instead of stepping the tracker, with
        the same numbers (the same kernel, the same state carried from sample to sample). A
        sample the tracker cannot solve keeps its error for :meth:`compute` to raise; nothing
        after it is solved. Samples that do not decode are left to :meth:`process`."""
        if not payloads or self._prepared or self._prepared_error is not None:
            return
        try:
            samples = [collective.decode(d) for d in payloads]
        except MessageContractError:
            return
        try:
            self._start(samples[0].angle)
        except self.sample_errors():
            return  # the first sample's compute raises it, as a sample's error
        columns = np.array([(s.stamp_ns * 1e-9, s.angle, s.rate, s.acceleration)
                            for s in samples]).T
        traj, error = self.ik.track_until_error(*columns)
        for k in range(len(traj.t)):
            r = traj.residuals[k]
            self._prepared[samples[k].stamp_ns] = _Ahead(payloads[k], samples[k], IKSample(
                float(traj.t[k]), traj.q[k], traj.qd[k], traj.qdd[k], r[0], r[1], r[2],
                int(traj.iterations[k])))
        if error is not None:
            self._prepared_error = (samples[len(traj.t)].stamp_ns, error)

    def compute(self, stamp_ns: int, sample: collective.CollectiveSample) -> list:
        t = stamp_ns * 1e-9
        ahead = self._prepared.pop(stamp_ns, None)
        if ahead is not None:
            s = ahead.solution
        else:
            if self._prepared_error is not None and self._prepared_error[0] == stamp_ns:
                error, self._prepared_error = self._prepared_error[1], None
                raise error
            self._start(sample.angle)
            s = self.ik.step(t, sample.angle, sample.rate, sample.acceleration)
        for key in self.worst:
            self.worst[key] = max(self.worst[key], float(np.abs(getattr(s, key)).max()))
        self.max_iterations = max(self.max_iterations, s.iterations)
        out = [(topics.JOINT_STATES, encode_joint_state(stamp_ns, self.names, s.q, s.qd)),
               (topics.JOINT_KINEMATICS,
                encode(JointKinematics(stamp_ns, self.names, s.q, s.qd, s.qdd)))]
        if self.config.markers and self._markers.take(stamp_ns):
            out.append((topics.MARKERS, self.markers(stamp_ns, s.q)))
        return out

    def markers(self, stamp_ns: int, q: np.ndarray):
        """Bones, joints and muscle lines coloured by l/L0 at joint angles ``q`` [rad]."""
        joints, chain = self.model.skeleton(q)
        ratio = self.model.muscle_lengths(q) / self.model.optimal_lengths
        return encode_arm_markers(stamp_ns, joints, chain, self.model.muscle_points(q), ratio)

    def values(self) -> dict[str, object]:
        return {**super().values(), "max_newton_iterations": self.max_iterations,
                **{f"max_{k}": v for k, v in self.worst.items()}}

    def status(self) -> tuple[str, str]:
        level, message = super().status()
        return (level, "tracking the grip") if level == "OK" else (level, message)
