"""The pipeline in a test harness: its stage nodes started for a test, ready before the input
plays, collected, recorded and always stopped (``docs/rostools/testing.md``, "The pipeline").

:func:`pipeline` (a context manager) and :func:`pipeline_fixture` (the same as a pytest
fixture) do what ``arm run`` does before it plays, on top of
:func:`arm_rostools.testing.launch_graph`:

1. lease a ROS domain (or take ``domain_id``), start the stage nodes of
   :mod:`arm_bringup.launch.pipeline` (and, with ``record``, the recorder) there, and a
   collector subscribed to the ``collect`` topics;
2. wait until the graph is ready: every topic a stage reads has its readers, the recorder
   subscribes to every topic, the collector is matched to every publisher of what it collects;
   only then is the input played (a graph that played earlier would lose its first samples:
   the topics are volatile);
3. with ``play`` (default), start the player, as a graph of its own, waiting for every reader
   of the input; yield a :class:`PipelineRun`;
4. on leaving, stop the player, the stages, then the recorder (its bag closed), the
   collector and the monitor, and release the domain; the exit codes are then in
   :attr:`PipelineRun.exit_codes` (:meth:`PipelineRun.assert_exit_codes`).

Test-support code: production code never imports it.
"""

from __future__ import annotations

import contextlib
import tempfile
import time
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import yaml

from arm_pipeline import topics as T
from arm_rostools.launch import Graph, GraphRun
from arm_rostools.testing import GraphFailed, LaunchedGraph, Topic, WaitTimeout, launch_graph

from ..compile import ensure_compiled
from ..inputs import read_collective, with_airframe
from ..launch.pipeline import input_readers, player_node, recorder_node, stage_nodes
from ..monitor import RunMonitor
from ..stages import PIPELINE, Pipeline, run_metadata, settings

__all__ = ["DEFAULT_COLLECT", "PipelineRun", "pipeline", "pipeline_fixture"]

#: What the collector takes by default: the impedance at the frozen instants (a handful of
#: messages). The per-sample topics (1 kHz each) can be collected too, by name, at a rate a
#: Python subscriber keeps up with.
DEFAULT_COLLECT = (T.IMPEDANCE_LEVER, T.IMPEDANCE_STIFFNESS, T.IMPEDANCE_DAMPING,
                   T.IMPEDANCE_VARIANTS)


class PipelineRun:
    """What :func:`pipeline` yields: the running pipeline, its collector, its bag.

    Attributes:
        graph: The stage (and recorder) graph (:class:`arm_rostools.testing.LaunchedGraph`).
        collector: Its collector (``collector.wait_for(topic, count, timeout)``).
        domain_id: The domain it runs in.
        env: The environment for a process a test starts in the same domain (e.g. ``arm
            topic echo``).
        bag: The bag being recorded (``record``), None without; whole once the block ends.
        samples: The input's sample count: the messages of every per-sample topic once
            every sample is processed.
        player: The player's run once started (None before, or with ``play=False``).
    """

    def __init__(self, graph: LaunchedGraph, monitor: RunMonitor, pipeline: Pipeline,
                 input_path: Path, rate: float, samples: int, bag: Path | None,
                 readers: Mapping[str, int]) -> None:
        self.graph = graph
        self.collector = graph.collector
        self.domain_id = graph.domain_id
        self.env = graph.env
        self.bag = bag
        self.samples = samples
        self.player: GraphRun | None = None
        self._monitor = monitor
        self._pipeline = pipeline
        first, *others = readers
        self._player_graph = Graph([player_node(input_path, rate, readers[first],
                                                {t: readers[t] for t in others})],
                                   name="pipeline player")

    def play(self) -> None:
        """Start the player (at most once); :func:`pipeline` does it unless ``play=False``."""
        if self.player is None:
            self.player = self._player_graph.start(self.domain_id)

    def wait_until_processed(self, timeout: float = 120.0) -> None:
        """Block until the player has played and acknowledged every sample and the last stage
        reports every sample processed (its diagnostics).

        Raises:
            GraphFailed: A stage or the player died, or the player ended with a non-zero code.
            WaitTimeout: Not within ``timeout`` s (the progress is named).
        """
        self.play()
        last = self._pipeline.entries[-1].stage_type.diagnostic_name
        deadline = time.monotonic() + timeout
        while True:
            self.graph.check()
            ended = self.player.result
            if ended is not None and any(c != 0 for c in ended.exit_codes.values()):
                raise GraphFailed(f"the player ended with {ended.exit_codes}: "
                                  + "; ".join(self.player.output("player")[-5:]))
            done = self._monitor.processed(last)
            if ended is not None and done >= self.samples:
                return
            if time.monotonic() >= deadline:
                raise WaitTimeout(f"{last}: {done} of {self.samples} samples processed after "
                                  f"{timeout:g} s (player {'ended' if ended else 'playing'})")
            time.sleep(0.05)

    def assert_wait_for(self, node: str, pattern: str, timeout: float = 10.0,
                        stream: str | None = None):
        """A line of ``node`` (a stage, ``recorder``, or ``player``) matching ``pattern``
        (:meth:`arm_rostools.testing.LaunchedGraph.assert_wait_for`); the match."""
        if node == "player":
            if self.player is None:
                raise GraphFailed("the player has not been started (play())")
            handle = LaunchedGraph(self.player, self.collector, self.domain_id, False)
            return handle.assert_wait_for(node, pattern, timeout, stream)
        return self.graph.assert_wait_for(node, pattern, timeout, stream)

    @property
    def exit_codes(self) -> dict[str, int]:
        """Every node's exit code (player included, if it ran), once the block ended."""
        codes = dict(self.graph.exit_codes)
        if self.player is not None and self.player.result is not None:
            codes.update(self.player.result.exit_codes)
        return codes

    def assert_exit_codes(self, allowed: Iterable[int] = (0,)) -> None:
        """After the block: every node (player included) exited with a code in ``allowed``
        (launch_testing's ``assertExitCodes``)."""
        self.graph.assert_exit_codes(allowed)
        if self.player is not None:
            LaunchedGraph(self.player, self.collector, self.domain_id,
                          False).assert_exit_codes(allowed)


