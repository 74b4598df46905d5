"""``arm run``: the live graph on a log or bag, every topic recorded, a summary printed.

Graph (separate processes, one exclusive ROS domain, localhost discovery), derived from the
pipeline description (:data:`arm_bringup.stages.PIPELINE`):

    player (the log or bag, /inceptor/collective) -> stage nodes, in order -> recorder

The player starts only when the recorder subscribes to every stage output and the run's
monitor hears every stage's diagnostics publisher, and it waits until the first stage and the
recorder subscribe to its topic before it plays: nothing is published before its readers
exist. Every pipeline topic is reliable with a queue deep enough for a whole trace
(:data:`arm_pipeline.qos.PIPELINE_DEPTH`), so a stage slower than the replay falls behind but
loses nothing; the run waits until the last stage has processed every input sample (its
progress diagnostics). Drops are not assumed away: the recorded bag is counted afterwards, and
a per-sample topic with fewer messages than the input (or a node that died) fails the run
(exit 1) and says which. How the run is followed and judged (one exit-code policy: a node
launched with ``on_exit="ignore"``, the Foxglove viewer, never fails it) is
:class:`~arm_bringup.supervisor.RunSupervisor`'s.
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import yaml

from arm_rostools.bags import BagReader
from arm_rostools.launch import Graph, GraphRun, NodeSpec
from arm_rostools.ros_env import DomainLease

from .compile import ensure_compiled
from .errors import ArmBringupError
from .inputs import read_collective, with_airframe
from .launch.pipeline import (
    RECORDER_NODE,
    input_readers,
    player_node,
    recorder_node,
    stage_nodes,
)
from .monitor import RunMonitor
from .progress import Progress
from .run_stats import RunStats, analyse, latency_lines
from .stages import PIPELINE, Pipeline, run_metadata
from .stages import settings as run_settings
from .supervisor import RunSupervisor, State, Timeouts, Verdict

#: Seconds between two polls of the run's supervisor.
POLL_S = 0.05


class RunError(ArmBringupError):
    """The live run did not complete: a node died, or samples were lost."""


@dataclass
class RunSummary:
    output: Path
    domain_id: int
    input_samples: int
    counts: dict[str, int]
    sample_duration_s: float
    wall_s: float
    streaming_s: float
    topics: list[str] = field(default_factory=list)
    per_sample: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    #: Latencies and key results read back from the bag (None when there is no bag).
    stats: RunStats | None = None
    #: What went wrong without failing the run (a node launched with on_exit "ignore" exited).
    warnings: list[str] = field(default_factory=list)

    @property
    def real_time_factor(self) -> float:
        """Sample time per wall time from the first to the last progress report of the last
        stage (start-up excluded)."""
        return self.sample_duration_s / self.streaming_s if self.streaming_s > 0 else float("nan")

    def text(self) -> str:
        lines = [f"run recorded to {self.output} (ROS_DOMAIN_ID {self.domain_id})",
                 f"  input: {self.input_samples} samples, {self.sample_duration_s:.3f} s of "
                 f"sample time; wall time {self.wall_s:.1f} s, of which {self.streaming_s:.1f} s "
                 f"from the first to the last progress report of the last stage (real-time "
                 f"factor {self.real_time_factor:.2f})",
                 f"  {'topic':<26} {'recorded':>9} {'expected':>9} {'dropped':>8}"]
        for topic in self.topics:
            n = self.counts.get(topic, 0)
            if topic in self.per_sample:
                lines.append(f"  {topic:<26} {n:>9} {self.input_samples:>9} "
                             f"{self.input_samples - n:>8}")
            else:
                lines.append(f"  {topic:<26} {n:>9} {'':>9} {'':>8}")
        if self.stats is not None:
            lines += self.stats.results.lines() + latency_lines(self.stats.latencies)
        lines += [f"  warning: {w}" for w in self.warnings]
        lines.append("  result: " + ("OK, no samples dropped" if not self.problems
                                     else "FAILED: " + "; ".join(self.problems)))
        return "\n".join(lines)


def build_graphs(input_path: Path, output: Path, rate: float, settings: Mapping[str, Any],
                 pipeline: Pipeline = PIPELINE, metadata: Path | None = None,
                 optional_inputs: Sequence[str] = ()) -> tuple[Graph, Graph]:
    """(pipeline graph: recorder and stage nodes, player graph), started in that order;
    ``metadata``: a YAML file of the bag's custom metadata (what ``arm process`` writes in
    its bags); ``optional_inputs``: the optional inputs the input has (the airframe's), which
    the player also plays."""
    recorder = recorder_node(output, pipeline, metadata_file=metadata)
    stages = stage_nodes(settings, pipeline)
    readers = input_readers(pipeline)
    # on each played topic, its stages and the recorder
    player = player_node(input_path, rate, subscribers=readers[pipeline.input_topic] + 1,
                         topic_subscribers={t: readers[t] + 1 for t in optional_inputs})
    return (Graph([recorder, *stages], name="arm run"),
            Graph([player], name="arm run player"))


def _pipeline_ready(monitor: RunMonitor, pipeline: Pipeline) -> Callable[[], bool]:
    """Whether the recorder subscribes to every stage output, every stage's diagnostics
    publisher is matched with the monitor and the stages reading the input subscribe to it."""
    # the played topics' types reach the recorder with the player, which waits for it
    played = (pipeline.input_topic, *pipeline.optional_inputs())
    outputs = [t for t in pipeline.topics() if t not in played]
    # the stages reading the input, by name: the player's subscriber count alone could be met
    # by a viewer (the Foxglove bridge) before them
    readers = [e.name for e in pipeline.entries
               if pipeline.input_topic in e.stage_type.input_topics()]

    def ready() -> bool:
        return (monitor.publishers_matched() >= len(pipeline.entries)
                and all(monitor.subscribed_by(t, RECORDER_NODE) for t in outputs)
                and all(monitor.subscribed_by(pipeline.input_topic, r) for r in readers))

    return ready


@dataclass
class _Started:
    """What a run started, for the caller to stop however the run ends."""

    runs: list[GraphRun] = field(default_factory=list)
    bar: Progress | None = None


def _show(bar: Progress | None, verdict: Verdict, period_s: float) -> None:
    """The progress bar: samples through the last stage, real-time factor, drops."""
    if bar is None:
        return
    streaming = verdict.streaming_s
    rtf = (verdict.processed * period_s / streaming
           if streaming is not None and streaming > 0.5 else None)
    bar.update(verdict.processed, (f"RTF {rtf:.2f}, " if rtf is not None else "")
               + f"{verdict.dropped} dropped")


def _follow(supervisor: RunSupervisor, player_graph: Graph, domain_id: int,
            started: _Started, bar_factory: Callable[[], Progress | None],
            period_s: float) -> Verdict:
    """Poll the supervisor until its verdict is final, acting on each state: start the
    player (and the progress bar) once the graph is up, stop the player when a required node
    died."""
    while True:
        verdict = supervisor.poll()
        _show(started.bar, verdict, period_s)
        if verdict.final:
            return verdict
        if verdict.state is State.READY:
            player_run = player_graph.start(domain_id)
            started.runs.append(player_run)
            supervisor.input_started(player_graph, player_run)
            started.bar = bar_factory()
        elif verdict.state is State.STOPPING and len(started.runs) > 1 \
                and started.runs[-1].result is None:
            # stop feeding the graph now, or the recorder keeps taking input until playback
            # ends before it can close the bag; the graph stops itself (the other stages
            # killed, the recorder closing its bag)
            started.runs[-1].kill()
        time.sleep(POLL_S)


def run(input_path: str | Path, output: str | Path | None = None, *, rate: float = 1.0,
        preset: str = "collective_pilot", cockpit: str = "collective",
        stall_timeout: float = 30.0, pipeline: Pipeline = PIPELINE,
        parameters: Mapping[str, Any] | None = None, extra_nodes: list[NodeSpec] = (),
        columns: Mapping[str, str] | None = None, foxglove_port: int | None = None,
        progress: bool = True, out=sys.stdout, domain_id: int | None = None) -> RunSummary:
    """Run the live graph; returns the summary (``problems`` empty when nothing was lost).

    ``parameters``: more run settings for the stages that have them (e.g. ``tlam_level``);
    ``extra_nodes``: more nodes started with the stages; ``columns``: the log's column
    mapping (the log is then imported to a bag in a temporary folder, removed when the run
    ends, which the player plays: the player reads only standard logs; the run's bag records
    the input played); ``foxglove_port``: also serve every topic live over the Foxglove
    WebSocket protocol on that port (localhost); ``progress``: show
    :class:`~arm_bringup.progress.Progress` on ``out``; ``domain_id``: run in exactly that ROS
    domain, whose lease must be free (:class:`arm_rostools.ros_env.DomainLease`); None: in a
    free one."""
    input_path = source_path = Path(input_path)
    src = read_collective(input_path, columns=columns)  # validated before any process starts
    ensure_compiled()  # a stage node compiling in its first sample would stall the run
    n = len(src.messages)
    if output is None:
        output = Path("runs") / f"{input_path.stem}_{datetime.now():%Y%m%d-%H%M%S}"
    output = Path(output)
    if output.exists():
        raise RunError(f"{output}: output already exists (choose another name or remove it)")
    output.parent.mkdir(parents=True, exist_ok=True)
    # the domain (refused before any output) and a temporary folder for what the run needs and
    # the user did not name (the imported log, the metadata file), both released however the
    # run ends
    with DomainLease(domain_id, exact=domain_id is not None) as lease, \
            tempfile.TemporaryDirectory(prefix="arm_run_") as scratch_dir:
        scratch = Path(scratch_dir)
        if columns:
            from .batch import import_to_bag

            input_path, _ = import_to_bag(input_path, scratch / "input", columns=columns)
        if foxglove_port is not None:
            from arm_rostools.foxglove import node_launch

            extra_nodes = [*extra_nodes, NodeSpec("foxglove", **node_launch(
                {t: pipeline.type_name(t) for t in pipeline.topics()}, port=foxglove_port,
                host="127.0.0.1"))]
        extra = with_airframe(dict(parameters or {}), src)
        settings = run_settings(preset, cockpit, **extra)
        # the same custom metadata as an arm process bag of this input, so a report or a script
        # reads preset, cockpit and parameters from either
        metadata = run_metadata(src.metadata, "live (arm run)", source_path, preset, cockpit,
                                pipeline, extra)
        # a file, not arguments: the provenance text spans lines, and the launcher prints commands
        metadata_file = scratch / "custom_data.yaml"
        metadata_file.write_text(yaml.safe_dump(metadata, sort_keys=False, allow_unicode=True))
        graph, player_graph = build_graphs(
            input_path, output, rate, settings, pipeline, metadata_file,
            [t for t in pipeline.optional_inputs() if src.airframe is not None])
        if extra_nodes:
            graph = Graph([*graph.nodes, *extra_nodes], name=graph.name)
        stage_types = [e.stage_type for e in pipeline.entries]
        print(f"arm run: ROS_DOMAIN_ID={lease.domain_id}: player -> "
              f"{' -> '.join(pipeline.stage_names)} -> recorder, {n} samples at rate {rate:g}",
              file=out, flush=True)
        monitor = RunMonitor(lease.domain_id, [t.diagnostic_name for t in stage_types])
        supervisor = RunSupervisor(n, stage_types[-1].diagnostic_name, monitor,
                                   ready=_pipeline_ready(monitor, pipeline),
                                   per_sample=pipeline.per_sample_topics(),
                                   last_stage_label=pipeline.stage_names[-1],
                                   timeouts=Timeouts(stall=stall_timeout))
        started = _Started()
        period_s = src.duration_s / (n - 1) if n > 1 else 0.0
        try:
            # a dead node fails the run: the other stages are terminated at once, the recorder
            # (stop_last) still closes its bag
            started.runs.append(graph.start(lease.domain_id, fail_fast=True))
            supervisor.watch(graph, started.runs[0])
            try:
                verdict = _follow(supervisor, player_graph, lease.domain_id, started,
                                  lambda: Progress(n, "arm run", out) if progress else None,
                                  period_s)
            except KeyboardInterrupt:
                supervisor.interrupt()
                print(f"arm run: {'; '.join(supervisor.poll().problems)}; stopping the graph "
                      f"(the bag so far: {output})", file=out, flush=True)
                raise
            if verdict.state is State.TIMED_OUT:
                raise RunError(verdict.problems[0])
        finally:
            if started.bar is not None:
                started.bar.close()
            # the player first: its graph feeds the other
            results = [r.stop("run complete") for r in reversed(started.runs)]
            monitor.close()
        counts = stats = None
        if (output / "metadata.yaml").exists():
            counts = {t.name: t.count for t in BagReader(output).topics}
            stats = analyse(output, pipeline)
        final = supervisor.conclude(results, counts, bag=str(output))
        streaming = final.streaming_s if final.streaming_s is not None else float("nan")
        return RunSummary(output, lease.domain_id, n, counts or {}, src.duration_s,
                          supervisor.wall_s, streaming, pipeline.topics(),
                          pipeline.per_sample_topics(), list(final.problems), stats,
                          list(final.warnings))
