"""The pipeline as a launch description: one node per stage, and the recorder.

``arm launch arm_bringup.launch.pipeline [output:=DIR] [preset:=P] [cockpit:=C] [tlam:=K]
[srs_gamma:=G]`` starts every stage node of :data:`arm_bringup.stages.PIPELINE` with the run
settings of ``preset`` and ``cockpit`` (:func:`arm_bringup.stages.settings`), and with
``output`` the project's recorder, which records every pipeline topic there. The input comes
from whoever plays on ``/inceptor/collective`` in the same domain (``arm play``). The same node
builders make ``arm run``'s graph (:func:`arm_bringup.live.build_graphs`) and the test
harness's (:mod:`arm_bringup.testing`).

``generate_graph`` takes its arguments as text, as ROS 2 launch arguments arrive, and refuses
a bad one with a ``ValueError`` (``arm launch`` prints it as one line, exit 2).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from arm_rostools.launch import Graph, NodeSpec

from ..stages import PIPELINE, Pipeline, run_metadata, settings

__all__ = ["RECORDER_NODE", "generate_graph", "input_readers", "player_node", "recorder_node",
           "stage_nodes"]

#: The recorder's node name in every graph of the pipeline.
RECORDER_NODE = "arm_recorder"


def stage_nodes(run_settings: Mapping[str, Any], pipeline: Pipeline = PIPELINE
                ) -> list[NodeSpec]:
    """One node per stage, each given the run settings its ``Config`` declares."""
    return [NodeSpec(entry.name, **entry.node_launch(),
                     parameters=entry.parameters_for(run_settings))
            for entry in pipeline.entries]


def recorder_node(output: str | Path, pipeline: Pipeline = PIPELINE, *,
                  metadata_file: str | Path | None = None,
                  metadata: Mapping[str, str] | None = None) -> NodeSpec:
    """The recorder of every pipeline topic into the bag ``output``; its custom metadata from
    ``metadata_file`` (YAML; values may span lines) or ``metadata`` (one-line values)."""
    custom = ["--custom-data-file", str(metadata_file)] if metadata_file else []
    for key, value in (metadata or {}).items():
        custom += ["--custom-data", f"{key}={value}"]
    # stopped after the stages: their last samples (acknowledged before they exit) reach it
    return NodeSpec("recorder", module="arm_rostools.record",
                    args=[*pipeline.topics(), "-o", str(output), *custom], rename=False,
                    stop_last=True)


def player_node(input_path: str | Path, rate: float, subscribers: int,
                topic_subscribers: Mapping[str, int] | None = None) -> NodeSpec:
    """The player of a log or bag at ``rate``, waiting for ``subscribers`` subscriptions on
    each played topic (``topic_subscribers``: another number for some, e.g. the airframe's,
    which more stages read) before the first sample (start it once the graph is ready: see
    :mod:`arm_bringup.live`). It ends by itself (``on_exit: shutdown``) once every subscriber
    acknowledged its last samples; a non-zero exit fails the run (the exit-code policy:
    :mod:`arm_bringup.supervisor`)."""
    per_topic = [f"{t}={int(n)}" for t, n in (topic_subscribers or {}).items()]
    return NodeSpec("player", module="arm_rostools.play", on_exit="shutdown",
                    parameters={"bag": str(input_path), "rate": float(rate),
                                "wait_for_subscribers": int(subscribers),
                                **({"wait_for_topic_subscribers": per_topic} if per_topic
                                   else {}),
                                "wait_for_subscribers_timeout": 60.0,
                                # a slower stage still holds unacknowledged samples when
                                # playback ends: the player must stay until it took them
                                "wait_acked_timeout": 3600.0,
                                # 1 kHz needs ~1 ms precision, not the default 0.3 ms
                                # spin-wait (30 % of a core the stages need)
                                "spin_threshold_us": 50.0})


def input_readers(pipeline: Pipeline = PIPELINE) -> dict[str, int]:
    """Topic -> how many stages subscribe to it (optional inputs included: a node subscribes
    to them whatever its configuration)."""
    out: dict[str, int] = {}
    for entry in pipeline.entries:
        for topic in entry.stage_type.input_topics():
            out[topic] = out.get(topic, 0) + 1
    return out


def _level(text: str, name: str, upper: float = math.inf) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{name}:={text!r} is not a number") from None
    if not (0.0 <= value <= upper):
        raise ValueError(f"{name}:={text} must lie in [0, {upper:g}]")
    return value


def generate_graph(output: str = "", preset: str = "collective_pilot",
                   cockpit: str = "collective", tlam: str = "0", srs_gamma: str = "0") -> Graph:
    """The stage nodes (and, with ``output``, the recorder) of the pipeline (module
    docstring). ``tlam``: the co-contraction along the torque-less activation mode, a fraction
    of each frozen instant's k_max in [0, 1]; ``srs_gamma``: the short-range stiffness's γ
    (0: off).

    Raises:
        ValueError: A bad argument, or an existing ``output``.
    """
    level = _level(tlam, "tlam", 1.0)
    gamma = _level(srs_gamma, "srs_gamma")
    extra: dict[str, Any] = {"tlam_level": level}
    if gamma:
        extra["srs_gamma"] = gamma
    try:
        run_settings = settings(preset, cockpit, **extra)
    except Exception as exc:  # an unknown preset or cockpit: the model's one-line error
        raise ValueError(str(exc)) from None
    nodes = stage_nodes(run_settings)
    if output:
        if Path(output).exists():
            raise ValueError(f"output:={output} already exists")
        meta = run_metadata({}, "live (arm launch)", "/inceptor/collective (played by the "
                            "user)", preset, cockpit, PIPELINE, extra)
        nodes.append(recorder_node(output, metadata=meta))
    return Graph(nodes, name="arm pipeline")