def _input_bag(path: Path, messages, airframe: list[bytes] | None,
               metadata: Mapping[str, str], pipeline: Pipeline) -> Path:
    """A bag of the input topic holding ``messages`` ((sample, payload) pairs), and of the
    airframe's acceleration (one payload per sample) when given, for the player."""
    from arm_pipeline import qos
    from arm_rostools.bags import BagWriter

    topic = pipeline.input_topic
    with BagWriter(path, custom_metadata=dict(metadata)) as writer:
        writer.add_topic(topic, pipeline.type_name(topic), qos.offered_profiles())
        if airframe is not None:
            writer.add_topic(T.AIRFRAME_ACCELERATION,
                             pipeline.type_name(T.AIRFRAME_ACCELERATION), qos.offered_profiles())
        for k, (sample, data) in enumerate(messages):
            writer.write(topic, data, sample.stamp_ns, sample.stamp_ns)
            if airframe is not None:
                writer.write(T.AIRFRAME_ACCELERATION, airframe[k], sample.stamp_ns,
                             sample.stamp_ns)
    return path


def _wait_ready(graph: LaunchedGraph, pipeline: Pipeline, record: bool, timeout: float) -> None:
    """Every pipeline topic has at least its stage readers, the recorder (``record``) and the
    monitor (diagnostics) as subscribers: the state ``arm run`` waits for before it plays.
    The played topics are the exception: the recorder learns their types from the player,
    once that starts, and the player waits for it (its ``wait_for_subscribers`` counts it)."""
    readers = input_readers(pipeline)
    played = (pipeline.input_topic, *pipeline.optional_inputs())
    expected = {t: readers.get(t, 0) + int(record and t not in played)
                + int(t == T.DIAGNOSTICS) for t in pipeline.topics()}
    deadline = time.monotonic() + timeout
    while True:
        missing = {t: (len(graph.collector.subscribers(t)), n) for t, n in expected.items()
                   if len(graph.collector.subscribers(t)) < n}
        if not missing:
            return
        graph.check()
        if time.monotonic() >= deadline:
            raise WaitTimeout(f"pipeline not ready after {timeout:g} s in domain "
                              f"{graph.domain_id}: subscribers (seen, needed) "
                              + ", ".join(f"{t} {s}/{n}" for t, (s, n) in missing.items()))
        time.sleep(0.05)


