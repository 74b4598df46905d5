"""rosbag2 bag metadata: the ``metadata.yaml`` file and the MCAP ``rosbag2`` record.

We write version 9 (Jazzy). Field order and formatting follow
``YAML::convert<rosbag2_storage::BagMetadata>::encode`` as emitted by yaml-cpp; the MCAP
metadata record ``rosbag2`` holds the same map (without the ``rosbag2_bagfile_information``
root) under the key ``serialized_metadata`` (Humble and Iron wrote only ``ROS_DISTRO`` in that
record). We read versions 1-9, each with the fields its version wrote, because users replay
and inspect recordings of older distributions; :func:`review` says what each lacks.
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


#: Fields by the metadata version that introduced them (rosbag2_storage yaml.hpp /
#: metadata_io.cpp ``convert<BagMetadata>::decode``: read only ``if (version >= N)``).
BAG_FIELDS = {"compression_format": 3, "compression_mode": 3, "files": 5, "custom_data": 6,
              "ros_distro": 8}
TOPIC_FIELDS = {"offered_qos_profiles": 4, "type_description_hash": 7}
#: The rosbag2 release that first wrote each metadata version (bag_metadata.hpp history).
RELEASES = {4: "Foxy", 5: "Humble", 6: "rosbag2 0.17", 7: "Iron", 8: "rosbag2 0.24", 9: "Jazzy"}


def since(version: int) -> str:
    release = RELEASES.get(version)
    return f"version {version}" + (f", {release}" if release else "")


class Metadata(dict):
    """The parsed BagMetadata map (normalized: QoS as v9 profile dicts, absent older fields
    filled with their empty values) plus what :func:`review` found in the stored text:
    ``notes`` (fields the declared version did not write yet) and ``problems`` (what a
    rosbag2 of that version would not have written or could not read)."""

    notes: list[str]
    problems: list[str]

    @property
    def version(self) -> int:
        return int(self["version"])


def review(data: dict[str, Any], where: str = METADATA_FILE) -> tuple[list[str], list[str]]:
    """(notes, problems) of a raw BagMetadata map against the layout of its own version."""
    notes: list[str] = []
    problems: list[str] = []
    version = int(data["version"])
    for name, first in BAG_FIELDS.items():
        if name in data:
            continue
        if version < first:
            notes.append(f"{where} version {version} has no '{name}' (rosbag2 writes it "
                         f"since {since(first)})")
        else:
            problems.append(f"{where} version {version} lacks '{name}' (written since "
                            f"{since(first)})")
    topics = [item["topic_metadata"] for item in data.get("topics_with_message_count") or []]
    for name, first in TOPIC_FIELDS.items():
        lacking = [str(tm["name"]) for tm in topics if name not in tm]
        if not lacking:
            continue
        text = f"'{name}' for {len(lacking)} topic(s): {', '.join(lacking)}"
        if version < first:
            notes.append(f"{where} version {version} has no {text} (rosbag2 writes it since "
                         f"{since(first)})")
        else:
            problems.append(f"{where} version {version} lacks {text} (written since "
                            f"{since(first)})")
    forms: dict[str, list[str]] = {}
    for tm in topics:
        if "offered_qos_profiles" in tm:
            value = tm["offered_qos_profiles"]
            form = "text" if isinstance(value, str) else "list"
            if form == "text" and qos_mod.stored_form(value) == "none":
                form = "empty"
            forms.setdefault(form, []).append(str(tm["name"]))
    if version >= 9 and forms.get("text"):
        problems.append(f"{where} version {version} stores offered_qos_profiles as text (the "
                        f"form before version 9) for: {', '.join(forms['text'])}")
    if version < 9 and forms.get("list"):
        problems.append(f"{where} version {version} stores offered_qos_profiles as a list "
                        f"(the version 9 form) for: {', '.join(forms['list'])}")
    if version < 9 and forms.get("text"):
        notes.append(f"{where} version {version}: offered_qos_profiles are YAML text with "
                     f"integer policies (the form before {since(9)})")
    if forms.get("empty"):
        notes.append(f"{where}: no offered QoS recorded for {len(forms['empty'])} topic(s) "
                     f"({', '.join(forms['empty'])}); replay offers rosbag2's default")
    return notes, problems


def parse(text: str, source: str | os.PathLike, *, root: bool = True) -> Metadata:
    """Parse and check metadata YAML of any version 1-9 (each with the fields its version
    wrote, see :data:`BAG_FIELDS`); raises BagCorruptError if it cannot be used at all."""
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
        if not 1 <= version <= VERSION:
            raise BagCorruptError(source, f"metadata version {version} is not one of 1-{VERSION}")
        if data["storage_identifier"] != "mcap":
            raise BagCorruptError(source, f"storage '{data['storage_identifier']}' is not mcap")
        int(data["message_count"])
        int(data["duration"]["nanoseconds"])
        int(data["starting_time"]["nanoseconds_since_epoch"])
        if not isinstance(data["relative_file_paths"], list) or not data["relative_file_paths"]:
            raise BagCorruptError(source, "metadata lists no files")
        topics = data["topics_with_message_count"] or []
        if not isinstance(topics, list):
            raise BagCorruptError(source, "topics_with_message_count is not a list")
        data["topics_with_message_count"] = topics
        notes, problems = review(data, Path(str(source)).name)
        for item in topics:
            tm = item["topic_metadata"]
            str(tm["name"]), str(tm["type"])
            int(item["message_count"])
            tm["offered_qos_profiles"] = qos_mod.parse_profiles(tm.get("offered_qos_profiles"))
            tm["type_description_hash"] = str(tm.get("type_description_hash") or "")
            tm.setdefault("serialization_format", "cdr")
        for name in ("compression_format", "compression_mode", "ros_distro"):
            data[name] = str(data.get(name) or "")
        data["files"] = list(data.get("files") or [])
        data["custom_data"] = dict(data.get("custom_data") or {})
    except BagCorruptError:
        raise
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise BagCorruptError(source, f"metadata field missing or invalid: {exc}") from None
    out = Metadata(data)
    out.notes, out.problems = notes, problems
    return out


def load(bag_dir: str | os.PathLike) -> Metadata:
    path = Path(bag_dir) / METADATA_FILE
    if not path.is_file():
        if not any(Path(bag_dir).glob("*.mcap")):
            # nothing a recorder wrote: reindex would find nothing to recover
            raise BagMissingError(Path(bag_dir), "not a bag (no metadata.yaml and no .mcap "
                                                 "file)")
        raise BagMissingError(path, "no metadata.yaml (if the recorder was killed, run "
                                    f"`arm bag reindex {bag_dir}`)")
    try:
        text = path.read_text("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise BagCorruptError(path, f"cannot read metadata: {exc}") from None
    return parse(text, path)
