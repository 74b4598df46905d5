"""Pipeline input: the ``/inceptor/collective`` samples of a log (CSV or MATLAB) or a bag.

- :func:`read_collective`: a log (imported on the fly, zero-phase; ``.csv`` or ``.mat``, with an
  optional column mapping) or a bag -> the samples, each decoded once, with the exact
  serialized bytes the bag gets;
- :func:`trace_messages` / :func:`samples_to_trace`: a :class:`~arm_bringup.logs.CollectiveTrace`
  <-> the topic's messages;
- :func:`load_log_play_source` (alias :func:`load_csv_play_source`): the player's loader for
  ``.csv`` and ``.mat`` logs (registered under the ``arm_rostools.play_sources`` entry point),
  so ``arm play LOG.csv`` offers what ``arm import-log`` records and playing a log equals
  playing its imported bag.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from arm_pipeline import qos as pipeline_qos
from arm_pipeline.codecs import airframe, collective, wire
from arm_pipeline.codecs.collective import CollectiveSample
from arm_rostools.bags import BagReader
from arm_rostools.bags import qos as bag_qos

from .errors import ParameterError
from .logs import CollectiveTrace, import_log, is_log_file


def trace_samples(trace: CollectiveTrace) -> Iterator[CollectiveSample]:
    """Every sample of ``trace`` as the topic carries it (stamp [ns], SI floats), in order."""
    stamps = trace.stamps_ns
    for k in range(len(trace)):
        yield CollectiveSample(int(stamps[k]), float(trace.angle[k]), float(trace.rate[k]),
                               float(trace.acceleration[k]))


def trace_messages(trace: CollectiveTrace) -> Iterator[tuple[int, bytes]]:
    """``(stamp_ns, serialized JointTrajectory)`` for every sample of ``trace``, in time order."""
    for sample in trace_samples(trace):
        yield sample.stamp_ns, collective.encode(sample)


def samples_to_trace(samples: Iterable[CollectiveSample],
                     source: dict[str, str] | None = None) -> CollectiveTrace:
    """Arrays back from samples (e.g. read from a bag); no airframe data."""
    s = list(samples)
    return CollectiveTrace(
        t=np.array([x.stamp_ns for x in s], dtype=np.int64) / 1e9,
        angle=np.array([x.angle for x in s], dtype=float),
        rate=np.array([x.rate for x in s], dtype=float),
        acceleration=np.array([x.acceleration for x in s], dtype=float),
        source=dict(source or {}))


@dataclass
class CollectiveInput:
    """The samples of ``/inceptor/collective`` and where they came from.

    ``messages`` pairs each decoded sample with its serialized JointTrajectory, so the stages
    read the numbers once and the bag gets the exact bytes. ``airframe``: the
    ``/airframe/acceleration`` message of each sample (the same stamps, in order), or None
    when the input has no airframe motion."""

    path: Path
    messages: list[tuple[CollectiveSample, bytes]]
    metadata: dict[str, str] = field(default_factory=dict)
    airframe: list[bytes] | None = None

    @classmethod
    def from_payloads(cls, path: Path, payloads, metadata: dict[str, str] | None = None
                      ) -> CollectiveInput:
        """From serialized messages (an iterable of bytes), decoding each once."""
        return cls(path, [(collective.decode(data), data) for data in payloads],
                   dict(metadata or {}))

    @property
    def duration_s(self) -> float:
        """Sample time from the first to the last sample [s]."""
        if not self.messages:
            return 0.0
        return (self.messages[-1][0].stamp_ns - self.messages[0][0].stamp_ns) * 1e-9


def read_collective(path: str | os.PathLike, rate_hz: float = 1000.0,
                    columns: Mapping[str, str] | None = None) -> CollectiveInput:
    """Samples from a log (``.csv`` or ``.mat``, imported on the fly at ``rate_hz`` [Hz],
    zero-phase) or from a bag.

    ``columns`` is a log's column mapping ``{field: name in the file}``
    (:func:`arm_bringup.logs.check_columns`). A bag has no columns: a mapping given with a bag
    is refused (a silently ignored option would let a user believe it applied).
    """
    path = Path(path)
    if is_log_file(path):
        trace = import_log(path, rate_hz=rate_hz, columns=columns)
        # the samples are at hand: encode each, no need to decode the bytes again
        return CollectiveInput(path, [(s, collective.encode(s)) for s in trace_samples(trace)],
                               dict(trace.source), airframe_messages(trace))
    if columns:
        raise ParameterError(f"{path}: a column mapping applies to logs (.csv, .mat), not to a "
                             "bag")
    bag = BagReader(path)
    src = CollectiveInput.from_payloads(path, (m.data for m in bag.messages([collective.TOPIC])),
                                        bag.custom_metadata)
    if any(t.name == airframe.TOPIC for t in bag.topics):
        src.airframe = [m.data for m in bag.messages([airframe.TOPIC])]
        stamps = [wire.header_stamp(d) for d in src.airframe]
        if stamps != [s.stamp_ns for s, _ in src.messages]:
            raise ParameterError(f"{path}: {airframe.TOPIC} does not have one message at "
                                 f"every stamp of {collective.TOPIC} ({len(stamps)} messages "
                                 f"for {len(src.messages)} samples)")
    return src


#: The run setting of the stages that read the airframe's acceleration.
AIRFRAME_SETTING = "airframe_acceleration"


def with_airframe(parameters: dict, src: CollectiveInput) -> dict:
    """The run's parameters with :data:`AIRFRAME_SETTING` on when the input has the airframe's
    motion and the caller did not turn it off (``False``: the cockpit stands still).

    Raises:
        ParameterError: It was asked for (``True``) and the input has no airframe motion.
    """
    asked = parameters.get(AIRFRAME_SETTING)
    if asked and src.airframe is None:
        raise ParameterError(f"{src.path}: no airframe motion (no airframe_z_m column, or no "
                             f"{airframe.TOPIC} in the bag) for {AIRFRAME_SETTING}")
    if asked is None and src.airframe is not None:
        return {**parameters, AIRFRAME_SETTING: True}
    return parameters


def recorded_topics(pipeline, src: CollectiveInput) -> list[str]:
    """The topics of a run of ``src`` through ``pipeline``: :meth:`Pipeline.topics`, without
    the airframe's when the input has none."""
    return [t for t in pipeline.topics()
            if t != airframe.TOPIC or src.airframe is not None]


