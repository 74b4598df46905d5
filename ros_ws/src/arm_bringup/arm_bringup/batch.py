"""The batch path: log or bag in, every pipeline stage run without a ROS graph, a bag of the
same layout out (``arm import-log``, ``arm process``).

The stages are the objects the nodes run (:data:`arm_bringup.stages.PIPELINE`), fed the same
serialized ``/inceptor/collective`` messages in the same order, with each stage's outputs
routed to the stages that consume them; a batch bag therefore holds the bytes a live run
records. Batch bags carry sample time as both log and publish time (a live recording has the
receive time as log time).

Output is written to ``<dir>.partial/<name>/`` and moved to ``<dir>`` only when the run
completed: a failed run leaves its partial bag (everything computed before the failure, with
the ERROR diagnostics) under a path that does not look like a finished run.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from arm_pipeline import qos as pipeline_qos
from arm_pipeline.stage import SampleStage
from arm_pipeline.topics import AIRFRAME_ACCELERATION, DIAGNOSTICS
from arm_rostools.bags import BagWriter

from .errors import ArmBringupError
from .inputs import CollectiveInput, read_collective, recorded_topics, with_airframe
from .stages import PIPELINE, Pipeline, run_metadata
from .stages import settings as run_settings


class ProcessingError(ArmBringupError):
    """A pipeline stage could not process a sample; the partial output is kept aside."""


class _StagedOutput:
    """A bag directory written under ``<dir>.partial/`` and moved into place on success."""

    def __init__(self, out_dir: str | os.PathLike) -> None:
        self.final = Path(out_dir)
        if self.final.exists():
            raise ArmBringupError(f"{self.final}: output already exists "
                                  "(choose another name or remove it)")
        self.staging = self.final.with_name(self.final.name + ".partial")
        if self.staging.exists():
            shutil.rmtree(self.staging)
        self.path = self.staging / self.final.name

    def commit(self) -> Path:
        os.replace(self.path, self.final)
        self.staging.rmdir()
        return self.final


def import_to_bag(csv_path: str | os.PathLike, out_dir: str | os.PathLike,
                  rate_hz: float = 1000.0, pipeline: Pipeline = PIPELINE,
                  columns: Mapping[str, str] | None = None) -> tuple[Path, int]:
    """``arm import-log``: a bag holding the pipeline input topic of a log (``.csv``/``.mat``;
    ``columns``: its column mapping, :func:`arm_bringup.inputs.read_collective`)."""
    src = read_collective(csv_path, rate_hz, columns)
    out = _StagedOutput(out_dir)
    topic = pipeline.input_topic
    with BagWriter(out.path, custom_metadata=src.metadata) as writer:
        writer.add_topic(topic, pipeline.type_name(topic), pipeline_qos.offered_profiles())
        if src.airframe is not None:
            writer.add_topic(AIRFRAME_ACCELERATION, pipeline.type_name(AIRFRAME_ACCELERATION),
                             pipeline_qos.offered_profiles())
        for k, (sample, data) in enumerate(src.messages):
            writer.write(topic, data, sample.stamp_ns, sample.stamp_ns)
            if src.airframe is not None:
                writer.write(AIRFRAME_ACCELERATION, src.airframe[k], sample.stamp_ns,
                             sample.stamp_ns)
    return out.commit(), len(src.messages)


@dataclass
class ProcessSummary:
    """What ``arm process`` wrote: the bag, messages per topic, and the stage objects."""

    output: Path
    counts: dict[str, int]
    stages: list[SampleStage]

    def stage(self, name: str) -> SampleStage:
        return next(s for s in self.stages if s.name == name)


#: Input samples handed ahead to the stages that read the input (:meth:`SampleStage.prepare`).
PREPARE_CHUNK = 1000


class BatchPipeline:
    """Every stage of a pipeline description, fed one input sample at a time (the live
    graph's order): each stage receives the messages of its input topic that the input or an
    earlier stage produced for that sample."""

    def __init__(self, settings: Mapping[str, Any] | None = None,
                 pipeline: Pipeline = PIPELINE) -> None:
        self.pipeline = pipeline
        self.stages = pipeline.build(run_settings() if settings is None else settings)

    def run(self, src: CollectiveInput) -> Iterator[tuple[str, int, bytes]]:
        """(topic, stamp ns, serialized message) of the input and of every stage output.

        Raises ProcessingError (after yielding the stage's ERROR diagnostics) on a sample a
        stage cannot process."""
        head = [s for s in self.stages if self.pipeline.input_topic in s.input_topics()]
        for k, (sample, data) in enumerate(src.messages):
            if k % PREPARE_CHUNK == 0:  # the input is known ahead: let its stages batch it
                chunk = [d for _, d in src.messages[k:k + PREPARE_CHUNK]]
                for stage in head:
                    stage.prepare(self.pipeline.input_topic, chunk)
            stamp = sample.stamp_ns
            messages = [(self.pipeline.input_topic, data)]
            if src.airframe is not None:  # the sample's airframe motion, after its lever
                messages.append((AIRFRAME_ACCELERATION, src.airframe[k]))
            for topic, payload in messages:
                yield topic, stamp, payload
            for stage in self.stages:
                inputs = stage.input_topics()
                for topic, payload in [m for m in messages if m[0] in inputs]:
                    try:
                        outputs = stage.offer(topic, payload)
                    except stage.sample_errors() as exc:
                        yield DIAGNOSTICS, stamp, stage.error_report(exc)
                        raise ProcessingError(f"{src.path}: {stage.name}: sample at "
                                              f"{stamp * 1e-9:.6f} s: {exc}") from None
                    for out in outputs:
                        yield out[0], stamp, out[1]
                    messages += outputs


def process(input_path: str | os.PathLike, out_dir: str | os.PathLike,
            preset: str = "collective_pilot", cockpit: str = "collective",
            rate_hz: float = 1000.0, pipeline: Pipeline = PIPELINE,
            parameters: Mapping[str, Any] | None = None,
            columns: Mapping[str, str] | None = None) -> ProcessSummary:
    """``arm process``: run every stage on a log or bag, write a bag of all topics.

    ``parameters``: more run settings for the stages that have them (e.g. ``tlam_level``),
    recorded in the bag's custom metadata; ``columns``: a log's column mapping
    (:func:`arm_bringup.inputs.read_collective`)."""
    src = read_collective(input_path, rate_hz, columns)
    out = _StagedOutput(out_dir)
    extra = with_airframe(dict(parameters or {}), src)
    metadata = run_metadata(src.metadata, "batch (arm process)", input_path, preset, cockpit,
                            pipeline, extra)
    batch = BatchPipeline(run_settings(preset, cockpit, **extra), pipeline)
    # every topic of the bag, with the ones a short run never reached at 0
    counts: dict[str, int] = dict.fromkeys(recorded_topics(pipeline, src), 0)
    profiles = pipeline_qos.offered_profiles()
    with BagWriter(out.path, custom_metadata=metadata) as writer:
        for topic in recorded_topics(pipeline, src):
            writer.add_topic(topic, pipeline.type_name(topic), profiles)
        try:
            for topic, stamp, data in batch.run(src):
                writer.write(topic, data, stamp, stamp)
                counts[topic] += 1
        except ProcessingError as exc:
            raise ProcessingError(f"{exc} (partial output kept in {out.staging})") from None
    return ProcessSummary(out.commit(), counts, batch.stages)
