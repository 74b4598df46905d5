"""Every message of some topics of a bag, read through its MCAP indexes (the report's reader).

The ``mcap`` library parses every record of a chunk in Python: 2.8 s for the topics the
report reads of the 60 s sample (300,000 of its 362,014 messages); this reader takes ~0.45 s
(tests/test_run_report.py checks that both give the same messages, times and order). A bag
that ``arm process`` or ``arm run`` writes has
chunk indexes, and per chunk a message index per channel that gives each message's offset in
the chunk: :func:`read_payloads` reads only the messages of the topics asked for, slicing
them out of the (memory-mapped or decompressed) chunk, and keeps them per topic as one buffer
with offsets, so that a topic whose messages all have one length can be read as an
``(n, length)`` byte array (:meth:`TopicPayloads.rows`) and decoded column-wise.

It returns None (the caller then reads with :meth:`BagReader.messages`, which accepts any
valid MCAP) for a file without chunk indexes, a chunk without a message index, a compression
other than none, zstd or lz4, or when the messages it found per channel are not the counts of
the file's statistics (messages outside chunks): never a partial result.

Order: files in the bag's order, chunks in their index's order, messages of one chunk in
record order: the order of ``BagReader.messages(ordered=False)``.
"""

from __future__ import annotations

import mmap
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

#: MCAP opcodes (https://mcap.dev/spec).
_MESSAGE, _MESSAGE_INDEX = 0x05, 0x07
#: A message record's bytes before its data: opcode u8, record length u64, channel id u16,
#: sequence u32, log time u64, publish time u64.
_MESSAGE_HEAD = 31
_INDEX_HEAD = struct.Struct("<BQHI")  # opcode, record length, channel id, entries' bytes


@dataclass
class TopicPayloads:
    """The messages of one topic in file order: their data in one buffer, each message at
    ``starts[i]`` with ``lengths[i]`` bytes, and its log and publish times [ns] (int64)."""

    buffer: bytes | NDArray[np.uint8]
    starts: NDArray[np.int64]
    lengths: NDArray[np.int64]
    log_ns: NDArray[np.int64]
    publish_ns: NDArray[np.int64]

    @classmethod
    def of(cls, data: Sequence[bytes], log_ns: Sequence[int], publish_ns: Sequence[int]
           ) -> TopicPayloads:
        """The payloads of messages given one by one (the general reader's)."""
        lengths = np.array([len(d) for d in data], np.int64)
        starts = np.zeros(len(lengths), np.int64)
        np.cumsum(lengths[:-1], out=starts[1:])
        return cls(b"".join(data), starts, lengths, np.array(log_ns, np.int64),
                   np.array(publish_ns, np.int64))

    def __len__(self) -> int:
        return len(self.starts)

    def message(self, i: int) -> bytes:
        """The data of message ``i``."""
        s = int(self.starts[i])
        return memoryview(self.buffer)[s:s + int(self.lengths[i])].tobytes()

    def rows(self) -> NDArray[np.uint8] | None:
        """The messages as an ``(n, length)`` byte array (a view of the buffer) when all
        have one length, else None."""
        if not len(self) or np.any(self.lengths != self.lengths[0]):
            return None
        return np.frombuffer(self.buffer, np.uint8).reshape(len(self), int(self.lengths[0]))


def header_stamps(rows: NDArray[np.uint8]) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """The header stamp [ns] of each row of messages that start with a std_msgs/Header
    (little-endian plain CDR: 4 bytes of encapsulation, int32 sec, uint32 nanosec), and
    whether it is one (as :func:`arm_pipeline.codecs.wire.header_stamp`: the encapsulation
    is little-endian plain CDR, nanosec below 1e9, the message at least 12 bytes long)."""
    n = rows.shape[0]
    if rows.shape[1] < 12:
        return np.zeros(n, np.int64), np.zeros(n, bool)
    head = np.ascontiguousarray(rows[:, :12])
    sec = head[:, 4:8].copy().view("<i4")[:, 0].astype(np.int64)
    nanosec = head[:, 8:12].copy().view("<u4")[:, 0].astype(np.int64)
    ok = np.all(head[:, :4] == np.frombuffer(b"\x00\x01\x00\x00", np.uint8), axis=1) \
        & (nanosec < 1_000_000_000)
    return sec * 1_000_000_000 + nanosec, ok


