"""The pipeline: the ordered stages, the one description everything else is derived from.

Each :class:`StageEntry` names a stage class (an :class:`arm_pipeline.stage.SampleStage`:
its input topic, output topics, parameters and error types are class attributes) and how its
node is started. From :data:`PIPELINE` follow:

- the batch path (:mod:`arm_bringup.batch`): the stage objects fed in order, outputs routed to
  the stages that consume them;
- the live graph (:mod:`arm_bringup.live`): one node process per entry, the recorder's topic
  list, the per-sample completeness check of the recorded bag, progress and supervision;
- the CLI's error types (:meth:`Pipeline.error_types`).

Adding a stage is its package plus one entry here (``docs/architecture.md``, "Adding a stage").
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from arm_pipeline import topics
from arm_pipeline.errors import PipelineError
from arm_pipeline.stage import SampleStage
from arm_rostools.objects import load_object

from .errors import ArmBringupError


class PipelineDescriptionError(ArmBringupError):
    """The stage description is inconsistent (a stage whose input nobody produces, ...)."""


@dataclass(frozen=True)
class StageEntry:
    """One stage of the pipeline.

    Attributes:
        stage: ``"package.module:StageClass"`` of the stage.
        node: How its node process starts, as :class:`arm_rostools.launch.NodeSpec` fields
            (``{"module": "arm_ik.node"}``; default: the generic ``arm_pipeline.node`` runner
            with the stage path).
        parameters: Fixed parameter values of this entry (run settings override them).
    """

    stage: str
    node: Mapping[str, Any] = field(default_factory=dict)
    parameters: Mapping[str, Any] = field(default_factory=dict)

    @property
    def stage_type(self) -> type[SampleStage]:
        return load_object(self.stage)

    @property
    def name(self) -> str:
        return self.stage_type.name

    def node_launch(self) -> dict[str, Any]:
        """NodeSpec keyword arguments that start this stage's node."""
        if self.node:
            return dict(self.node)
        return {"module": "arm_pipeline.node", "args": [self.stage]}

    def parameters_for(self, settings: Mapping[str, Any]) -> dict[str, Any]:
        """This stage's parameters: its fixed ones, then the run settings its ``Config`` has
        (a setting a stage does not know is not passed to it)."""
        known = {f.name for f in dataclasses.fields(self.stage_type.Config)}
        out = dict(self.parameters)
        out.update({k: v for k, v in settings.items() if k in known})
        return out

    def build(self, settings: Mapping[str, Any]) -> SampleStage:
        """The stage object of the batch path, with the parameters its node would get."""
        return self.stage_type.from_parameters(**self.parameters_for(settings))


@dataclass(frozen=True)
class Pipeline:
    """The ordered stages after the input topic (``/inceptor/collective``)."""

    entries: tuple[StageEntry, ...]
    input_topic: str = topics.COLLECTIVE

    def __post_init__(self) -> None:
        produced = {self.input_topic}
        for entry in self.entries:
            st = entry.stage_type
            # an optional input comes with the input (a log's airframe motion), if at all
            for topic in (st.input_topic, *st.paired_inputs):
                if topic not in produced:
                    raise PipelineDescriptionError(
                        f"stage '{st.name}' reads {topic}, which no earlier stage produces")
            produced.update(st.output_topics)
        names = [e.name for e in self.entries]
        if len(set(names)) != len(names):
            raise PipelineDescriptionError(f"stage names are not unique: {names}")

    def extended(self, *entries: StageEntry) -> Pipeline:
        """This pipeline with ``entries`` appended."""
        return Pipeline(self.entries + tuple(entries), self.input_topic)

    @property
    def stage_names(self) -> list[str]:
        return [e.name for e in self.entries]

    def optional_inputs(self) -> list[str]:
        """The inputs some logs have and others not (the airframe's acceleration), which
        stages read when present: a run's input besides :attr:`input_topic`."""
        out: list[str] = []
        for entry in self.entries:
            out += [t for t in entry.stage_type.optional_inputs if t not in out]
        return out

    def topics(self) -> list[str]:
        """Every topic of a run in order of appearance: what the recorder records (an
        optional input only when the input has it)."""
        out = [self.input_topic, *self.optional_inputs()]
        for entry in self.entries:
            out += [t for t in (*entry.stage_type.output_topics, topics.DIAGNOSTICS)
                    if t not in out]
        return out

    def contract(self, topic: str) -> topics.TopicContract:
        """The contract of a topic of this pipeline (shared, or declared by its stage)."""
        for entry in self.entries:
            st = entry.stage_type
            if topic in (*st.input_topics(), *st.output_topics):
                return st.contract_of(topic)
        return topics.contract(topic)

    def per_sample_topics(self) -> list[str]:
        """Topics with one message per input sample: a run that lost one has failed."""
        return [t for t in self.topics() if self.contract(t).per_sample]

    def type_name(self, topic: str) -> str:
        return self.contract(topic).type_name

    def build(self, settings: Mapping[str, Any]) -> list[SampleStage]:
        return [entry.build(settings) for entry in self.entries]

    def error_types(self) -> tuple[type[BaseException], ...]:
        """Exception types a stage raises for bad input or an unsolvable sample."""
        types: list[type[BaseException]] = [PipelineError]
        for entry in self.entries:
            types += [t for t in entry.stage_type.errors if t not in types]
        return tuple(types)


