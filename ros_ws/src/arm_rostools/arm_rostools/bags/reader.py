"""BagReader: read a rosbag2 MCAP bag directory (with metadata.yaml) or a bare .mcap file, as
written by our BagWriter or by rosbag2 of Humble, Iron or Jazzy (metadata versions 4-9, split
bags, service-event topics, types not installed here: :meth:`BagReader.decode`)."""

from __future__ import annotations

import heapq
import os
import struct
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path, PurePath
from typing import Any, NamedTuple

from . import decode as decode_mod
from . import metadata as meta_mod
from . import qos as qos_mod
from .errors import (
    BagCorruptError,
    BagDecodeError,
    BagError,
    BagMissingError,
    BagTruncatedError,
    UnknownTopicError,
)
from .mcap_io import footer_ok


@dataclass
class TopicInfo:
    name: str
    type: str
    serialization_format: str = "cdr"
    offered_qos_profiles: list[dict[str, Any]] = field(default_factory=list)
    type_hash: str = ""
    count: int = 0

    @property
    def qos(self) -> str:
        """The offered QoS profiles as v9 YAML text (as stored in the MCAP channel)."""
        return qos_mod.dump_profiles(self.offered_qos_profiles)


class BagMessage(NamedTuple):
    topic: str
    type_name: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int


@dataclass
class _File:
    path: Path
    summary: Any
    header: Any
    rosbag2_metadata: dict[str, Any] | None
    #: ``ROS_DISTRO`` of the ``rosbag2`` metadata record (what Humble and Iron wrote there)
    ros_distro: str = ""
    #: whether any ``rosbag2`` record has ``serialized_metadata`` (rosbag2 writes it since 0.24)
    has_serialized_metadata: bool = False


def _open_mcap(path: Path, bag: Path) -> _File:
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    if not path.is_file():
        raise BagMissingError(path, "bag file does not exist" if path != bag else
                              "no such bag (neither a bag directory nor an .mcap file)")
    try:
        ok, problem = footer_ok(path)
    except OSError as exc:
        raise BagCorruptError(path, f"cannot read file: {exc.strerror}") from None
    if not ok:
        if problem.startswith("truncated"):
            raise BagTruncatedError(path, f"{problem}; recover it with `arm bag reindex {bag}`")
        raise BagCorruptError(path, problem)
    try:
        with open(path, "rb") as fh:
            reader = make_reader(fh)
            header = reader.get_header()
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                raise BagCorruptError(path, "MCAP file has no summary/statistics; run "
                                            f"`arm bag reindex {bag}`")
            serialized, distro = None, ""
            for record in reader.iter_metadata():
                # rosbag2 >= 0.24 writes one record at open and one at close: the last wins
                if record.name == "rosbag2":
                    serialized = record.metadata.get("serialized_metadata", serialized)
                    distro = record.metadata.get("ROS_DISTRO", distro)
            rosbag2 = None
            if serialized:
                rosbag2 = meta_mod.parse(serialized, f"{path} (rosbag2 metadata record)",
                                         root=False)
    except BagError:
        raise
    except (McapError, struct.error, ValueError, EOFError, UnicodeDecodeError) as exc:
        raise BagCorruptError(path, f"unreadable MCAP file: {type(exc).__name__}: {exc}") from None
    if header.profile != "ros2":
        raise BagCorruptError(path, f"MCAP profile is '{header.profile}', not 'ros2'")
    return _File(path, summary, header, rosbag2, str(distro or ""), serialized is not None)


def _file_paths(bag: Path, meta: dict[str, Any]) -> list[Path]:
    """The bag's files as rosbag2_cpp ``resolve_relative_paths`` resolves them: relative to the
    bag directory, or (version < 4) to its parent, the paths then starting with the bag's
    folder name. A bag folder renamed since falls back to the bare file name."""
    base = bag.parent if meta.version < 4 else bag
    out = []
    for entry in meta["relative_file_paths"]:
        candidate = Path(entry) if Path(entry).is_absolute() else base / entry
        if not candidate.exists() and (bag / PurePath(entry).name).exists():
            candidate = bag / PurePath(entry).name
        out.append(candidate)
    return out