class _Topic:
    """What :func:`read_payloads` gathers for one topic: for the file being read, pieces of
    equal-length messages as ``(count, length)`` byte arrays (views of the file's map) or
    single messages as bytes-likes; for the files read, one buffer each."""

    def __init__(self) -> None:
        self.pieces: list[NDArray[np.uint8] | memoryview | bytes] = []
        self.settled: list[NDArray[np.uint8] | bytes] = []
        self.lengths: list[NDArray[np.int64]] = []
        self.log: list[NDArray[np.int64]] = []
        self.publish: list[NDArray[np.int64]] = []

    def settle(self) -> None:
        """Copy this file's pieces out of its map into one buffer."""
        if not self.pieces:
            return
        widths = {p.shape[1] for p in self.pieces if isinstance(p, np.ndarray)}
        if len(widths) == 1 and all(isinstance(p, np.ndarray) for p in self.pieces):
            self.settled.append(np.concatenate(self.pieces).reshape(-1))
        else:
            self.settled.append(b"".join(np.ascontiguousarray(p).reshape(-1)
                                         if isinstance(p, np.ndarray) else p
                                         for p in self.pieces))
        self.pieces = []

    def done(self) -> TopicPayloads:
        lengths = _cat(self.lengths)
        starts = np.zeros(len(lengths), np.int64)
        np.cumsum(lengths[:-1], out=starts[1:])
        buffer = self.settled[0] if len(self.settled) == 1 else b"".join(self.settled)
        return TopicPayloads(buffer, starts, lengths, _cat(self.log), _cat(self.publish))


def _cat(parts: list[NDArray[np.int64]]) -> NDArray[np.int64]:
    return np.concatenate(parts) if parts else np.zeros(0, np.int64)


def _strided(chunk: NDArray[np.uint8], starts: NDArray[np.int64], length: int
             ) -> list[NDArray[np.uint8]]:
    """The messages of ``length`` bytes at ``starts`` (ascending) in ``chunk`` as few
    ``(count, length)`` views as there are runs of equally spaced messages (the writer
    cycles through the topics sample by sample, so most are)."""
    if len(starts) == 1:
        return [np.ndarray((1, length), np.uint8, buffer=chunk, offset=int(starts[0]))]
    steps = np.diff(starts)
    breaks = np.flatnonzero(np.diff(steps)) + 1  # step i differs from step i - 1
    # a run of messages i..j-1 has one step between neighbours; start a run at each break
    edges = [0, *(breaks + 1).tolist(), len(starts)]
    first = starts.tolist()
    out = []
    for a, b in zip(edges[:-1], edges[1:]):
        step = first[a + 1] - first[a] if b - a > 1 else length
        # the ndarray constructor: np.lib.stride_tricks.as_strided costs ~10x more a call
        out.append(np.ndarray((b - a, length), np.uint8, buffer=chunk, offset=first[a],
                              strides=(step, 1)))
    return out


def _gather(chunk: NDArray[np.uint8], offsets: NDArray[np.int64], width: int
            ) -> NDArray[np.uint8]:
    """``width`` bytes of ``chunk`` from each offset, as rows."""
    return chunk[offsets[:, None] + np.arange(width)]


def _u64(cols: NDArray[np.uint8]) -> NDArray[np.int64]:
    return np.ascontiguousarray(cols).view("<u8")[:, 0].astype(np.int64)


def _decompress(data: memoryview, compression: str, size: int) -> bytes | None:
    """A chunk's records (None: a compression this reader does not know, or whose library
    is not installed: the caller falls back to the general reader)."""
    try:
        if compression == "zstd":
            import zstandard

            return zstandard.decompress(bytes(data), size)
        if compression == "lz4":
            import lz4.frame

            return lz4.frame.decompress(bytes(data))
    except ImportError:
        return None
    return None


