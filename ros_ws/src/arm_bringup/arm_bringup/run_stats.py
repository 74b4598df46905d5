"""What a run's bag says about the run: per-stage latency and the key results.

Read from the bag alone, so ``arm run``'s summary, ``arm process``'s sweep table and the
report agree:

- :func:`analyse` (one pass over the bag) gives both. Latencies: per stage, the time from the
  publication of a sample's input to the publication of that sample's first output, p50 and p99
  [ms]. The recorder stores each message's source (publish) time beside its receive time; a stage's
  latency is ``publish(output, s) - max over its inputs publish(input, s)`` for every stamp s both
  carry, so it includes the transport from the stage before and any queueing, not the recorder's own
  delay. The whole pipeline's latency is that of the last per-sample output against the player's
  input. A batch bag (``arm process``) logs every message at its sample time: its latencies are zero
  and are not reported.
- Key results: the lever's mean stiffness, damping, natural frequency and damping ratio
  over the frozen instants, and the most active muscles (mean activation over every sample).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from arm_pipeline import topics
from arm_pipeline.codecs import impedance as impedance_codec
from arm_pipeline.codecs import wire
from arm_pipeline.codecs.dynamics import decode as decode_joint_state
from arm_rostools.bags import BagReader

from .stages import PIPELINE, Pipeline

#: How many of the most active muscles the summaries list.
TOP_MUSCLES = 5


def overdamped_note(damping_ratio: float) -> str:
    """" (undamped: ζ > 1, overdamped)" after a lever natural frequency whose damping ratio is
    above 1, where sqrt(k/m) is no longer a frequency the lever oscillates at; "" otherwise
    (issue 21: every report says so)."""
    return " (undamped: zeta > 1, overdamped)" if damping_ratio > 1.0 else ""


@dataclass(frozen=True)
class Latency:
    """One stage's latency over a run: p50 and p99 [ms] over ``samples`` stamps."""

    stage: str
    p50_ms: float
    p99_ms: float
    samples: int


@dataclass(frozen=True)
class KeyResults:
    """The numbers a user compares between runs (SI unless named otherwise).

    Attributes:
        instants: Frozen instants with a lever model.
        lever_stiffness, lever_damping, lever_inertia: Means over the instants [N m/rad,
            N m s/rad, kg m²] (nan without instants).
        natural_frequency_hz, damping_ratio: Means over the instants [Hz, -].
        top_muscles: ``(muscle, mean activation)`` of the most active muscles, descending.
        max_activation: The largest activation of any muscle at any sample.
        activation_samples: Samples of ``/arm/muscle_activations``.
        variant_lever_stiffness: ``(variant, mean lever k [N m/rad])`` of every linearisation
            term (``/arm/impedance/variants``; empty in a bag without it).
        unstable_instants: Instants whose full static stiffness is not positive on the lever.
        lowest_reduced_stiffness: The lowest eigenvalue of the full reduced stiffness over the
            instants [N m/rad] (nan without the variants).
    """

    instants: int
    lever_stiffness: float
    lever_damping: float
    lever_inertia: float
    natural_frequency_hz: float
    damping_ratio: float
    top_muscles: tuple[tuple[str, float], ...]
    max_activation: float
    activation_samples: int
    variant_lever_stiffness: tuple[tuple[str, float], ...] = ()
    unstable_instants: int = 0
    lowest_reduced_stiffness: float = float("nan")

    def lines(self) -> list[str]:
        """The summary's lines (two-space indent)."""
        out = []
        if self.instants:
            out.append(f"  lever (mean of {self.instants} frozen instants): stiffness "
                       f"{self.lever_stiffness:.3g} N m/rad, damping {self.lever_damping:.3g} "
                       f"N m s/rad, inertia {self.lever_inertia:.3g} kg m^2, natural frequency "
                       f"{self.natural_frequency_hz:.3g} Hz{overdamped_note(self.damping_ratio)}"
                       f", damping ratio {self.damping_ratio:.3g}")
        if self.variant_lever_stiffness:
            k = ", ".join(f"{name} {v:.3g}" for name, v in self.variant_lever_stiffness)
            out.append(f"  every linearisation term (mean lever stiffness, N m/rad): {k}")
            verdict = (f"not positive at {self.unstable_instants} of {self.instants}"
                       if self.unstable_instants else f"positive at all {self.instants}")
            out.append(f"  full static stiffness on the lever's free motions: {verdict} "
                       f"instants (lowest eigenvalue {self.lowest_reduced_stiffness:.3g} "
                       f"N m/rad)")
        if self.top_muscles:
            top = ", ".join(f"{name} {a:.3f}" for name, a in self.top_muscles)
            out.append(f"  most active muscles (mean activation over "
                       f"{self.activation_samples} samples): {top}; max {self.max_activation:.3f}")
        return out


@dataclass(frozen=True)
class RunStats:
    """:func:`analyse`'s result: the latencies (empty for a batch bag) and the key results."""

    latencies: list[Latency]
    results: KeyResults


def _stamped_output(stage_type) -> str | None:
    """The first output of a stage whose message has a header (the matrices have none)."""
    for topic in stage_type.output_topics:
        if stage_type.contract_of(topic).type_name != "std_msgs/msg/Float64MultiArray" \
                and topic != topics.MARKERS:
            return topic
    return None


def latency_pairs(pipeline, present) -> list[tuple[str, list[str], str, bool]]:
    """(stage name, its input topics, its stamped output, whether that output is one per
    sample) of every stage whose output and at least one input are ``present``: what a
    stage's latency is measured between (:func:`analyse`, the report's run timing)."""
    pairs = []
    for entry in pipeline.entries:
        st = entry.stage_type
        output = _stamped_output(st)
        inputs = [t for t in st.input_topics() if t in present]
        if output in present and inputs:
            pairs.append((entry.name, inputs, output, st.contract_of(output).per_sample))
    return pairs


