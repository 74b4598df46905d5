"""``reindex``: rebuild metadata.yaml from a bag's MCAP files, recovering files whose writer
was killed (like ``ros2 bag reindex``, plus the recovery rosbag2 leaves to ``mcap recover``).

A file without a valid footer/summary is rewritten as a complete, indexed MCAP holding every
message of every complete chunk (and the complete messages at the start of a cut-off
uncompressed chunk). The rewrite goes to a temporary file that replaces the original only
when finished; the original is kept as ``<file>.bak`` unless ``keep_backup=False``.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import metadata as meta_mod
from . import qos as qos_mod
from .errors import BagCorruptError, BagError, BagMissingError
from .mcap_io import McapFileWriter, footer_ok, scan


@dataclass
class FileReport:
    name: str
    status: str                 # "ok" (complete, untouched) or "recovered" (rewritten)
    messages: int
    chunks: int = 0
    problem: str = ""           # what was wrong before recovery
    lost_bytes: int = 0         # bytes after the last recovered record
    salvaged: int = 0           # messages taken from a cut-off chunk
    backup: str = ""


@dataclass
class ReindexReport:
    path: Path
    files: list[FileReport] = field(default_factory=list)
    message_count: int = 0
    metadata_path: Path | None = None

    def text(self) -> str:
        lines = [f"reindexed {self.path}: {self.message_count} messages in "
                 f"{len(self.files)} file(s)"]
        for f in self.files:
            line = f"  {f.name}: {f.status}, {f.messages} messages"
            if f.status == "recovered":
                line += (f" from {f.chunks} complete chunk(s)"
                         + (f" + {f.salvaged} from a cut-off chunk" if f.salvaged else "")
                         + f"; {f.lost_bytes} trailing bytes dropped ({f.problem})")
                if f.backup:
                    line += f"; original kept as {f.backup}"
            lines.append(line)
        if self.metadata_path:
            lines.append(f"  wrote {self.metadata_path}")
        return "\n".join(lines)


def _file_index(path: Path) -> tuple[int, str]:
    match = re.search(r"_(\d+)\.mcap$", path.name)
    return (int(match[1]) if match else 1 << 30, path.name)


@dataclass
class _FileData:
    name: str
    schemas: dict[int, Any]
    channels: dict[int, Any]
    counts: dict[int, int]
    stat: meta_mod.FileStat
    rosbag2: dict[str, Any] | None


def _read_complete(path: Path) -> _FileData | None:
    """Summary of a complete file, or None if it needs recovery."""
    from mcap.reader import make_reader
    ok, _ = footer_ok(path)
    if not ok:
        return None
    try:
        with open(path, "rb") as fh:
            reader = make_reader(fh)
            summary = reader.get_summary()
            if summary is None or summary.statistics is None:
                return None
            rosbag2 = None
            for record in reader.iter_metadata():
                if record.name == "rosbag2" and "serialized_metadata" in record.metadata:
                    try:
                        rosbag2 = meta_mod.parse(record.metadata["serialized_metadata"], path,
                                                 root=False)
                    except BagError:
                        rosbag2 = None
    except Exception:
        return None
    st = summary.statistics
    stat = meta_mod.FileStat(path.name, st.message_count,
                             st.message_start_time if st.message_count else None,
                             st.message_end_time if st.message_count else None)
    return _FileData(path.name, dict(summary.schemas), dict(summary.channels),
                     dict(st.channel_message_counts), stat, rosbag2)


def _recover(path: Path, keep_backup: bool, report: ReindexReport) -> _FileData:
    try:
        result = scan(path, salvage_partial=True)
    except OSError as exc:
        raise BagCorruptError(path, f"cannot read file: {exc.strerror}") from None
    if not result.has_header:
        raise BagCorruptError(path, f"cannot recover: {result.problem or 'no MCAP header'}")
    if result.profile != "ros2":
        raise BagCorruptError(path, f"cannot recover: MCAP profile '{result.profile}' is not "
                                    "ros2")
    missing = {cid for cid, *_ in result.messages} - set(result.channels)
    if missing:
        raise BagCorruptError(path, f"cannot recover: messages on undeclared channel(s) "
                                    f"{sorted(missing)}")
    tmp = path.with_name(f".{path.name}.recovering")
    if tmp.exists():
        tmp.unlink()
    writer = McapFileWriter(tmp, library=result.library or "unknown",
                            profile=result.profile or "ros2")
    try:
        for sid, schema in sorted(result.schemas.items()):
            writer.add_schema(schema.name, schema.encoding, schema.data, schema_id=sid)
        for cid, channel in sorted(result.channels.items()):
            schema_id = channel.schema_id if channel.schema_id in writer.schemas else 0
            writer.add_channel(channel.topic, channel.message_encoding, schema_id,
                               channel.metadata, channel_id=cid)
        stat = meta_mod.FileStat(path.name)
        counts: dict[int, int] = {}
        for cid, seq, log_time, pub_time, data in result.messages:
            writer.write_message(cid, log_time, pub_time, data, seq)
            stat.add(log_time)
            counts[cid] = counts.get(cid, 0) + 1
        data = _FileData(path.name, dict(result.schemas), dict(result.channels), counts, stat,
                         None)
        # the rosbag2 metadata record the killed writer never wrote
        topics = _topics([data])
        meta = meta_mod.build([stat], topics, None)
        writer.write_metadata("rosbag2", {"serialized_metadata": meta_mod.serialized(meta)})
        writer.finish()
    except BaseException:
        writer.abort()
        tmp.unlink(missing_ok=True)
        raise
    backup = ""
    if keep_backup:
        bak = path.with_name(path.name + ".bak")
        n = 1
        while bak.exists():
            bak = path.with_name(f"{path.name}.bak{n}")
            n += 1
        os.link(path, bak)
        backup = bak.name
    os.replace(tmp, path)
    end = result.end_of_data
    report.files.append(FileReport(path.name, "recovered", len(result.messages), result.chunks,
                                   result.problem, max(0, result.file_size - end),
                                   result.salvaged, backup))
    return data


def _topics(files: list[_FileData]) -> list[meta_mod.TopicStat]:
    topics: dict[str, meta_mod.TopicStat] = {}
    for f in files:
        for cid, channel in sorted(f.channels.items()):
            schema = f.schemas.get(channel.schema_id)
            stat = topics.get(channel.topic)
            if stat is None:
                try:
                    profiles = qos_mod.parse_profiles(channel.metadata.get("offered_qos_profiles"))
                except Exception:
                    profiles = []
                stat = topics[channel.topic] = meta_mod.TopicStat(
                    channel.topic, schema.name if schema else "", channel.message_encoding,
                    profiles, channel.metadata.get("topic_type_hash", ""), 0)
            stat.message_count += f.counts.get(cid, 0)
    return list(topics.values())


def reindex(path: str | os.PathLike, *, keep_backup: bool = True) -> ReindexReport:
    """Recover unfinished MCAP files of the bag at ``path`` and (for a directory) rewrite
    ``metadata.yaml`` from the files. A bare .mcap file is only recovered."""
    bag = Path(path)
    report = ReindexReport(bag)
    if bag.is_dir():
        mcaps = sorted((p for p in bag.glob("*.mcap") if p.is_file()), key=_file_index)
        if not mcaps:
            raise BagMissingError(bag, "no .mcap files to reindex")
    elif bag.is_file():
        mcaps = [bag]
    else:
        raise BagMissingError(bag, "no such bag (neither a bag directory nor an .mcap file)")
    files: list[_FileData] = []
    for mcap_path in mcaps:
        data = _read_complete(mcap_path)
        if data is None:
            data = _recover(mcap_path, keep_backup, report)
        else:
            report.files.append(FileReport(mcap_path.name, "ok", data.stat.message_count))
        files.append(data)
    report.message_count = sum(f.stat.message_count for f in files)
    if not bag.is_dir():
        return report
    custom: dict[str, str] | None = None
    old = bag / meta_mod.METADATA_FILE
    if old.exists():
        try:
            custom = meta_mod.load(bag).get("custom_data") or None
        except BagError:
            custom = None
    if custom is None:
        for f in files:
            if f.rosbag2 and f.rosbag2.get("custom_data"):
                custom = f.rosbag2["custom_data"]
                break
    meta = meta_mod.build([f.stat for f in files], _topics(files),
                          {str(k): str(v) for k, v in (custom or {}).items()})
    report.metadata_path = meta_mod.write(bag, meta)
    return report
