"""BagWriter: a rosbag2 (Jazzy, MCAP storage) bag directory, written like ``ros2 bag record``."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import metadata as meta_mod
from . import qos as qos_mod
from . import schema as schema_mod
from .errors import BagError, BagExistsError, UnknownTopicError
from .mcap_io import DEFAULT_CHUNK_SIZE, McapFileWriter

__version__ = "0.1.0"
#: MCAP header ``library``. rosbag2 writes libmcap's own string ("libmcap <version>"); we name
#: ourselves instead of impersonating libmcap (no reader interprets this field).
LIBRARY = f"arm_rostools.bags {__version__} (rosbag2_storage_mcap layout, jazzy)"
#: rosbag2_storage_mcap's minimum split size (MCAPStorage::get_minimum_split_file_size)
MIN_SPLIT_SIZE = 1024


@dataclass
class _Topic:
    stat: meta_mod.TopicStat
    schema_encoding: str
    schema_text: str
    qos_text: str
    channel_id: int = 0


class BagWriter:
    """Write a rosbag2 bag directory ``path_dir`` holding ``<name>_0.mcap`` (and ``_1``... when
    split) and, on :meth:`close`, ``metadata.yaml``.

    ``chunk_size``: bytes per MCAP chunk (libmcap's 768 KiB by default); each complete chunk
    goes to disk at once. ``split_duration_s``/``split_size_bytes``: start a new file before a
    message whose log time is more than that after the file's first message, or once the file
    (with its open chunk) has reached that size, as rosbag2's ``--max-bag-duration/size``.
    """

    def __init__(self, path_dir: str | os.PathLike, *, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 custom_metadata: dict[str, str] | None = None,
                 split_duration_s: float | None = None, split_size_bytes: int | None = None,
                 compression: str = "", ros_distro: str = meta_mod.ROS_DISTRO,
                 library: str = LIBRARY) -> None:
        self.path = Path(path_dir)
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            raise BagExistsError(self.path, "output bag directory already exists and is not empty")
        if split_size_bytes is not None and split_size_bytes and split_size_bytes < MIN_SPLIT_SIZE:
            raise BagError(self.path, f"split size {split_size_bytes} B is below the minimum "
                                      f"{MIN_SPLIT_SIZE} B")
        if split_duration_s is not None and split_duration_s < 0:
            raise BagError(self.path, f"split duration {split_duration_s} s is negative")
        if chunk_size <= 0:
            raise BagError(self.path, f"chunk size {chunk_size} is not positive")
        custom = {}
        for key, value in (custom_metadata or {}).items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise BagError(self.path, f"custom metadata must map str to str: {key!r}")
            custom[key] = value
        self.custom_metadata = custom
        self.chunk_size = int(chunk_size)
        self.compression = compression
        self.ros_distro = ros_distro
        self.library = library
        self._split_ns = int(split_duration_s * 1e9) if split_duration_s else 0
        self._split_size = int(split_size_bytes) if split_size_bytes else 0
        self.path.mkdir(parents=True, exist_ok=True)
        self._topics: dict[str, _Topic] = {}
        self._files: list[meta_mod.FileStat] = []
        self._mcap: McapFileWriter | None = None
        self._schema_ids: dict[str, int] = {}
        self._closed = False
        self.metadata: dict[str, Any] | None = None
        self._open_next_file()

    # -- files -------------------------------------------------------------------------------
    def _open_next_file(self) -> None:
        name = f"{self.path.name}_{len(self._files)}.mcap"
        try:
            self._mcap = McapFileWriter(self.path / name, library=self.library,
                                        chunk_size=self.chunk_size, compression=self.compression)
        except FileExistsError:
            raise BagExistsError(self.path / name, "bag file already exists") from None
        except OSError as exc:
            raise BagError(self.path / name, f"cannot create bag file: {exc.strerror}") from None
        self._files.append(meta_mod.FileStat(name))
        self._schema_ids = {}
        for topic in self._topics.values():
            self._register(topic)

    def _register(self, topic: _Topic) -> None:
        assert self._mcap is not None
        type_name = topic.stat.type
        schema_id = self._schema_ids.get(type_name)
        if schema_id is None:
            schema_id = self._mcap.add_schema(type_name, topic.schema_encoding,
                                              topic.schema_text.encode("utf-8"))
            self._schema_ids[type_name] = schema_id
        topic.channel_id = self._mcap.add_channel(
            topic.stat.name, topic.stat.serialization_format, schema_id,
            {"offered_qos_profiles": topic.qos_text,
             "topic_type_hash": topic.stat.type_description_hash})

    def _metadata(self) -> dict[str, Any]:
        return meta_mod.build(self._files, [t.stat for t in self._topics.values()],
                              self.custom_metadata, ros_distro=self.ros_distro)

    def _finish_file(self) -> None:
        assert self._mcap is not None
        self._mcap.write_metadata("rosbag2", {"serialized_metadata":
                                              meta_mod.serialized(self._metadata())})
        self._mcap.finish()
        self._mcap = None

    # -- API ---------------------------------------------------------------------------------
    def add_topic(self, name: str, type_name: str, offered_qos_profiles: str | list | None = None,
                  type_hash: str | None = None, *, serialization_format: str = "cdr",
                  message_definition: tuple[str, str] | None = None,
                  allow_missing_definition: bool = False) -> meta_mod.TopicStat:
        """Declare a topic. ``offered_qos_profiles``: v9 YAML text (or a list of profile dicts,
        see :mod:`.qos`); ``type_hash``: ``RIHS01_...`` (None: from the type's description
        JSON); ``message_definition``: (encoding, text), by default built like rosbag2 from
        the .msg files. Declaring the same topic twice with the same type is a no-op."""
        self._check_open()
        if not isinstance(name, str) or not name:
            raise BagError(self.path, f"invalid topic name {name!r}")
        if name in self._topics:
            existing = self._topics[name]
            if existing.stat.type != type_name:
                raise BagError(self.path, f"topic '{name}' already declared with type "
                                          f"'{existing.stat.type}', not '{type_name}'")
            return existing.stat
        try:
            schema_mod.split_type_name(type_name)
        except ValueError as exc:
            raise BagError(self.path, str(exc)) from None
        if message_definition is None:
            try:
                message_definition = schema_mod.message_definition(type_name)
            except schema_mod.DefinitionNotFound as exc:
                if not allow_missing_definition:
                    raise BagError(self.path, f"no message definition for '{exc}' under "
                                              f"{', '.join(map(str, schema_mod.share_dirs()))}"
                                   ) from None
                message_definition = ("unknown", "")
        try:
            if isinstance(offered_qos_profiles, str):
                profiles = qos_mod.parse_profiles(offered_qos_profiles)
            else:
                profiles = [qos_mod.normalize(p) for p in (offered_qos_profiles or [])]
        except Exception as exc:  # yaml or shape errors
            raise BagError(self.path, f"invalid offered_qos_profiles for '{name}': {exc}") from None
        if type_hash is None:
            type_hash = schema_mod.type_hash(type_name)
        stat = meta_mod.TopicStat(name, type_name, serialization_format, profiles, type_hash, 0)
        topic = _Topic(stat, message_definition[0], message_definition[1],
                       qos_mod.dump_profiles(profiles))
        self._topics[name] = topic
        self._register(topic)
        return stat

    def write(self, topic: str, data: bytes | bytearray | memoryview, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """Append one serialized (CDR) message. ``publish_time_ns`` None or 0: log time."""
        entry = self._topics.get(topic)
        if entry is None:
            self._check_open()
            raise UnknownTopicError(self.path, topic, list(self._topics))
        mcap = self._mcap
        if mcap is None:
            self._check_open()
        current = self._files[-1]
        if current.message_count and (
                (self._split_ns and log_time_ns - current.start > self._split_ns)
                or (self._split_size and mcap.size >= self._split_size)):
            self._finish_file()
            self._open_next_file()
            mcap = self._mcap
            current = self._files[-1]
        if log_time_ns < 0:
            raise BagError(self.path, f"negative log time {log_time_ns} on '{topic}'")
        mcap.write_message(entry.channel_id, log_time_ns, publish_time_ns or log_time_ns, data)
        current.add(log_time_ns)
        entry.stat.message_count += 1

    def flush(self) -> None:
        """Write the open chunk to disk now (it becomes recoverable after a crash)."""
        self._check_open()
        self._mcap.flush_chunk()

    def close(self) -> dict[str, Any]:
        """Finish the current file (rosbag2 metadata record, summary, footer) and write
        ``metadata.yaml``. Returns the bag metadata map. Idempotent."""
        if self._closed:
            return self.metadata
        self._finish_file()
        self.metadata = self._metadata()
        meta_mod.write(self.path, self.metadata)
        self._closed = True
        return self.metadata

    def _check_open(self) -> None:
        if self._closed:
            raise BagError(self.path, "bag writer is closed")

    # -- info --------------------------------------------------------------------------------
    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self._files)

    @property
    def topic_counts(self) -> dict[str, int]:
        return {name: t.stat.message_count for name, t in self._topics.items()}

    @property
    def files(self) -> list[Path]:
        return [self.path / f.path for f in self._files]

    @property
    def topics(self) -> list[str]:
        return list(self._topics)

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