class _Activations:
    """Running sum and maximum of ``/arm/muscle_activations``."""

    def __init__(self) -> None:
        self.names: tuple[str, ...] = ()
        self.total: np.ndarray | None = None
        self.peak = 0.0
        self.n = 0
        self._layout: wire.JointStateLayout | None = None

    def add(self, data: bytes) -> None:
        fast = self._layout.read(data) if self._layout is not None else None
        if fast is None:
            v = decode_joint_state(data, topics.MUSCLE_ACTIVATIONS)
            self.names, a = v.names, v.position
            self._layout = wire.JointStateLayout(topics.WORLD_FRAME, v.names, (
                len(v.position), len(v.velocity), len(v.effort)))
        else:
            a = fast[1][0]
        self.total = a.copy() if self.total is None else self.total + a
        self.peak = max(self.peak, float(a.max()))
        self.n += 1

    def top(self, k: int) -> tuple[tuple[str, float], ...]:
        if not self.n:
            return ()
        means = self.total / self.n
        return tuple((self.names[i], float(means[i])) for i in np.argsort(-means)[:k])


def analyse(path: str | Path, pipeline: Pipeline = PIPELINE, top: int = TOP_MUSCLES,
            latencies: bool = True) -> RunStats:
    """Latencies and key results of a run's bag, in one pass over it (module docstring).
    ``latencies=False`` reads only what the key results need (a batch bag has none)."""
    bag = BagReader(path)
    present = {t.name for t in bag.topics}
    pairs = latency_pairs(pipeline, present)
    timed = {pipeline.input_topic} | {t for _, i, o, _ in pairs for t in (*i, o)}
    timed = timed & present if latencies else set()
    times: dict[str, dict[int, int]] = {t: {} for t in timed}
    levers, tables = [], []
    activations = _Activations()
    wanted = timed | ({topics.IMPEDANCE_LEVER, topics.IMPEDANCE_VARIANTS,
                       topics.MUSCLE_ACTIVATIONS} & present)
    for m in bag.messages(sorted(wanted), ordered=False):  # keyed by stamp: any order
        if m.topic in times:
            stamp = wire.header_stamp(m.data)
            if stamp is not None:
                times[m.topic][stamp] = m.publish_time_ns
        if m.topic == topics.IMPEDANCE_LEVER:
            levers.append(impedance_codec.decode_lever(m.data))
        elif m.topic == topics.IMPEDANCE_VARIANTS:
            tables.append(impedance_codec.decode_variants(m.data))
        elif m.topic == topics.MUSCLE_ACTIVATIONS:
            activations.add(m.data)
    found: list[Latency] = []
    inputs_times = times.get(pipeline.input_topic, {})
    if inputs_times and any(t != s for s, t in inputs_times.items()):  # not a batch bag
        found = [_latency(name, [times[t] for t in inputs], times[output])
                 for name, inputs, output, _ in pairs]
        per_sample = [o for _, _, o, every in pairs if every]
        if per_sample:  # input to the last per-sample output, every sample
            found.append(_latency("pipeline", [inputs_times], times[per_sample[-1]]))
        found = [x for x in found if x.samples]
    return RunStats(found, _results(levers, tables, activations, top))


def _latency(name: str, inputs: Sequence[dict[int, int]], output: dict[int, int]) -> Latency:
    stamps = [s for s in output if all(s in i for i in inputs)]
    if not stamps:
        return Latency(name, float("nan"), float("nan"), 0)
    delays = np.array([output[s] - max(i[s] for i in inputs) for s in stamps]) * 1e-6
    p50, p99 = np.percentile(delays, [50.0, 99.0])
    return Latency(name, float(p50), float(p99), len(stamps))


def _results(levers: list, tables: list, activations: _Activations, top: int) -> KeyResults:
    def mean(attr: str) -> float:
        return float(np.mean([getattr(v, attr) for v in levers])) if levers else float("nan")

    natural = mean("natural_frequency") / (2.0 * np.pi) if levers else float("nan")
    variants: tuple[tuple[str, float], ...] = ()
    unstable, lowest = 0, float("nan")
    if tables:
        k = np.mean([t.column("k_lever") for t in tables], axis=0)
        variants = tuple(zip(impedance_codec.VARIANT_ROWS, (float(x) for x in k), strict=True))
        full = np.array([t.value("full", "lowest_stiffness") for t in tables])
        unstable, lowest = int(np.count_nonzero(~(full > 0.0))), float(full.min())
    return KeyResults(len(levers), mean("stiffness"), mean("damping"), mean("inertia"),
                      natural, mean("damping_ratio"), activations.top(top), activations.peak,
                      activations.n, variants, unstable, lowest)


def latency_lines(latencies: Sequence[Latency]) -> list[str]:
    """The summary's latency table (two-space indent)."""
    if not latencies:
        return []
    out = ["  latency from a sample's input to its output being published [ms]:",
           f"    {'stage':<16} {'p50':>8} {'p99':>8} {'samples':>8}"]
    for x in latencies:
        name = "whole pipeline" if x.stage == "pipeline" else x.stage
        out.append(f"    {name:<16} {x.p50_ms:>8.2f} {x.p99_ms:>8.2f} {x.samples:>8}")
    return out


__all__ = ["KeyResults", "Latency", "RunStats", "TOP_MUSCLES", "analyse", "latency_lines"]
