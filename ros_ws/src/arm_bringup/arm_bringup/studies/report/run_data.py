"""A run's data read back from its bag alone (the input of ``arm report``).

The messages of the topics the report needs come from the bag's MCAP indexes
(:func:`.payloads.read_payloads`), or, for a bag those cannot serve, from
:meth:`arm_rostools.bags.BagReader.messages`. Each topic is then decoded column-wise: every
message of one topic of one run has the same names and value counts, so once the first
message is decoded in full (which also checks the topic's contract), a message whose bytes
but the stamp and the values equal the codec's canonical encoding is read as a row of a byte
array. Any other message is decoded by the codec's general path, which checks it. The markers
topic is not read (nothing of the report needs it); ``/arm/joint_states`` only for its stamps
and times (the IK's latency), and for its values only when the bag has no
``/arm/joint_kinematics``.

Times are header stamps (sample time) [s], never log times (a live recording's log time is
the receive time); the run's latency and real-time factor (:func:`run_timing`) are computed
from the publish and receive times. Everything is SI: rad, rad/s, N m, N, N m/rad, ...
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from arm_pipeline import topics as T
from arm_pipeline.codecs import airframe as airframe_codec
from arm_pipeline.codecs import collective as collective_codec
from arm_pipeline.codecs import dynamics as dynamics_codec
from arm_pipeline.codecs import impedance as impedance_codec
from arm_pipeline.codecs import kinematics as kinematics_codec
from arm_pipeline.codecs import wire
from arm_pipeline.diagnostics import StatusReport, read_status
from arm_pipeline.errors import MessageContractError
from arm_rostools.bags import BagDecodeError, BagMessage, BagReader

from ...run_stats import Latency, _stamped_output, latency_pairs
from ...stages import PIPELINE, Pipeline
from ..errors import ReportError
from .payloads import TopicPayloads, header_stamps, read_payloads

#: The topics a report reads (markers are not read; joint_states only without kinematics).
READ_TOPICS = (T.COLLECTIVE, T.AIRFRAME_ACCELERATION, T.JOINT_KINEMATICS, T.JOINT_TORQUES,
               T.MUSCLE_ACTIVATIONS,
               T.RESERVE_TORQUES, T.IMPEDANCE_LEVER, T.IMPEDANCE_STIFFNESS,
               T.IMPEDANCE_DAMPING, T.IMPEDANCE_VARIANTS, T.DIAGNOSTICS)
#: Topics of which at least one must have messages for a bag to be a run of the pipeline.
RUN_TOPICS = (T.COLLECTIVE, T.JOINT_STATES, T.JOINT_KINEMATICS, T.JOINT_TORQUES,
              T.MUSCLE_ACTIVATIONS, T.IMPEDANCE_LEVER)


@dataclass(frozen=True)
class LeverTrace:
    """``/inceptor/collective``: t [s], lever angle above horizontal [rad], rate [rad/s],
    acceleration [rad/s²], each (n,)."""

    t: NDArray[np.float64]
    angle: NDArray[np.float64]
    rate: NDArray[np.float64]
    acceleration: NDArray[np.float64]


@dataclass(frozen=True)
class NamedSeries:
    """A per-sample quantity of named channels: t [s] (n,), names (m,), values (n, m) in the
    topic's unit."""

    t: NDArray[np.float64]
    names: tuple[str, ...]
    values: NDArray[np.float64]


@dataclass(frozen=True)
class Activations:
    """``/arm/muscle_activations``: t [s] (n,), the muscle names (m,) in the thesis order,
    activation a in [0, 1] (n, m) and force F [N] (n, m)."""

    t: NDArray[np.float64]
    names: tuple[str, ...]
    activation: NDArray[np.float64]
    force: NDArray[np.float64]


