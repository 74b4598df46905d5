"""``verify``: check a bag end to end — metadata.yaml against the MCAP Statistics, schemas
present and parseable, channel metadata, and every message decodable (mcap_ros2's decoder,
:mod:`.decode`).

A bag is judged against the layout of the rosbag2 version that wrote it (Humble, Iron, Jazzy:
metadata versions 4-9): what that version simply did not write yet (``topic_type_hash``,
``files``, ``ros_distro``, v9 QoS, a schema for service events ...) is a *note*; what no
rosbag2 writes (counts that disagree with the messages, a log time outside the Statistics
range, an encoding other than cdr, a version-9 file without ``files``) is a *problem*.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from . import decode as decode_mod
from . import qos as qos_mod
from .reader import BagReader


@dataclass
class VerifyReport:
    path: Path
    messages: int = 0
    decoded: int = 0
    topics: dict[str, int] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    #: what the writing rosbag2 version did not write, or what was read another way (not
    #: failures)
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    def text(self) -> str:
        head = (f"{self.path}: {'OK' if self.ok else 'FAILED'}: {self.decoded}/{self.messages} "
                f"messages decoded on {len(self.topics)} topic(s)")
        lines = [head] + [f"  {name}: {count}" for name, count in self.topics.items()]
        lines += [f"  note: {n}" for n in self.notes]
        lines += [f"  problem: {p}" for p in self.problems]
        return "\n".join(lines)


def _count(names: list[str]) -> int:
    return len(set(names))


def _listing(names: list[str], limit: int = 8) -> str:
    names = list(dict.fromkeys(names))
    more = f", ... ({len(names) - limit} more)" if len(names) > limit else ""
    return ", ".join(names[:limit]) + more


def verify(path: str | os.PathLike, *, max_problems: int = 50) -> VerifyReport:
    """Verify the bag at ``path`` (directory or .mcap). A bag that cannot be opened raises a
    :class:`~.errors.BagError`; everything else found wrong is listed in the report."""
    from mcap.reader import make_reader

    bag = BagReader(path)
    report = VerifyReport(Path(path))
    problems, notes = report.problems, report.notes

    def problem(text: str) -> None:
        if len(problems) < max_problems:
            problems.append(text)

    # channels without a metadata key, per key: topic names (one note for the whole bag)
    lacking: dict[str, list[str]] = {"topic_type_hash": [], "offered_qos_profiles": []}
    old_qos: list[str] = []
    no_record: list[str] = []
    stats_total = bag.message_count
    stats_topics: dict[str, int] = {}
    for f in bag._files:  # noqa: SLF001 - same package
        summary = f.summary
        if not f.has_serialized_metadata:
            no_record.append(f.path.name)
        for cid, channel in summary.channels.items():
            stats_topics[channel.topic] = (stats_topics.get(channel.topic, 0)
                                           + summary.statistics.channel_message_counts.get(cid, 0))
            schema = summary.schemas.get(channel.schema_id)
            name = f"{f.path.name} channel '{channel.topic}'"
            if channel.message_encoding != "cdr":
                problem(f"{name}: message encoding '{channel.message_encoding}', not cdr")
            for key, missing in lacking.items():
                if key not in channel.metadata:
                    missing.append(channel.topic)
            if qos_mod.stored_form(channel.metadata.get("offered_qos_profiles")) == "v4-v8":
                old_qos.append(channel.topic)
            type_hash = channel.metadata.get("topic_type_hash", "")
            if type_hash and not type_hash.startswith("RIHS01_"):
                problem(f"{name}: topic_type_hash is not RIHS01_...")
            if schema is None:
                problem(f"{name}: schema {channel.schema_id} missing")
        if not summary.chunk_indexes and summary.statistics.message_count:
            problem(f"{f.path.name}: not chunked/indexed (no chunk indexes)")
    if lacking["topic_type_hash"]:
        notes.append(f"no topic_type_hash on the channels of {_count(lacking['topic_type_hash'])} "
                     f"topic(s) (rosbag2 writes it since Iron): "
                     f"{_listing(lacking['topic_type_hash'])}")
    if lacking["offered_qos_profiles"]:
        notes.append(f"no offered_qos_profiles on channel(s) "
                     f"{_listing(lacking['offered_qos_profiles'])}: replay offers the default")
    if old_qos:
        notes.append(f"channel offered_qos_profiles with integer policies (rosbag2 before "
                     f"Jazzy) for {_count(old_qos)} topic(s): {_listing(old_qos)}")
    if no_record:
        notes.append(f"no rosbag2 serialized_metadata record in {_listing(no_record)} "
                     f"(rosbag2 writes it since 0.24/Jazzy)")
    if bag.metadata is not None and Path(path).is_dir():
        meta = bag.metadata
        notes.extend(getattr(meta, "notes", []))
        for text in getattr(meta, "problems", []):
            problem(text)
        if int(meta["message_count"]) != stats_total:
            problem(f"metadata.yaml message_count {meta['message_count']} != MCAP statistics "
                    f"{stats_total}")
        for item in meta["topics_with_message_count"]:
            name = item["topic_metadata"]["name"]
            if int(item["message_count"]) != stats_topics.get(name, 0):
                problem(f"metadata.yaml count of '{name}' {item['message_count']} != MCAP "
                        f"statistics {stats_topics.get(name, 0)}")
        listed = {item["topic_metadata"]["name"] for item in meta["topics_with_message_count"]}
        for name in stats_topics:
            if name not in listed:
                problem(f"topic '{name}' is in the MCAP files but not in metadata.yaml")
        for entry, (_f_path, st) in zip(meta.get("files") or [], bag.file_statistics()):
            if int(entry["message_count"]) != st.message_count:
                problem(f"metadata.yaml files entry {entry['path']} count "
                        f"{entry['message_count']} != MCAP statistics {st.message_count}")
    decoders = decode_mod.Decoders()
    counts: dict[str, int] = {}
    from_installed: dict[str, list[str]] = {}   # type -> topics decoded with local definitions
    undecodable: dict[tuple[str, str], list] = {}  # (topic, reason) -> [count]
    for f in bag._files:  # noqa: SLF001
        st = f.summary.statistics
        with open(f.path, "rb") as fh:
            reader = make_reader(fh)
            try:
                for schema, channel, message in reader.iter_messages(log_time_order=False):
                    report.messages += 1
                    counts[channel.topic] = counts.get(channel.topic, 0) + 1
                    # publish_time 0 beside a non-zero log time means the source time was never
                    # set; batch and imported bags stamp both with sample time, which starts
                    # at 0 s for a log that starts at 0 s.
                    if message.publish_time == 0 and message.log_time != 0:
                        problem(f"{f.path.name}: message on '{channel.topic}' at "
                                f"{message.log_time} has publish_time 0")
                    if not st.message_start_time <= message.log_time <= st.message_end_time:
                        problem(f"{f.path.name}: log time {message.log_time} outside the "
                                f"statistics range")
                    if schema is None or channel.message_encoding != "cdr":
                        continue  # reported per channel above
                    try:
                        decoder, source = decoders.get(schema.name, schema.encoding, schema.data)
                    except decode_mod.DefinitionUnavailable as exc:
                        undecodable.setdefault((channel.topic, str(exc)), [0])[0] += 1
                        continue
                    except ValueError as exc:
                        problem(f"{f.path.name} channel '{channel.topic}': {exc}")
                        continue
                    if source == "installed":
                        from_installed.setdefault(schema.name, []).append(channel.topic)
                    try:
                        decoder(message.data)
                        report.decoded += 1
                    except Exception as exc:  # the decoder raises many kinds
                        problem(f"{f.path.name}: message on '{channel.topic}' at "
                                f"{message.log_time} does not decode as {schema.name}: {exc}")
            except Exception as exc:
                problem(f"{f.path.name}: reading messages failed: {type(exc).__name__}: {exc}")
    for type_name, topics in from_installed.items():
        notes.append(f"the bag has no usable definition of {type_name} (topic(s) "
                     f"{_listing(topics)}); decoded with the definition installed here")
    for (topic, reason), (count,) in undecodable.items():
        notes.append(f"{count} message(s) on '{topic}' not decoded: {reason}")
    for name, count in stats_topics.items():
        if counts.get(name, 0) != count:
            problem(f"topic '{name}': {counts.get(name, 0)} messages read, statistics say {count}")
    report.topics = {t.name: counts.get(t.name, 0) for t in bag.topics}
    return report
