"""``verify``: check a bag end to end — metadata.yaml against the MCAP Statistics, schemas
present and parseable, channel metadata, and every message decodable (mcap_ros2's decoder)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from .reader import BagReader


@dataclass
class VerifyReport:
    path: Path
    messages: int = 0
    decoded: int = 0
    topics: dict[str, int] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    def text(self) -> str:
        head = (f"{self.path}: {'OK' if self.ok else 'FAILED'}: {self.decoded}/{self.messages} "
                f"messages decoded on {len(self.topics)} topic(s)")
        lines = [head] + [f"  {name}: {count}" for name, count in self.topics.items()]
        lines += [f"  problem: {p}" for p in self.problems]
        return "\n".join(lines)


def verify(path: str | os.PathLike, *, max_problems: int = 50) -> VerifyReport:
    """Verify the bag at ``path`` (directory or .mcap). A bag that cannot be opened raises a
    :class:`~.errors.BagError`; everything else found wrong is listed in the report."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    bag = BagReader(path)
    report = VerifyReport(Path(path))
    problems = report.problems

    def problem(text: str) -> None:
        if len(problems) < max_problems:
            problems.append(text)

    stats_total = bag.message_count
    stats_topics: dict[str, int] = {}
    for f in bag._files:  # noqa: SLF001 - same package
        summary = f.summary
        for cid, channel in summary.channels.items():
            stats_topics[channel.topic] = (stats_topics.get(channel.topic, 0)
                                           + summary.statistics.channel_message_counts.get(cid, 0))
            schema = summary.schemas.get(channel.schema_id)
            name = f"{f.path.name} channel '{channel.topic}'"
            if channel.message_encoding != "cdr":
                problem(f"{name}: message encoding '{channel.message_encoding}', not cdr")
            if "offered_qos_profiles" not in channel.metadata:
                problem(f"{name}: no offered_qos_profiles metadata")
            if "topic_type_hash" not in channel.metadata:
                problem(f"{name}: no topic_type_hash metadata")
            elif channel.metadata["topic_type_hash"] and not channel.metadata[
                    "topic_type_hash"].startswith("RIHS01_"):
                problem(f"{name}: topic_type_hash is not RIHS01_...")
            if schema is None:
                problem(f"{name}: schema {channel.schema_id} missing")
            elif schema.encoding != "ros2msg" or not schema.data:
                problem(f"{name}: schema '{schema.name}' encoding '{schema.encoding}' "
                        f"({len(schema.data)} bytes) is not a ros2msg definition")
        if not summary.chunk_indexes and summary.statistics.message_count:
            problem(f"{f.path.name}: not chunked/indexed (no chunk indexes)")
    if bag.metadata is not None and Path(path).is_dir():
        meta = bag.metadata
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
        for entry, (f_path, st) in zip(meta.get("files") or [], bag.file_statistics()):
            if int(entry["message_count"]) != st.message_count:
                problem(f"metadata.yaml files entry {entry['path']} count "
                        f"{entry['message_count']} != MCAP statistics {st.message_count}")
    factory = DecoderFactory()
    counts: dict[str, int] = {}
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
                    try:
                        decoder = factory.decoder_for(channel.message_encoding, schema)
                        if decoder is None:
                            raise ValueError("no decoder for this encoding/schema")
                        decoder(message.data)
                        report.decoded += 1
                    except Exception as exc:  # the decoder raises many kinds
                        problem(f"{f.path.name}: message on '{channel.topic}' at "
                                f"{message.log_time} does not decode as "
                                f"{schema.name if schema else '?'}: {exc}")
            except Exception as exc:
                problem(f"{f.path.name}: reading messages failed: {type(exc).__name__}: {exc}")
    for name, count in stats_topics.items():
        if counts.get(name, 0) != count:
            problem(f"topic '{name}': {counts.get(name, 0)} messages read, statistics say {count}")
    report.topics = {t.name: counts.get(t.name, 0) for t in bag.topics}
    return report