@contextlib.contextmanager
def pipeline(log_or_bag: str | Path, *, preset: str = "collective_pilot",
             cockpit: str = "collective", tlam: float = 0.0, srs_gamma: float = 0.0,
             rate: float = 1.0, seconds: float | None = None, play: bool = True,
             record: str | Path | None = None, collect: Iterable[str] = DEFAULT_COLLECT,
             columns: Mapping[str, str] | None = None, timeout: float = 120.0,
             domain_id: int | None = None,
             pipeline_description: Pipeline = PIPELINE) -> Iterator[PipelineRun]:
    """The pipeline on ``log_or_bag`` for the block (module docstring); yields a
    :class:`PipelineRun`.

    Args:
        log_or_bag: A CSV or ``.mat`` log, or an input bag (as ``arm run`` takes).
        preset, cockpit: The pilot and the cockpit (``arm run --preset --cockpit``).
        tlam: Co-contraction along the torque-less activation mode, in [0, 1].
        srs_gamma: The short-range stiffness's γ (0: off).
        rate: The replay rate (1: real time).
        seconds: Play only the input's first ``seconds`` (None: all of it).
        play: Start the player once ready; False: the test calls :meth:`PipelineRun.play`.
        record: A bag directory (must not exist) the recorder writes; None: no recorder.
        collect: Topics the collector subscribes to before anything starts.
        columns: The log's column mapping (``arm run --column``).
        timeout: Bounds the start-up wait [s].
        domain_id: Run in this domain instead of leasing one.
        pipeline_description: The stages (default: :data:`arm_bringup.stages.PIPELINE`).

    Raises:
        ArmBringupError (and the input's own errors): A bad log, or an existing ``record``.
        WaitTimeout, GraphFailed: The graph did not get ready, or a node died.
    """
    from ..errors import ArmBringupError

    collect = list(collect)
    src = read_collective(Path(log_or_bag), columns=columns)  # bad input: before any start
    if record is not None and Path(record).exists():
        raise ArmBringupError(f"{record}: output already exists")
    ensure_compiled()  # a stage compiling at its first sample would stall the replay
    parameters: dict[str, Any] = {"tlam_level": float(tlam)}
    if srs_gamma:
        parameters["srs_gamma"] = float(srs_gamma)
    parameters = with_airframe(parameters, src)
    run_settings = settings(preset, cockpit, **parameters)
    collected = [Topic(t, pipeline_description.type_name(t), subscribers=False)
                 for t in collect]
    messages, airframe = src.messages, src.airframe
    if seconds is not None:
        first = messages[0][0].stamp_ns if messages else 0
        messages = [m for m in messages if m[0].stamp_ns - first <= seconds * 1e9]
        airframe = None if airframe is None else airframe[:len(messages)]
    with tempfile.TemporaryDirectory(prefix="arm_pipeline_test_") as scratch:
        # the samples played, as a bag: exactly what read_collective read (any log format,
        # columns mapped, cut to ``seconds``), so ``samples`` counts what the stages get
        input_path = _input_bag(Path(scratch) / "input", messages, airframe, src.metadata,
                                pipeline_description)
        nodes = stage_nodes(run_settings, pipeline_description)
        if record is not None:
            meta = Path(scratch) / "custom_data.yaml"
            meta.write_text(yaml.safe_dump(run_metadata(
                src.metadata, "live (arm_bringup.testing)", log_or_bag, preset, cockpit,
                pipeline_description, parameters), sort_keys=False, allow_unicode=True))
            nodes.append(recorder_node(record, pipeline_description, metadata_file=meta))
        graph = Graph(nodes, name="arm pipeline (test)")
        counts = input_readers(pipeline_description)
        played = [pipeline_description.input_topic] + (
            [] if airframe is None else pipeline_description.optional_inputs())
        # on each played topic: its stages, the recorder, the collector if it collects it
        readers = {t: counts.get(t, 0) + int(record is not None) + int(t in collect)
                   for t in played}
        with launch_graph(graph, collected, timeout=timeout, require_subscribers=False,
                          domain_id=domain_id) as launched:
            monitor = RunMonitor(launched.domain_id, [
                e.stage_type.diagnostic_name for e in pipeline_description.entries])
            run = PipelineRun(launched, monitor, pipeline_description, input_path, rate,
                              len(messages), None if record is None else Path(record),
                              readers)
            try:
                _wait_ready(launched, pipeline_description, record is not None, timeout)
                if play:
                    run.play()
                yield run
            finally:
                try:
                    if run.player is not None:
                        run.player.stop("test finished")
                finally:
                    monitor.close()


def pipeline_fixture(log_or_bag: str | Path, *, scope: str = "function",
                     name: str | None = None, **kwargs):
    """A pytest fixture yielding a :class:`PipelineRun` (see :func:`pipeline`)::

        lever = pipeline_fixture("bags/liverpool_collective_sample.csv", rate=10.0)

        def test_stiffness(lever):
            lever.wait_until_processed()
            ...

    Teardown stops everything even when the test failed."""
    import pytest

    @pytest.fixture(scope=scope, name=name)
    def _pipeline():
        with pipeline(log_or_bag, **kwargs) as run:
            yield run

    return _pipeline