PIPELINE = Pipeline((
    # the IK's markers are off: the dynamics stage publishes them coloured by activation
    StageEntry("arm_ik.stage:IKStage", node={"module": "arm_ik.node"},
               parameters={"markers": False}),
    StageEntry("arm_dynamics.stage:DynamicsStage", node={"module": "arm_dynamics.node"}),
    StageEntry("arm_impedance.stage:ImpedanceStage", node={"module": "arm_impedance.node"}),
))


def input_errors(pipeline: Pipeline = PIPELINE) -> tuple[type[BaseException], ...]:
    """The exception types that mean bad input (model data, logs, bags, graphs, a sample a
    stage cannot process): reported as one line, never as a traceback."""
    from arm_coupling.errors import CouplingError
    from arm_model.errors import ArmModelError
    from arm_rostools.errors import RosToolsError

    return (ArmModelError, ArmBringupError, RosToolsError, CouplingError,
            *pipeline.error_types())


def settings(preset: str = "collective_pilot", cockpit: str = "collective",
             **extra: Any) -> dict[str, Any]:
    """The run settings the CLI passes to every stage that has them: the preset, the cockpit,
    the cockpit's seat (the arm's side and the trunk's recline, which the stages after the IK
    need to place the arm as the IK does) and its lever as seated for this pilot (pivot and
    axis: the impedance stage's lever twist; the lever's own inertia, friction and spring)."""
    from arm_ik.cockpit import load_cockpit
    from arm_model import ArmModel
    from arm_model.rotations import recline_of

    seat = load_cockpit(cockpit)
    pitch = round(recline_of(seat.trunk_rotation), 12)  # 10.0, not 9.999999999999998
    lever = seat.seated(ArmModel.preset(preset, seat.side))
    # the hand's angular velocity per unit lever rate (arm_ik.cockpit: omega = -rate e_y)
    axis = lever.grip_twist(lever.reference_angle, 1.0)[3:]
    return {"preset": preset, "cockpit": cockpit, "side": seat.side,
            "trunk_pitch_deg": pitch,
            "lever_pivot_m": tuple(float(v) for v in lever.pivot - lever.shoulder),
            "lever_axis": tuple(float(v) + 0.0 for v in axis),
            "lever_inertia": lever.lever_inertia, "lever_damping": lever.lever_damping,
            "lever_stiffness": lever.lever_stiffness, **extra}


def run_metadata(input_metadata: Mapping[str, str], how: str, input_path: str | Path,
                 preset: str, cockpit: str, pipeline: Pipeline = PIPELINE,
                 parameters: Mapping[str, Any] | None = None) -> dict[str, str]:
    """The custom metadata of a run's bag, the same for ``arm process`` and ``arm run`` (a
    report or a script reads preset, cockpit and parameters from either): the input's own
    (provenance, import), then ``pipeline`` (``how``: batch or live), preset, cockpit, the
    stages, the input's path and every extra run setting as text."""
    return {**input_metadata, "pipeline": how, "preset": preset, "cockpit": cockpit,
            "stages": ",".join(pipeline.stage_names), "input": str(input_path),
            **{k: str(v) for k, v in dict(parameters or {}).items()}}


__all__ = ["PIPELINE", "Pipeline", "PipelineDescriptionError", "StageEntry", "input_errors",
           "run_metadata", "settings"]