def _read_chunks(whole: memoryview, summary, channels: dict[int, str],
                 out: dict[str, _Topic]) -> dict[int, int] | None:
    """Add the messages of ``channels`` (id -> topic) of every chunk of the file mapped at
    ``whole`` to ``out``; the messages found per channel, or None when a record is not what
    its index says (the slices are copied out of the map before returning)."""
    found = dict.fromkeys(channels, 0)
    added: set[str] = set()
    for ci in summary.chunk_indexes:
        wanted = [c for c in channels if c in ci.message_index_offsets]
        if not wanted:
            continue
        start = ci.chunk_start_offset + ci.chunk_length - ci.compressed_size
        records: memoryview | bytes = whole[start:start + ci.compressed_size]
        if ci.compression:
            records = _decompress(records, ci.compression, ci.uncompressed_size)
            if records is None:
                return None
        chunk = np.frombuffer(records, np.uint8)
        for cid in wanted:
            at = ci.message_index_offsets[cid]
            op, _, index_channel, nbytes = _INDEX_HEAD.unpack_from(whole, at)
            if op != _MESSAGE_INDEX or index_channel != cid or nbytes % 16:
                return None
            entries = np.frombuffer(whole, "<u8", nbytes // 8, at + _INDEX_HEAD.size)
            offsets = np.sort(entries[1::2].astype(np.int64))
            if not offsets.size:
                continue
            if offsets[-1] + _MESSAGE_HEAD > chunk.size:
                return None
            head = _gather(chunk, offsets, _MESSAGE_HEAD)
            channel_ids = np.ascontiguousarray(head[:, 9:11]).view("<u2")[:, 0]
            if np.any(head[:, 0] != _MESSAGE) or np.any(channel_ids != cid):
                return None
            lengths = _u64(head[:, 1:9]) - (_MESSAGE_HEAD - 9)
            data_starts = offsets + _MESSAGE_HEAD
            if np.any(lengths < 0) or np.any(data_starts + lengths > chunk.size):
                return None
            topic = out[channels[cid]]
            if np.all(lengths == lengths[0]) and lengths[0] > 0:
                topic.pieces += _strided(chunk, data_starts, int(lengths[0]))
            else:
                topic.pieces += [records[s:s + n] for s, n in
                                 zip(data_starts.tolist(), lengths.tolist())]
            topic.lengths.append(lengths)
            topic.log.append(_u64(head[:, 15:23]))
            topic.publish.append(_u64(head[:, 23:31]))
            found[cid] += len(offsets)
            added.add(channels[cid])
    for name in added:  # views of the map: one copy of this file's messages
        out[name].settle()
    return found


def _read_file(path: Path, topics: Sequence[str], out: dict[str, _Topic]) -> bool:
    """Add the messages of ``topics`` in the MCAP file at ``path`` to ``out``; False when the
    file's indexes cannot give them all (module docstring)."""
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        summary = make_reader(fh).get_summary()
        if summary is None or summary.statistics is None or not summary.chunk_indexes:
            return False
        channels = {cid: ch.topic for cid, ch in summary.channels.items() if ch.topic in topics}
        if not channels:
            return True
        mm = mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)
        try:
            found = _read_chunks(memoryview(mm), summary, channels, out)
        finally:
            try:
                mm.close()
            except BufferError:  # a view is still alive: the map closes when it goes
                pass
    expected = summary.statistics.channel_message_counts
    return found is not None and all(found[c] == expected.get(c, 0) for c in channels)


def read_payloads(files: Sequence[Path], topics: Sequence[str]
                  ) -> dict[str, TopicPayloads] | None:
    """The messages of ``topics`` (names) in the MCAP ``files`` of one bag, per topic in file
    order, or None when the indexes cannot give every one of them (module docstring)."""
    out = {t: _Topic() for t in topics}
    for path in files:
        if not _read_file(Path(path), topics, out):
            return None
    return {t: v.done() for t, v in out.items()}


__all__ = ["TopicPayloads", "header_stamps", "read_payloads"]