class BagReader:
    """Open ``path``: a bag directory (metadata.yaml + .mcap files) or one .mcap file.

    ``topics``: list of :class:`TopicInfo`; ``messages(topics=None)`` yields
    :class:`BagMessage` tuples ``(topic, type_name, data, log_time_ns, publish_time_ns)`` in
    log-time order across all files. Errors are :class:`BagError` subclasses.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        if self.path.is_dir():
            self.metadata = meta_mod.load(self.path)
            mode = self.metadata["compression_mode"]
            if mode.lower() in ("file", "message"):
                codec = self.metadata["compression_format"]
                raise BagCorruptError(self.path / meta_mod.METADATA_FILE,
                                      f"{mode}-compressed bag ({codec}) is not supported: "
                                      "decompress the files and remove compression_mode/"
                                      "compression_format from metadata.yaml")
            self._files = [_open_mcap(p, self.path) for p in _file_paths(self.path,
                                                                         self.metadata)]
        elif self.path.exists():
            self._files = [_open_mcap(self.path, self.path)]
            self.metadata = self._files[0].rosbag2_metadata
        else:
            raise BagMissingError(self.path, "no such bag (neither a bag directory nor an "
                                             ".mcap file)")
        self.topics = self._collect_topics()
        self._by_name = {t.name: t for t in self.topics}
        self._decoders: decode_mod.Decoders | None = None
        self._schemas: dict[str, tuple[str, bytes]] = {}

    # -- topics ------------------------------------------------------------------------------
    def _channel_topics(self) -> dict[str, TopicInfo]:
        out: dict[str, TopicInfo] = {}
        for f in self._files:
            summary = f.summary
            counts = summary.statistics.channel_message_counts
            for cid, channel in summary.channels.items():
                schema = summary.schemas.get(channel.schema_id)
                if schema is None:
                    raise BagCorruptError(f.path, f"channel '{channel.topic}' has no schema")
                info = out.get(channel.topic)
                if info is None:
                    try:
                        profiles = qos_mod.parse_profiles(
                            channel.metadata.get("offered_qos_profiles", ""))
                    except Exception as exc:
                        raise BagCorruptError(f.path, f"channel '{channel.topic}' has invalid "
                                                      f"offered_qos_profiles: {exc}") from None
                    info = out[channel.topic] = TopicInfo(
                        channel.topic, schema.name, channel.message_encoding, profiles,
                        channel.metadata.get("topic_type_hash", ""), 0)
                info.count += counts.get(cid, 0)
        return out

    def _collect_topics(self) -> list[TopicInfo]:
        from_channels = self._channel_topics()
        if self.metadata is None or not self.path.is_dir():
            return list(from_channels.values())
        topics = []
        for item in self.metadata["topics_with_message_count"]:
            tm = item["topic_metadata"]
            topics.append(TopicInfo(tm["name"], tm["type"], tm.get("serialization_format", "cdr"),
                                    tm["offered_qos_profiles"],
                                    tm.get("type_description_hash", "") or "",
                                    int(item["message_count"])))
        known = {t.name for t in topics}
        topics.extend(t for name, t in from_channels.items() if name not in known)
        return topics

    def topic(self, name: str) -> TopicInfo:
        try:
            return self._by_name[name]
        except KeyError:
            raise UnknownTopicError(self.path, name, list(self._by_name)) from None

    # -- summary -----------------------------------------------------------------------------
    @property
    def files(self) -> list[Path]:
        return [f.path for f in self._files]

    @property
    def message_count(self) -> int:
        return sum(f.summary.statistics.message_count for f in self._files)

    @property
    def start_ns(self) -> int | None:
        starts = [f.summary.statistics.message_start_time for f in self._files
                  if f.summary.statistics.message_count]
        return min(starts) if starts else None

    @property
    def end_ns(self) -> int | None:
        ends = [f.summary.statistics.message_end_time for f in self._files
                if f.summary.statistics.message_count]
        return max(ends) if ends else None

    @property
    def duration_ns(self) -> int:
        return (self.end_ns - self.start_ns) if self.message_count else 0

    @property
    def custom_metadata(self) -> dict[str, str]:
        if self.metadata is None:
            return {}
        return {str(k): str(v) for k, v in (self.metadata.get("custom_data") or {}).items()}

    @property
    def ros_distro(self) -> str:
        """metadata ``ros_distro`` (version 8+), else the MCAP record's ``ROS_DISTRO``, as
        rosbag2's MCAP plugin reads it."""
        distro = str((self.metadata or {}).get("ros_distro", "") or "")
        return distro or next((f.ros_distro for f in self._files if f.ros_distro), "")

    @property
    def size_bytes(self) -> int:
        return sum(p.stat().st_size for p in self.files)

    @property
    def libraries(self) -> list[str]:
        return [f.header.library for f in self._files]

    def file_statistics(self) -> list[tuple[Path, Any]]:
        return [(f.path, f.summary.statistics) for f in self._files]

    def schemas(self) -> dict[str, tuple[str, bytes]]:
        """type name -> (schema encoding, schema data) over all files."""
        out: dict[str, tuple[str, bytes]] = {}
        for f in self._files:
            for schema in f.summary.schemas.values():
                if schema.name not in out or (not out[schema.name][1] and schema.data):
                    out[schema.name] = (schema.encoding, schema.data)
        return out

    def decode(self, message: BagMessage) -> Any:
        """The message decoded with the definition in the bag (or, where the bag has none,
        the one installed here), as an object with the message's fields as attributes.
        Raises :class:`BagDecodeError`."""
        if self._decoders is None:
            self._decoders = decode_mod.Decoders()
            self._schemas = self.schemas()
        encoding, data = self._schemas.get(message.type_name, ("", b""))
        try:
            decoder, _ = self._decoders.get(message.type_name, encoding, data)
            return decoder(message.data)
        except Exception as exc:  # DefinitionUnavailable, parser and CDR errors
            raise BagDecodeError(self.path, f"message on '{message.topic}' at "
                                 f"{message.log_time_ns} does not decode as "
                                 f"{message.type_name}: {exc}") from None

    # -- messages ----------------------------------------------------------------------------
    def _iter_file(self, f: _File, topics: list[str] | None,
                   start_ns: int | None, end_ns: int | None,
                   ordered: bool = True) -> Iterator[BagMessage]:
        from mcap.exceptions import McapError
        from mcap.reader import make_reader
        try:
            with open(f.path, "rb") as fh:
                reader = make_reader(fh)
                for schema, channel, message in reader.iter_messages(
                        topics=topics, start_time=start_ns,
                        end_time=None if end_ns is None else end_ns + 1,
                        log_time_order=ordered):
                    yield BagMessage(channel.topic, schema.name if schema else "", message.data,
                                     message.log_time, message.publish_time)
        except (McapError, struct.error, ValueError, EOFError) as exc:
            raise BagCorruptError(f.path, f"unreadable MCAP data: {type(exc).__name__}: {exc}"
                                  ) from None

    def messages(self, topics: Iterable[str] | None = None, *, start_ns: int | None = None,
                 end_ns: int | None = None, ordered: bool = True) -> Iterator[BagMessage]:
        """Messages in log-time order (ties: file order). ``topics``: names to keep (an
        unknown name raises :class:`UnknownTopicError`); ``start_ns``/``end_ns``: inclusive
        log-time bounds. ``ordered=False``: in file order instead, several times faster on
        a bag whose chunks overlap in time (a live recording's do), for readers that do not
        need the order (statistics keyed by stamp)."""
        wanted = None
        if topics is not None:
            wanted = list(topics)
            for name in wanted:
                self.topic(name)
        iters = [self._iter_file(f, wanted, start_ns, end_ns, ordered) for f in self._files]
        if not ordered:
            for it in iters:
                yield from it
            return
        if len(iters) == 1:
            yield from iters[0]
        else:
            yield from heapq.merge(*iters, key=lambda m: m.log_time_ns)

    def info(self) -> str:
        from .info import format_info
        return format_info(self)

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, *exc) -> None:
        pass