@dataclass(frozen=True)
class ImpedanceInstants:
    """The impedance stage's instants: t [s] (k,), the lever model (k, 5) in the order of
    :data:`arm_pipeline.codecs.impedance.LEVER_NAMES` (N m/rad, N m s/rad, kg m², rad/s, -),
    and the hand's 6x6 K and R at the grip point in the cockpit frame (k, 6, 6), each matched
    to the lever instant by its stamp (None when the bag has no such topic)."""

    t: NDArray[np.float64]
    lever: NDArray[np.float64]
    stiffness: NDArray[np.float64] | None
    damping: NDArray[np.float64] | None

    #: ``/arm/impedance/variants`` at the same instants (k, 4, 11), rows
    #: :data:`~arm_pipeline.codecs.impedance.VARIANT_ROWS`, columns ``VARIANT_COLUMNS`` (None
    #: in a bag without the topic, NaN rows for an instant without its table)
    variants: NDArray[np.float64] | None = None

    def lever_value(self, name: str) -> NDArray[np.float64]:
        """One column of the lever model by its name in ``LEVER_NAMES`` (k,)."""
        return self.lever[:, impedance_codec.LEVER_NAMES.index(name)]

    def variant_value(self, variant: str, name: str) -> NDArray[np.float64]:
        """One column of one variant's row of the variant tables (k,)."""
        assert self.variants is not None
        return self.variants[:, impedance_codec.VARIANT_ROWS.index(variant),
                             impedance_codec.VARIANT_COLUMNS.index(name)]


@dataclass
class RunData:
    """Everything a report shows, from one bag. A quantity whose topic the bag does not have
    (or has without messages) is None."""

    path: Path
    metadata: dict[str, str]
    #: topic -> (type, message count) of every topic of the bag, in the bag's order
    topics: dict[str, tuple[str, int]]
    duration_s: float
    lever: LeverTrace | None = None
    #: ``/airframe/acceleration``: (t [s] (n,), a_z [m/s²] (n,)), for a run of a log with the
    #: airframe's motion
    airframe: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
    joints: NamedSeries | None = None
    #: where the joint angles came from (kinematics or joint_states)
    joints_topic: str = ""
    torques: NamedSeries | None = None
    reserves: NamedSeries | None = None
    activations: Activations | None = None
    impedance: ImpedanceInstants | None = None
    #: the last status of each stage (name -> report), in order of appearance
    statuses: dict[str, StatusReport] = field(default_factory=dict)
    #: the impedance stage's reports of each instant (deduplicated by ``instant_time``), in
    #: time order: (instant time [s], the report's values)
    impedance_reports: list[tuple[float, dict[str, str]]] = field(default_factory=list)
    #: latency, real-time factor and drops, from the bag's times and counts
    timing: RunTiming | None = None

    @property
    def samples(self) -> int:
        """Input samples (``/inceptor/collective`` messages; 0 if none)."""
        return self.topics.get(T.COLLECTIVE, ("", 0))[1]


# ------------------------------------------------------------------------------ timing
@dataclass(frozen=True)
class RunTiming:
    """How the run went through the graph, from the bag's times (:func:`run_timing`).

    Attributes:
        batch: Every input message was published at its sample time: a batch run (``arm
            process``), which has no latency or real-time factor.
        latencies: Per stage, then ``"pipeline"`` (input to the last per-sample output):
            p50 and p99 [ms] as :func:`arm_bringup.run_stats.analyse` gives them (empty for a
            batch run).
        real_time_factor: Sample time per receive (log) time of the last per-sample output,
            first to last message (nan for a batch run, or with fewer than 2 messages).
        dropped: Per-sample topic -> input samples (``/inceptor/collective`` messages) minus
            its messages, for every per-sample topic of the pipeline the bag has.
    """

    batch: bool
    latencies: tuple[Latency, ...]
    real_time_factor: float
    dropped: dict[str, int]