def airframe_messages(trace: CollectiveTrace) -> list[bytes] | None:
    """The ``/airframe/acceleration`` message of every sample of ``trace`` (its filtered
    vertical acceleration), or None when the trace has no airframe motion."""
    if trace.airframe_acc is None:
        return None
    return [airframe.encode(int(stamp), float(acc))
            for stamp, acc in zip(trace.stamps_ns, trace.airframe_acc)]


def load_log_play_source(path: Path, shown: str, wanted: list[str], import_rate_hz: float):
    """The player's source for a collective-lever log, ``.csv`` or ``.mat`` (``arm play LOG``).

    Standard column names only: the player's command line has no column mapping (import such
    a log with ``arm import-log --column ...`` and play the bag).
    """
    from arm_rostools.play.source import PlayMessage, PlaySource, TopicInfo, check_topics

    trace = import_log(path, rate_hz=import_rate_hz)
    extra = airframe_messages(trace)
    available = [collective.TOPIC] + ([] if extra is None else [airframe.TOPIC])
    check_topics(shown, wanted, available)
    selected = wanted or available
    profiles = tuple(bag_qos.parse_profiles(pipeline_qos.offered_profiles()))
    messages, infos = [], []
    if collective.TOPIC in selected:
        messages = [PlayMessage(collective.TOPIC, data, int(stamp))
                    for stamp, data in trace_messages(trace)]
        infos.append(TopicInfo(collective.TOPIC, collective.MSG_TYPE, profiles, len(messages)))
    if extra is not None and airframe.TOPIC in selected:
        # each sample's airframe message after its lever message: the order a bag of the
        # import holds them in
        stamps = [int(s) for s in trace.stamps_ns]
        side = [PlayMessage(airframe.TOPIC, data, stamp) for stamp, data in zip(stamps, extra)]
        infos.append(TopicInfo(airframe.TOPIC, airframe.MSG_TYPE, profiles, len(side)))
        messages = _interleave(messages, side) if messages else side
    start = messages[0].log_time_ns if messages else 0
    return PlaySource(shown, infos, messages, start, available)


def _interleave(first: list, second: list) -> list:
    """Two stamp-ordered lists of the same stamps merged, each stamp's ``first`` message
    before its ``second``."""
    return [m for pair in zip(first, second) for m in pair]


#: The name the ``csv`` entry point was registered under first (kept for installed metadata).
load_csv_play_source = load_log_play_source
