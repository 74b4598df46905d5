"""The batch path: log or bag in, every existing pipeline stage run without a ROS graph, a bag
of the same layout out (``arm import-log``, ``arm process``).

The stages are the same cores the nodes call (:class:`arm_ik.stage.IKStage`), fed the same
``/inceptor/collective`` samples in the same order, so a batch bag holds the numbers a live
run records. Batch bags carry sample time as both log and publish time (a live recording has
the receive time as log time).

Output is written to ``<dir>.partial/<name>/`` and moved to ``<dir>`` only when the run
completed: a failed run leaves its partial bag (everything computed before the failure, with
the ERROR diagnostics) under a path that does not look like a finished run.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from arm_rostools.cdr import serialize
from arm_rostools.bags import BagReader, BagWriter, dump_profiles, make_profile
from arm_pipeline.codecs.collective import MSG_TYPE, TOPIC

from .errors import ArmBringupError
from .inputs import CollectiveInput, read_collective, trace_messages

#: Queue depth of every pipeline topic (reliable, KEEP_LAST), also recorded as offered QoS.
PIPELINE_DEPTH = 100000
PIPELINE_QOS = dump_profiles([make_profile(depth=PIPELINE_DEPTH, reliability="reliable")])
OUTPUT_TYPES = {
    "/arm/joint_states": "sensor_msgs/msg/JointState",
    "/arm/joint_kinematics": "trajectory_msgs/msg/JointTrajectory",
    "/arm/muscles/markers": "visualization_msgs/msg/MarkerArray",
    "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}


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
                  rate_hz: float = 1000.0) -> tuple[Path, int]:
    """``arm import-log``: a bag holding ``/inceptor/collective`` of a CSV log."""
    src = read_collective(csv_path, rate_hz)
    out = _StagedOutput(out_dir)
    with BagWriter(out.path, custom_metadata=src.metadata) as writer:
        writer.add_topic(TOPIC, MSG_TYPE, PIPELINE_QOS)
        for sample, data in src.messages:
            writer.write(TOPIC, data, sample.stamp_ns, sample.stamp_ns)
    return out.commit(), len(src.messages)


@dataclass
class ProcessSummary:
    output: Path
    counts: dict[str, int]
    stage_stats: object


class BatchPipeline:
    """Every existing stage, fed one input sample at a time (the live graph's order)."""

    def __init__(self, preset: str = "collective_pilot", cockpit: str = "collective") -> None:
        from arm_ik.stage import IKStage

        self.ik = IKStage(preset, cockpit)

    def run(self, src: CollectiveInput) -> Iterator[tuple[str, int, bytes]]:
        """(topic, stamp ns, serialized message) of the input and of every stage output.

        Raises ProcessingError (after yielding the stage's ERROR diagnostics) on an
        unsolvable sample."""
        from arm_ik.errors import IKError
        from arm_ik.stage import TOPIC_DIAGNOSTICS

        for sample, data in src.messages:
            stamp = sample.stamp_ns
            yield TOPIC, stamp, data
            try:
                outputs = self.ik.process(stamp, sample.angle, sample.rate, sample.acceleration)
            except IKError as exc:
                yield TOPIC_DIAGNOSTICS, stamp, serialize(self.ik.error_report(stamp, exc))
                raise ProcessingError(f"{src.path}: sample at {stamp * 1e-9:.6f} s: {exc}") from None
            for topic, msg in outputs:
                yield topic, stamp, serialize(msg)


def process(input_path: str | os.PathLike, out_dir: str | os.PathLike,
            preset: str = "collective_pilot", cockpit: str = "collective",
            rate_hz: float = 1000.0) -> ProcessSummary:
    """``arm process``: run every existing stage on a log or bag, write a bag of all topics."""
    src = read_collective(input_path, rate_hz)
    out = _StagedOutput(out_dir)
    metadata = dict(src.metadata)
    metadata.update({"pipeline": "batch (arm process)", "preset": preset, "cockpit": cockpit,
                     "input": str(input_path)})
    pipeline = BatchPipeline(preset, cockpit)
    counts: dict[str, int] = {}
    with BagWriter(out.path, custom_metadata=metadata) as writer:
        writer.add_topic(TOPIC, MSG_TYPE, PIPELINE_QOS)
        for topic, type_name in OUTPUT_TYPES.items():
            writer.add_topic(topic, type_name, PIPELINE_QOS)
        try:
            for topic, stamp, data in pipeline.run(src):
                writer.write(topic, data, stamp, stamp)
                counts[topic] = counts.get(topic, 0) + 1
        except ProcessingError as exc:
            raise ProcessingError(f"{exc} (partial output kept in {out.staging})") from None
    return ProcessSummary(out.commit(), counts, pipeline.ik.stats)