def _last_by_stamp(stamps: NDArray[np.int64], times: NDArray[np.int64]
                   ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Unique stamps (sorted) and the time of the last message with each (a dict keyed by
    stamp, as run_stats fills it)."""
    rev_stamps, rev_times = stamps[::-1], times[::-1]
    unique, first = np.unique(rev_stamps, return_index=True)
    return unique, rev_times[first]


def _latency(name: str, inputs: list[tuple[NDArray[np.int64], NDArray[np.int64]]],
             output: tuple[NDArray[np.int64], NDArray[np.int64]]) -> Latency:
    """:func:`arm_bringup.run_stats._latency` on (stamps, publish times) arrays."""
    stamps, out_pub = output
    latest = np.full(len(stamps), np.iinfo(np.int64).min)
    keep = np.ones(len(stamps), bool)
    for in_stamps, in_pub in inputs:
        at = np.searchsorted(in_stamps, stamps)
        found = at < len(in_stamps)
        found[found] = in_stamps[at[found]] == stamps[found]
        keep &= found
        latest[found] = np.maximum(latest[found], in_pub[at[found]])
    if not keep.any():
        return Latency(name, math.nan, math.nan, 0)
    delays = (out_pub[keep] - latest[keep]) * 1e-6
    p50, p99 = np.percentile(delays, [50.0, 99.0])
    return Latency(name, float(p50), float(p99), int(keep.sum()))


def run_timing(topics: dict[str, tuple[str, int]],
               times: dict[str, tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]],
               pipeline: Pipeline = PIPELINE) -> RunTiming:
    """The run's timing from each timed topic's (header stamps [ns], log times [ns], publish
    times [ns]) of its messages with a header stamp, and the bag's message counts.

    Latency as :func:`arm_bringup.run_stats.analyse` (the same stages, stamps and
    percentiles: both must print the same numbers for one bag); a bag whose input messages
    were all published at their sample time is a batch run's."""
    samples = topics.get(pipeline.input_topic, ("", 0))[1]
    dropped = {t: samples - topics[t][1] for t in pipeline.per_sample_topics()
               if t in topics and t != pipeline.input_topic}
    by_stamp = {t: _last_by_stamp(st, pub) for t, (st, _, pub) in times.items()}
    inputs = by_stamp.get(pipeline.input_topic)
    if inputs is None or not len(inputs[0]) or np.array_equal(*inputs):
        return RunTiming(True, (), math.nan, dropped)
    # the stages and topics of run_stats.analyse: a topic the bag declares but has no
    # (stamped) message of gives no sample, and its stage no latency
    none = (np.zeros(0, np.int64), np.zeros(0, np.int64))
    pairs = latency_pairs(pipeline, topics)
    found = [_latency(name, [by_stamp.get(t, none) for t in ins], by_stamp.get(out, none))
             for name, ins, out, _ in pairs]
    per_sample = [out for _, _, out, every in pairs if every]
    rtf = math.nan
    if per_sample:
        found.append(_latency("pipeline", [inputs], by_stamp[per_sample[-1]]))
        stamps, log, _ = times.get(per_sample[-1], (*none, none[0]))
        if len(stamps) > 1 and log.max() > log.min():
            rtf = float(stamps.max() - stamps.min()) / float(log.max() - log.min())
    return RunTiming(False, tuple(x for x in found if x.samples), rtf, dropped)


def timed_topics(present: set[str], pipeline: Pipeline = PIPELINE) -> list[str]:
    """The topics whose stamps and times :func:`run_timing` needs, of those ``present``."""
    names = {pipeline.input_topic}
    for entry in pipeline.entries:
        st = entry.stage_type
        names.update(st.input_topics())
        output = _stamped_output(st)
        if output is not None:
            names.add(output)
    names.update(pipeline.per_sample_topics())
    return sorted(names & present)


# ------------------------------------------------------------------------------ decoders
#: What decoding one message gives: its header stamp [ns] and its float64 value sequences.
Decoded = tuple[int, list[NDArray[np.float64]]]


def _by_template(p: TopicPayloads, template: bytes, spans: list[tuple[int, int]],
                 decode: Callable[[bytes], Decoded]
                 ) -> tuple[NDArray[np.int64], list[NDArray[np.float64]]]:
    """The stamps (n,) and value sequences ((n, count) per span) of a topic's messages: the
    rows whose every byte but the stamp and the values equals ``template`` (the codecs'
    canonical encoding, :mod:`arm_pipeline.codecs.wire`) are sliced column-wise, any other
    message is read by ``decode`` (the codec's general path, which checks the contract),
    in file order, so the first message that breaks the contract raises."""
    n = len(p)
    stamps = np.zeros(n, np.int64)
    values = [np.zeros((n, count)) for _, count in spans]
    rows = p.rows()
    ok = np.zeros(n, bool)
    if rows is not None and rows.shape[1] == len(template):
        tmpl = np.frombuffer(template, np.uint8)
        edges = [0, 4, 12, *[e for o, c in spans if c for e in (o, o + 8 * c)], len(template)]
        ok = np.ones(n, bool)
        for a, b in zip(edges[::2], edges[1::2]):  # the fixed spans: all but stamp and values
            if b > a:
                ok &= np.all(rows[:, a:b] == tmpl[a:b], axis=1)
        found, canonical = header_stamps(rows)
        ok &= canonical
        every = bool(ok.all())
        stamps[:] = np.where(ok, found, 0)
        for (offset, count), out in zip(spans, values):
            if count:
                block = rows[:, offset:offset + 8 * count]
                out[:] = (block if every else np.where(ok[:, None], block, 0)).copy() \
                    .view("<f8")
    for i in np.flatnonzero(~ok):
        stamps[i], arrays = decode(p.message(int(i)))
        for out, arr in zip(values, arrays):
            out[i] = arr
    return stamps, values


def _joint_states(p: TopicPayloads, topic: str
                  ) -> tuple[NDArray[np.int64], tuple[str, ...], list[NDArray[np.float64]]]:
    """A JointState topic: stamps, the names, [position, velocity, effort] (n, m each). Every
    message must have the first one's names and value counts."""
    first = dynamics_codec.decode(p.message(0), topic)
    lengths = (len(first.position), len(first.velocity), len(first.effort))
    layout = wire.JointStateLayout(T.WORLD_FRAME, first.names, lengths)

    def decode(data: bytes) -> Decoded:
        v = dynamics_codec.decode(data, topic)
        if v.names != first.names or (len(v.position), len(v.velocity),
                                      len(v.effort)) != lengths:
            raise MessageContractError(
                f"{topic}: message at {v.stamp_ns * 1e-9:.6f} s has names {list(v.names)} "
                f"or value counts other than the first message's")
        return v.stamp_ns, [v.position, v.velocity, v.effort]

    template = layout.encode(0, *(np.zeros(k) for k in lengths))
    stamps, values = _by_template(p, template, layout.spans, decode)
    return stamps, first.names, values


def _lever(p: TopicPayloads) -> LeverTrace:
    layout = wire.TrajectoryLayout("", (collective_codec.JOINT_NAME,))

    def decode(data: bytes) -> Decoded:
        s = collective_codec.decode(data)
        return s.stamp_ns, [np.array([s.angle]), np.array([s.rate]),
                            np.array([s.acceleration])]

    stamps, (angle, rate, acc) = _by_template(p, layout.encode(0, [0.0], [0.0], [0.0]),
                                              layout.spans, decode)
    return LeverTrace(stamps * 1e-9, angle[:, 0], rate[:, 0], acc[:, 0])


def _airframe(p: TopicPayloads) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(t [s], a_z [m/s²]) of the airframe's messages. The canonical messages have one length
    and end with the six doubles of ``accel`` (linear x y z, angular x y z), so a_z is read in
    place, checked against the codec on the first and last message; any other shape is
    decoded message by message."""
    rows = p.rows()
    if rows is not None and rows.shape[1] >= 48:
        stamps, ok = header_stamps(rows)
        vertical = np.ascontiguousarray(rows[:, -32:-24]).view("<f8")[:, 0]
        ends = [airframe_codec.decode(p.message(i)) for i in (0, len(p) - 1)]
        if ok.all() and all(e == (int(stamps[i]), float(vertical[i]))
                            for e, i in zip(ends, (0, len(p) - 1))):
            return stamps * 1e-9, vertical.astype(float)
    decoded = [airframe_codec.decode(p.message(i)) for i in range(len(p))]
    return (np.array([d[0] for d in decoded], np.int64) * 1e-9,
            np.array([d[1] for d in decoded]))


def _kinematics(p: TopicPayloads) -> NamedSeries:
    names = kinematics_codec.decode(p.message(0)).names
    layout = wire.TrajectoryLayout(T.WORLD_FRAME, names)

    def decode(data: bytes) -> Decoded:
        k = kinematics_codec.decode(data, names)
        if k.names != names:
            raise MessageContractError(f"{T.JOINT_KINEMATICS}: message at "
                                       f"{k.stamp_ns * 1e-9:.6f} s names {list(k.names)}, the "
                                       f"first named {list(names)}")
        return k.stamp_ns, [k.q, k.qd, k.qdd]

    zeros = np.zeros(len(names))
    stamps, values = _by_template(p, layout.encode(0, zeros, zeros, zeros), layout.spans,
                                  decode)
    return NamedSeries(stamps * 1e-9, names, values[0])


def _status_values(reader: BagReader, message: BagMessage) -> list[StatusReport]:
    """The statuses of one ``/diagnostics`` message, decoded with the bag's own definition
    (ROS-free; :func:`read_status` reads the decoded object's fields)."""
    try:
        msg = reader.decode(message)
    except BagDecodeError as exc:
        raise MessageContractError(f"{T.DIAGNOSTICS}: {exc}") from None
    return [r for r in (read_status(msg, s.name) for s in msg.status) if r is not None]


# ------------------------------------------------------------------------------ reading
def _topics_of(reader: BagReader) -> dict[str, tuple[str, int]]:
    return {t.name: (t.type, t.count) for t in reader.topics}


def _general_payloads(reader: BagReader, topics: list[str]) -> dict[str, TopicPayloads]:
    """What :func:`~.payloads.read_payloads` gives, read with :meth:`BagReader.messages`
    (any valid MCAP; several times slower)."""
    parts: dict[str, tuple[list[bytes], list[int], list[int]]] = {t: ([], [], [])
                                                                   for t in topics}
    for m in reader.messages(topics, ordered=False):
        data, log, pub = parts[m.topic]
        data.append(m.data)
        log.append(m.log_time_ns)
        pub.append(m.publish_time_ns)
    return {t: TopicPayloads.of(*v) for t, v in parts.items()}


def read_run(path: str | Path, *, indexed: bool = True) -> RunData:
    """Read the report's data from the bag at ``path`` (a bag directory or an .mcap file).

    ``indexed``: read through the MCAP indexes (:mod:`.payloads`) where the bag has them;
    False reads every message with :meth:`BagReader.messages` (the same data, slower; what
    the benchmark compares against).

    Raises:
        arm_rostools.bags.BagError: not a bag, or a corrupt one (one line).
        ReportError: a bag without any pipeline topic, a topic of the wrong type, or a
            message that breaks its topic's contract.
    """
    path = Path(path)
    reader = BagReader(path)
    topics = _topics_of(reader)
    present = {name for name, (_, count) in topics.items() if count > 0}
    if not present & set(RUN_TOPICS):
        listed = ", ".join(topics) or "none"
        raise ReportError(f"{path}: not a run of the pipeline: none of "
                          f"{', '.join(RUN_TOPICS)} has messages (topics: {listed})")
    for name in present & set(T.CONTRACTS):
        expected = T.contract(name).type_name
        if topics[name][0] != expected:
            raise ReportError(f"{path}: topic {name} has type {topics[name][0]}, the pipeline's "
                              f"is {expected}")
    wanted = [t for t in READ_TOPICS if t in present]
    if T.JOINT_KINEMATICS not in present and T.JOINT_STATES in present:
        wanted.append(T.JOINT_STATES)
    timed = timed_topics(present)
    every = sorted(set(wanted) | set(timed))
    try:
        payloads = read_payloads(reader.files, every) if indexed else None
        if payloads is None:
            payloads = _general_payloads(reader, every)
        run = _decode(path, reader, topics, payloads, wanted, timed)
    except MessageContractError as exc:
        raise ReportError(f"{path}: {exc}") from None
    return run


def _decode(path: Path, reader: BagReader, topics: dict[str, tuple[str, int]],
            payloads: dict[str, TopicPayloads], wanted: list[str], timed: list[str]
            ) -> RunData:
    statuses: dict[str, StatusReport] = {}
    instants: dict[float, dict[str, str]] = {}
    if T.DIAGNOSTICS in wanted:
        p = payloads[T.DIAGNOSTICS]
        type_name = topics[T.DIAGNOSTICS][0]
        for i in range(len(p)):
            message = BagMessage(T.DIAGNOSTICS, type_name, p.message(i), int(p.log_ns[i]),
                                 int(p.publish_ns[i]))
            for report in _status_values(reader, message):
                statuses.pop(report.name, None)  # keep the order of the last appearance
                statuses[report.name] = report
                if report.name.startswith("arm_impedance") and "instant_time" in report.values:
                    instants[float(report.values["instant_time"])] = report.values
    times = {}
    for t in timed:
        p = payloads[t]
        rows = p.rows()
        if rows is not None:
            stamps, ok = header_stamps(rows)
        else:
            found = [wire.header_stamp(p.message(i)) for i in range(len(p))]
            ok = np.array([s is not None for s in found], bool)
            stamps = np.array([s or 0 for s in found], np.int64)
        times[t] = (stamps[ok], p.log_ns[ok], p.publish_ns[ok])
    run = RunData(path, reader.custom_metadata, topics, reader.duration_ns * 1e-9,
                  statuses=statuses, impedance_reports=sorted(instants.items()),
                  timing=run_timing(topics, times))
    if T.COLLECTIVE in wanted:
        run.lever = _lever(payloads[T.COLLECTIVE])
    if T.AIRFRAME_ACCELERATION in wanted:
        run.airframe = _airframe(payloads[T.AIRFRAME_ACCELERATION])
    if T.JOINT_KINEMATICS in wanted:
        run.joints = _kinematics(payloads[T.JOINT_KINEMATICS])
        run.joints_topic = T.JOINT_KINEMATICS
    elif T.JOINT_STATES in wanted:
        stamps, names, values = _joint_states(payloads[T.JOINT_STATES], T.JOINT_STATES)
        run.joints = NamedSeries(stamps * 1e-9, names, values[0])
        run.joints_topic = T.JOINT_STATES
    for topic, attr in ((T.JOINT_TORQUES, "torques"), (T.RESERVE_TORQUES, "reserves")):
        if topic in wanted:
            stamps, names, values = _joint_states(payloads[topic], topic)
            setattr(run, attr, NamedSeries(stamps * 1e-9, names, values[2]))
    if T.MUSCLE_ACTIVATIONS in wanted:
        stamps, names, values = _joint_states(payloads[T.MUSCLE_ACTIVATIONS],
                                              T.MUSCLE_ACTIVATIONS)
        run.activations = Activations(stamps * 1e-9, names, values[0], values[2])
    if T.IMPEDANCE_LEVER in wanted:
        stamps, names, values = _joint_states(payloads[T.IMPEDANCE_LEVER], T.IMPEDANCE_LEVER)
        if names != impedance_codec.LEVER_NAMES:
            raise ReportError(f"{path}: {T.IMPEDANCE_LEVER}: names {list(names)}, "
                              f"expected {list(impedance_codec.LEVER_NAMES)}")
        matrices: dict[str, dict[int, NDArray[np.float64]]] = {}
        for topic in (T.IMPEDANCE_STIFFNESS, T.IMPEDANCE_DAMPING, T.IMPEDANCE_VARIANTS):
            matrices[topic] = {}
            p = payloads.get(topic) if topic in wanted else None
            for i in range(len(p) if p is not None else 0):
                if topic == T.IMPEDANCE_VARIANTS:
                    table = impedance_codec.decode_variants(p.message(i))
                    matrices[topic][table.stamp_ns] = table.values
                else:
                    stamp, m = impedance_codec.decode_matrix(p.message(i), topic)
                    matrices[topic][stamp] = m
        listed = stamps.tolist()
        run.impedance = ImpedanceInstants(
            stamps * 1e-9, values[0],
            *(_matched(listed, matrices[topic])
              for topic in (T.IMPEDANCE_STIFFNESS, T.IMPEDANCE_DAMPING, T.IMPEDANCE_VARIANTS)))
    return run


def _matched(stamps: list[int], by_stamp: dict[int, NDArray[np.float64]]
             ) -> NDArray[np.float64] | None:
    """The matrices of a topic at the lever instants ``stamps`` (k, rows, columns), or None
    when the bag has none of them; an instant without its matrix is NaN (a live run cut
    short)."""
    if not by_stamp:
        return None
    out = np.full((len(stamps), *next(iter(by_stamp.values())).shape), math.nan)
    for i, stamp in enumerate(stamps):
        if stamp in by_stamp:
            out[i] = by_stamp[stamp]
    return out
