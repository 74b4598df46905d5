"""rosbag2 bag metadata (version 9): the ``metadata.yaml`` file and the MCAP ``rosbag2`` record.

Field order and formatting follow ``YAML::convert<rosbag2_storage::BagMetadata>::encode`` as
emitted by yaml-cpp; the MCAP metadata record ``rosbag2`` holds the same map (without the
``rosbag2_bagfile_information`` root) under the key ``serialized_metadata``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import qos as qos_mod
from . import yamlfmt
from .errors import BagCorruptError, BagMissingError

VERSION = 9
ROS_DISTRO = "jazzy"
METADATA_FILE = "metadata.yaml"
ROOT_KEY = "rosbag2_bagfile_information"
#: starting_time of a bag without messages (rosbag2 starts from time_point(nanoseconds::max())).
NO_START = 2**63 - 1


@dataclass
class TopicStat:
    name: str
    type: str
    serialization_format: str = "cdr"
    offered_qos_profiles: list[dict[str, Any]] = field(default_factory=list)
    type_description_hash: str = ""
    message_count: int = 0


@dataclass
class FileStat:
    path: str
    message_count: int = 0
    start: int | None = None   # first log time (ns)
    end: int | None = None     # last log time (ns)

    def add(self, log_time: int) -> None:
        self.message_count += 1
        if self.start is None or log_time < self.start:
            self.start = log_time
        if self.end is None or log_time > self.end:
            self.end = log_time


def _span(start: int | None, end: int | None) -> tuple[int, int]:
    if start is None or end is None:
        return NO_START, 0
    return start, end - start


def build(files: list[FileStat], topics: list[TopicStat], custom_data: dict[str, str] | None,
          *, compression_format: str = "", compression_mode: str = "",
          ros_distro: str = ROS_DISTRO) -> dict[str, Any]:
    """The BagMetadata map, in rosbag2's field order."""
    starts = [f.start for f in files if f.start is not None]
    ends = [f.end for f in files if f.end is not None]
    start, duration = _span(min(starts) if starts else None, max(ends) if ends else None)
    file_entries = []
    for f in files:
        f_start, f_duration = _span(f.start, f.end)
        file_entries.append({"path": f.path, "starting_time": {"nanoseconds_since_epoch": f_start},
                             "duration": {"nanoseconds": f_duration},
                             "message_count": f.message_count})
    return {
        "version": VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(f.message_count for f in files),
        "topics_with_message_count": [
            {"topic_metadata": {"name": t.name, "type": t.type,
                                "serialization_format": t.serialization_format,
                                "offered_qos_profiles": [qos_mod.normalize(p)
                                                         for p in t.offered_qos_profiles],
                                "type_description_hash": t.type_description_hash},
             "message_count": t.message_count}
            for t in topics],
        "compression_format": compression_format,
        "compression_mode": compression_mode,
        "relative_file_paths": [f.path for f in files],
        "files": file_entries,
        "custom_data": dict(custom_data or {}),
        "ros_distro": ros_distro,
    }


def serialized(meta: dict[str, Any]) -> str:
    """Text of the MCAP ``rosbag2`` metadata record's ``serialized_metadata`` value."""
    return yamlfmt.dump(meta)


def file_text(meta: dict[str, Any]) -> str:
    """Text of ``metadata.yaml`` (yaml-cpp writes no trailing newline; neither do we)."""
    return yamlfmt.dump({ROOT_KEY: meta})


def write(bag_dir: str | os.PathLike, meta: dict[str, Any]) -> Path:
    """Write ``metadata.yaml`` atomically (temporary file, fsync, rename)."""
    target = Path(bag_dir) / METADATA_FILE
    tmp = target.with_name(f".{METADATA_FILE}.tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(file_text(meta))
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, target)
    return target


def parse(text: str, source: str | os.PathLike, *, root: bool = True) -> dict[str, Any]:
    """Parse and check metadata YAML (any version 1-9); raises BagCorruptError."""
    import yaml
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise BagCorruptError(source, f"metadata is not valid YAML{where}") from None
    if root:
        if not isinstance(data, dict) or ROOT_KEY not in data:
            raise BagCorruptError(source, f"metadata has no '{ROOT_KEY}' map")
        data = data[ROOT_KEY]
    if not isinstance(data, dict):
        raise BagCorruptError(source, "metadata is not a map")
    try:
        version = int(data["version"])
        if version > VERSION:
            raise BagCorruptError(source, f"metadata version {version} is newer than {VERSION}")
        if data["storage_identifier"] != "mcap":
            raise BagCorruptError(source, f"storage '{data['storage_identifier']}' is not mcap")
        int(data["message_count"])
        int(data["duration"]["nanoseconds"])
        int(data["starting_time"]["nanoseconds_since_epoch"])
        if not isinstance(data["relative_file_paths"], list) or not data["relative_file_paths"]:
            raise BagCorruptError(source, "metadata lists no files")
        topics = data["topics_with_message_count"] or []
        for item in topics:
            tm = item["topic_metadata"]
            str(tm["name"]), str(tm["type"])
            int(item["message_count"])
            tm["offered_qos_profiles"] = qos_mod.parse_profiles(tm.get("offered_qos_profiles"))
        data["topics_with_message_count"] = topics
    except BagCorruptError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        raise BagCorruptError(source, f"metadata field missing or invalid: {exc}") from None
    return data


def load(bag_dir: str | os.PathLike) -> dict[str, Any]:
    path = Path(bag_dir) / METADATA_FILE
    if not path.is_file():
        raise BagMissingError(path, "no metadata.yaml (if the recorder was killed, run "
                                    f"`arm bag reindex {bag_dir}`)")
    try:
        text = path.read_text("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise BagCorruptError(path, f"cannot read metadata: {exc}") from None
    return parse(text, path)
