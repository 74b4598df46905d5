"""What the player plays: the messages of one input, read before ROS starts.

:func:`load_source` reads a bag directory or a bare ``.mcap`` with the bag library, or hands a
file of another kind to a loader registered under the entry-point group
:data:`SOURCE_LOADERS_GROUP` (arm_bringup registers collective-lever ``.csv`` logs), so this
package plays the project's logs without knowing their format. Everything is read into memory
and checked here, so a bad input is a one-line error before any node exists
(``docs/rostools/player.md``, "Limits"). ROS-free.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..bags import BagReader
from ..bags import qos as bag_qos
from ..bags.errors import BagMissingError, UnknownTopicError

__all__ = ["SOURCE_LOADERS_GROUP", "PlayMessage", "PlaySource", "TopicInfo", "check_topics",
           "load_source", "source_loader"]


@dataclass(frozen=True)
class PlayMessage:
    """One message to play: topic, serialized CDR bytes, log (receive) time [ns]."""

    topic: str
    data: bytes
    log_time_ns: int


@dataclass(frozen=True)
class TopicInfo:
    """A played topic: name, type ``pkg/msg/Type``, offered QoS profiles (v9 dicts)."""

    name: str
    type: str
    offered_qos_profiles: tuple = ()
    message_count: int = 0


@dataclass
class PlaySource:
    """What :func:`load_source` read: the played topics, their messages in log-time order, and
    the start time of the whole input (rosbag2's ``starting_time``)."""

    path: str
    topics: list[TopicInfo]
    messages: list[PlayMessage]
    start_time_ns: int
    all_topics: list[str] = field(default_factory=list)


#: Entry-point group of loaders for inputs that are not bags, by file suffix (``csv = pkg.mod:fn``).
#: A loader is called ``fn(path, shown, wanted_topics, import_rate_hz) -> PlaySource`` and raises
#: an :class:`~arm_rostools.errors.InputFormatError` for a malformed file.
SOURCE_LOADERS_GROUP = "arm_rostools.play_sources"


def source_loader(suffix: str) -> Callable[..., PlaySource] | None:
    """The registered loader for files ending in ``.suffix`` (None: none installed)."""
    import importlib.metadata

    for ep in importlib.metadata.entry_points(group=SOURCE_LOADERS_GROUP):
        if ep.name == suffix.lower():
            return ep.load()
    return None


def load_source(path, topics: Sequence[str] | None = None,
                import_rate_hz: float = 1000.0) -> PlaySource:
    """Read what to play from a bag directory, a bare ``.mcap``, or a file a registered loader
    reads (:data:`SOURCE_LOADERS_GROUP`; arm_bringup registers collective-lever ``.csv`` logs).

    ``topics`` (None or empty: all) are checked against the input: an unknown topic raises
    :class:`arm_rostools.bags.errors.UnknownTopicError`. A missing or corrupt bag raises the
    bag library's :class:`BagError`; a malformed file of a loader an
    :class:`~arm_rostools.errors.InputFormatError`.
    """
    p = Path(path)
    if not p.exists():
        raise BagMissingError(path, "no such file or directory")
    wanted = list(dict.fromkeys(topics or []))
    if p.is_file() and p.suffix.lower() != ".mcap":
        loader = source_loader(p.suffix.lstrip("."))
        if loader is not None:
            return loader(p, str(path), wanted, import_rate_hz)
    return _load_bag(str(path), wanted)


def check_topics(path: str, wanted: list[str], known: list[str]) -> None:
    """Raise :class:`UnknownTopicError` for a wanted topic that is not among ``known``."""
    for topic in wanted:
        if topic not in known:
            raise UnknownTopicError(path, topic, sorted(known))


def _load_bag(path: str, wanted: list[str]) -> PlaySource:
    with BagReader(path) as reader:
        infos = {t.name: t for t in reader.topics}
        check_topics(path, wanted, list(infos))
        selected = wanted or list(infos)
        messages = [PlayMessage(m.topic, bytes(m.data), int(m.log_time_ns))
                    for m in reader.messages(topics=selected)]
        start = reader.start_ns  # the whole bag's start (rosbag2's starting_time)
    topics = [TopicInfo(name, infos[name].type,
                        tuple(bag_qos.parse_profiles(infos[name].offered_qos_profiles or [])),
                        int(infos[name].count)) for name in selected]
    messages.sort(key=lambda m: m.log_time_ns)  # stable: equal times keep the file order
    if start is None:
        start = messages[0].log_time_ns if messages else 0
    return PlaySource(path, topics, messages, int(start), list(infos))
