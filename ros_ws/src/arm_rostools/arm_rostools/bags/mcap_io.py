"""Low-level MCAP: a chunked, indexed writer that behaves like libmcap as rosbag2 configures it,
and a tolerant record scanner used for recovery and checks.

Writer layout (as libmcap's McapWriter with rosbag2's options: no chunk compression, no chunk
CRC, summary CRC on)::

    magic, Header(profile "ros2")
    per chunk: Chunk(Schema/Channel records on first use in the file, Messages), MessageIndex*
    Metadata records (each closes the open chunk first)
    DataEnd, summary (Schemas, Channels, Statistics, ChunkIndexes, MetadataIndexes,
    SummaryOffsets), Footer, magic

Crash tolerance: the header is written at open and every chunk, with its message indexes, is
handed to the kernel in one unbuffered ``write`` as soon as it is complete, so a killed writer
leaves a file whose complete chunks :func:`scan` can recover.
"""

from __future__ import annotations

import mmap
import os
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

MAGIC = b"\x89MCAP0\r\n"

OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = (
    0x01, 0x02, 0x03, 0x04, 0x05, 0x06)
OP_MESSAGE_INDEX, OP_CHUNK_INDEX, OP_ATTACHMENT, OP_ATTACHMENT_INDEX = 0x07, 0x08, 0x09, 0x0A
OP_STATISTICS, OP_METADATA, OP_METADATA_INDEX, OP_SUMMARY_OFFSET, OP_DATA_END = (
    0x0B, 0x0C, 0x0D, 0x0E, 0x0F)

#: libmcap's default chunk size (McapWriterOptions::chunkSize), which rosbag2 keeps.
DEFAULT_CHUNK_SIZE = 768 * 1024

_U16 = struct.Struct("<H")
_U32 = struct.Struct("<I")
_U64 = struct.Struct("<Q")
_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<BQHIQQ")
_QQ = struct.Struct("<QQ")
_HQ = struct.Struct("<HQ")


def _str(text: str) -> bytes:
    raw = text.encode("utf-8")
    return _U32.pack(len(raw)) + raw


def _bytes(raw: bytes) -> bytes:
    return _U32.pack(len(raw)) + raw


def _map(items: dict[str, str]) -> bytes:
    body = b"".join(_str(k) + _str(v) for k, v in items.items())
    return _U32.pack(len(body)) + body


def _record(opcode: int, body: bytes) -> bytes:
    return _REC.pack(opcode, len(body)) + body


def schema_record(schema_id: int, name: str, encoding: str, data: bytes) -> bytes:
    return _record(OP_SCHEMA, _U16.pack(schema_id) + _str(name) + _str(encoding) + _bytes(data))


def channel_record(channel_id: int, schema_id: int, topic: str, encoding: str,
                   metadata: dict[str, str]) -> bytes:
    return _record(OP_CHANNEL, _U16.pack(channel_id) + _U16.pack(schema_id) + _str(topic)
                   + _str(encoding) + _map(metadata))


@dataclass
class Schema:
    id: int
    name: str
    encoding: str
    data: bytes


@dataclass
class Channel:
    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict[str, str]


@dataclass
class Stats:
    message_count: int = 0
    schema_count: int = 0
    channel_count: int = 0
    metadata_count: int = 0
    chunk_count: int = 0
    message_start_time: int = 0
    message_end_time: int = 0
    channel_message_counts: dict[int, int] = field(default_factory=dict)


class McapFileWriter:
    """Chunked, indexed MCAP writer (see module doc). Not thread-safe."""

    def __init__(self, path: str | os.PathLike, *, library: str, profile: str = "ros2",
                 chunk_size: int = DEFAULT_CHUNK_SIZE, compression: str = "") -> None:
        if compression not in ("", "zstd"):
            raise ValueError(f"unsupported chunk compression '{compression}' (use '' or 'zstd')")
        self.path = Path(path)
        self.chunk_size = max(1, int(chunk_size))
        self.compression = compression
        self._compressor = None
        if compression == "zstd":
            import zstandard
            self._compressor = zstandard.ZstdCompressor(level=1)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        self._offset = 0
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self._written_schemas: set[int] = set()
        self.stats = Stats()
        self._chunk = bytearray()
        self._chunk_start = 0
        self._chunk_end = 0
        self._index: dict[int, bytearray] = {}
        self._chunk_indexes: list[bytes] = []
        self._chunk_count_in_chunk = 0
        self._metadata_indexes: list[bytes] = []
        self._closed = False
        self._out(MAGIC + _record(OP_HEADER, _str(profile) + _str(library)))

    # -- output ------------------------------------------------------------------------------
    def _out(self, data: bytes | bytearray | memoryview) -> None:
        view = memoryview(data)
        while view:
            written = os.write(self._fd, view)
            view = view[written:]
        self._offset += len(data)

    @property
    def size(self) -> int:
        """Bytes in the file plus bytes of the open chunk."""
        return self._offset + len(self._chunk)

    # -- registration ------------------------------------------------------------------------
    def add_schema(self, name: str, encoding: str, data: bytes,
                   schema_id: int | None = None) -> int:
        """Register a schema (ids 1, 2, ... unless given, e.g. to keep ids in a rewrite)."""
        sid = schema_id if schema_id is not None else max(self.schemas, default=0) + 1
        if sid in self.schemas or not 1 <= sid <= 0xFFFF:
            raise ValueError(f"schema id {sid} in use or out of range")
        self.schemas[sid] = Schema(sid, name, encoding, bytes(data))
        return sid

    def add_channel(self, topic: str, message_encoding: str, schema_id: int,
                    metadata: dict[str, str], channel_id: int | None = None) -> int:
        cid = channel_id if channel_id is not None else max(self.channels, default=0) + 1
        if cid in self.channels or not 1 <= cid <= 0xFFFF:
            raise ValueError(f"channel id {cid} in use or out of range")
        if schema_id and schema_id not in self.schemas:
            raise ValueError(f"unknown schema id {schema_id}")
        self.channels[cid] = Channel(cid, schema_id, topic, message_encoding, dict(metadata))
        return cid

    def _first_use(self, channel_id: int) -> None:
        channel = self.channels.get(channel_id)
        if channel is None:
            raise ValueError(f"invalid channel id {channel_id}")
        if channel.schema_id and channel.schema_id not in self._written_schemas:
            schema = self.schemas[channel.schema_id]
            self._chunk += schema_record(schema.id, schema.name, schema.encoding, schema.data)
            self._written_schemas.add(schema.id)
            self.stats.schema_count += 1
        self._chunk += channel_record(channel.id, channel.schema_id, channel.topic,
                                      channel.message_encoding, channel.metadata)
        self.stats.channel_message_counts[channel_id] = 0
        self.stats.channel_count += 1

    # -- data --------------------------------------------------------------------------------
    def write_message(self, channel_id: int, log_time: int, publish_time: int,
                      data: bytes | bytearray | memoryview, sequence: int = 0) -> None:
        stats = self.stats
        counts = stats.channel_message_counts
        if channel_id not in counts:
            self._first_use(channel_id)
        chunk = self._chunk
        offset = len(chunk)
        chunk += _MSG.pack(OP_MESSAGE, 22 + len(data), channel_id, sequence, log_time,
                           publish_time)
        chunk += data
        index = self._index.get(channel_id)
        if index is None:
            index = self._index[channel_id] = bytearray()
        index += _QQ.pack(log_time, offset)
        counts[channel_id] += 1
        if stats.message_count == 0:
            stats.message_start_time = stats.message_end_time = log_time
        else:
            if log_time < stats.message_start_time:
                stats.message_start_time = log_time
            if log_time > stats.message_end_time:
                stats.message_end_time = log_time
        stats.message_count += 1
        if self._chunk_count_in_chunk == 0:
            self._chunk_start = self._chunk_end = log_time
        else:
            if log_time < self._chunk_start:
                self._chunk_start = log_time
            if log_time > self._chunk_end:
                self._chunk_end = log_time
        self._chunk_count_in_chunk += 1
        if len(chunk) >= self.chunk_size:
            self.flush_chunk()

    def flush_chunk(self) -> None:
        """Write the open chunk (if any) and its message indexes to the file now."""
        if not self._chunk:
            return
        records = bytes(self._chunk)
        uncompressed_size = len(records)
        compression, payload = "", records
        if self._compressor is not None and uncompressed_size >= 1024:
            packed = self._compressor.compress(records)
            if uncompressed_size / max(1, len(packed)) >= 1.02:
                compression, payload = self.compression, packed
        start, end = self._chunk_start, self._chunk_end
        if self._chunk_count_in_chunk == 0:
            start, end = 0, 0
        body = (_QQ.pack(start, end) + _U64.pack(uncompressed_size) + _U32.pack(0)
                + _str(compression) + _U64.pack(len(payload)))
        chunk_record = _REC.pack(OP_CHUNK, len(body) + len(payload)) + body
        chunk_start_offset = self._offset
        chunk_length = len(chunk_record) + len(payload)
        out = bytearray(chunk_record)
        out += payload
        index_offsets = bytearray()
        index_start = chunk_start_offset + chunk_length
        for channel_id in sorted(self._index):
            entries = self._index[channel_id]
            index_offsets += _HQ.pack(channel_id, index_start + len(out) - chunk_length)
            out += _REC.pack(OP_MESSAGE_INDEX, 6 + len(entries)) + _U16.pack(channel_id)
            out += _U32.pack(len(entries)) + entries
        message_index_length = len(out) - chunk_length
        self._out(out)
        self._chunk_indexes.append(_record(
            OP_CHUNK_INDEX,
            _QQ.pack(start, end) + _QQ.pack(chunk_start_offset, chunk_length)
            + _U32.pack(len(index_offsets)) + bytes(index_offsets)
            + _U64.pack(message_index_length) + _str(compression)
            + _QQ.pack(len(payload), uncompressed_size)))
        self.stats.chunk_count += 1
        self._chunk = bytearray()
        self._index = {}
        self._chunk_count_in_chunk = 0

    def write_metadata(self, name: str, metadata: dict[str, str]) -> None:
        self.flush_chunk()
        offset = self._offset
        record = _record(OP_METADATA, _str(name) + _map(metadata))
        self._out(record)
        self._metadata_indexes.append(_record(
            OP_METADATA_INDEX, _QQ.pack(offset, len(record)) + _str(name)))
        self.stats.metadata_count += 1

    def finish(self) -> Stats:
        """Close the open chunk, write DataEnd, summary and footer, and close the file."""
        if self._closed:
            return self.stats
        self.flush_chunk()
        self._out(_record(OP_DATA_END, _U32.pack(0)))
        summary_start = self._offset
        summary = bytearray()
        groups: list[tuple[int, int, int]] = []

        def group(opcode: int, records: list[bytes]) -> None:
            if not records and opcode != OP_STATISTICS:
                return
            start = summary_start + len(summary)
            for rec in records:
                summary.extend(rec)
            groups.append((opcode, start, summary_start + len(summary) - start))

        group(OP_SCHEMA, [schema_record(s.id, s.name, s.encoding, s.data)
                          for s in self.schemas.values()])
        group(OP_CHANNEL, [channel_record(c.id, c.schema_id, c.topic, c.message_encoding,
                                          c.metadata) for c in self.channels.values()])
        st = self.stats
        counts = b"".join(_HQ.pack(cid, n) for cid, n in sorted(st.channel_message_counts.items()))
        group(OP_STATISTICS, [_record(OP_STATISTICS, _U64.pack(st.message_count)
                                      + _U16.pack(st.schema_count)
                                      + struct.pack("<IIII", st.channel_count, 0,
                                                    st.metadata_count, st.chunk_count)
                                      + _QQ.pack(st.message_start_time, st.message_end_time)
                                      + _U32.pack(len(counts)) + counts)])
        group(OP_CHUNK_INDEX, self._chunk_indexes)
        group(OP_METADATA_INDEX, self._metadata_indexes)
        summary_offset_start = summary_start + len(summary)
        for opcode, start, length in groups:
            summary.extend(_record(OP_SUMMARY_OFFSET, struct.pack("<BQQ", opcode, start, length)))
        footer_head = _REC.pack(OP_FOOTER, 20) + _QQ.pack(summary_start, summary_offset_start)
        crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._out(bytes(summary) + footer_head + _U32.pack(crc) + MAGIC)
        os.fsync(self._fd)
        os.close(self._fd)
        self._closed = True
        return self.stats

    def abort(self) -> None:
        """Close the file descriptor without writing a summary (leaves a truncated file)."""
        if not self._closed:
            os.close(self._fd)
            self._closed = True


# ---------------------------------------------------------------------------------------------
# tolerant scanning


@dataclass
class ScanResult:
    path: Path
    profile: str = ""
    library: str = ""
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    #: (channel_id, sequence, log_time, publish_time, data) in file order
    messages: list[tuple[int, int, int, int, bytes]] = field(default_factory=list)
    metadata: list[tuple[str, dict[str, str]]] = field(default_factory=list)
    complete: bool = False          # data end, summary and footer present
    chunks: int = 0                 # complete chunks read
    end_of_data: int = 0            # offset after the last complete record read
    file_size: int = 0
    has_header: bool = False        # the file starts with magic and a Header record
    problem: str = ""               # why the scan stopped early ("" when complete)
    salvaged: int = 0               # messages read from a cut-off uncompressed chunk


class _Cursor:
    __slots__ = ("buf", "pos", "end")

    def __init__(self, buf, pos: int, end: int) -> None:
        self.buf, self.pos, self.end = buf, pos, end

    def take(self, n: int) -> bytes:
        if n < 0 or self.pos + n > self.end:
            raise ValueError("record field runs past the end of its record")
        out = bytes(self.buf[self.pos:self.pos + n])
        self.pos += n
        return out

    def u16(self) -> int:
        return _U16.unpack(self.take(2))[0]

    def u32(self) -> int:
        return _U32.unpack(self.take(4))[0]

    def u64(self) -> int:
        return _U64.unpack(self.take(8))[0]

    def string(self) -> str:
        return self.take(self.u32()).decode("utf-8")

    def strmap(self) -> dict[str, str]:
        length = self.u32()
        sub = _Cursor(self.buf, self.pos, self.pos + length)
        if sub.end > self.end:
            raise ValueError("map runs past the end of its record")
        out: dict[str, str] = {}
        while sub.pos < sub.end:
            key = sub.string()
            out[key] = sub.string()
        self.pos = sub.end
        return out


def _parse_data_records(result: ScanResult, buf, pos: int, end: int, in_chunk: bool) -> None:
    """Parse Schema/Channel/Message records of [pos, end) into result (raises ValueError)."""
    while pos < end:
        if pos + 9 > end:
            raise ValueError("chunk ends inside a record header")
        opcode, length = _REC.unpack_from(buf, pos)
        body, stop = pos + 9, pos + 9 + length
        if stop > end:
            raise ValueError("record runs past the end of its chunk")
        cur = _Cursor(buf, body, stop)
        if opcode == OP_SCHEMA:
            sid = cur.u16()
            name = cur.string()
            enc = cur.string()
            data = cur.take(cur.u32())
            result.schemas.setdefault(sid, Schema(sid, name, enc, data))
        elif opcode == OP_CHANNEL:
            cid = cur.u16()
            sid = cur.u16()
            topic = cur.string()
            enc = cur.string()
            meta = cur.strmap()
            result.channels.setdefault(cid, Channel(cid, sid, topic, enc, meta))
        elif opcode == OP_MESSAGE:
            if length < 22:
                raise ValueError("message record too short")
            cid, seq, log_time, pub_time = struct.unpack_from("<HIQQ", buf, body)
            result.messages.append((cid, seq, log_time, pub_time, bytes(buf[body + 22:stop])))
        pos = stop


def _salvage_chunk(result: ScanResult, buf, body: int, size: int) -> int:
    """Complete records at the start of a cut-off *uncompressed* chunk; returns messages."""
    try:
        cur = _Cursor(buf, body, size)
        cur.take(8 + 8 + 8 + 4)
        if cur.string() != "":
            return 0
        cur.u64()
    except (ValueError, UnicodeDecodeError):
        return 0
    pos, before = cur.pos, len(result.messages)
    while pos + 9 <= size:
        opcode, length = _REC.unpack_from(buf, pos)
        if opcode not in (OP_SCHEMA, OP_CHANNEL, OP_MESSAGE) or pos + 9 + length > size:
            break
        try:
            _parse_data_records(result, buf, pos, pos + 9 + length, True)
        except (ValueError, struct.error, UnicodeDecodeError):
            break
        pos += 9 + length
    return len(result.messages) - before


def scan(path: str | os.PathLike, *, salvage_partial: bool = False) -> ScanResult:
    """Read every complete record of an MCAP file, stopping at the first incomplete or
    unreadable one. Never raises for bad content: see ``result.problem``; raises OSError
    only if the file cannot be opened."""
    path = Path(path)
    result = ScanResult(path)
    with open(path, "rb") as fh:
        size = os.fstat(fh.fileno()).st_size
        result.file_size = size
        if size == 0:
            result.problem = "empty file"
            return result
        with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as buf:
            if size < 8 or buf[:8] != MAGIC:
                result.problem = "not an MCAP file (bad magic)"
                return result
            pos = 8
            result.end_of_data = pos
            seen_data_end = False
            while True:
                if pos == size:
                    result.problem = "file ends without a footer (writer did not finish)"
                    break
                if pos + 9 > size:
                    result.problem = f"file ends inside a record header at byte {pos}"
                    break
                opcode, length = _REC.unpack_from(buf, pos)
                body, stop = pos + 9, pos + 9 + length
                if pos == 8 and opcode != OP_HEADER:
                    result.problem = "not an MCAP file (first record is not a header)"
                    break
                if opcode == 0:
                    result.problem = f"invalid record (opcode 0x00) at byte {pos}"
                    break
                if stop > size:
                    what = "chunk" if opcode == OP_CHUNK else f"record (opcode 0x{opcode:02x})"
                    result.problem = (f"file ends inside a {what} at byte {pos} "
                                      f"({stop - size} bytes missing)")
                    if opcode == OP_CHUNK and salvage_partial:
                        result.salvaged = _salvage_chunk(result, buf, body, size)
                    break
                try:
                    cur = _Cursor(buf, body, stop)
                    if opcode == OP_HEADER:
                        result.profile = cur.string()
                        result.library = cur.string()
                        result.has_header = True
                    elif opcode == OP_FOOTER:
                        if buf[stop:stop + 8] == MAGIC:
                            result.complete = seen_data_end
                            if not seen_data_end:
                                result.problem = "footer without data end record"
                        else:
                            result.problem = "footer not followed by the closing magic"
                        break
                    elif opcode == OP_CHUNK:
                        cur.u64(), cur.u64()
                        uncompressed_size = cur.u64()
                        cur.u32()
                        compression = cur.string()
                        records_len = cur.u64()
                        start = cur.pos
                        if start + records_len != stop:
                            raise ValueError("chunk records length does not match the record")
                        if compression == "":
                            data, dpos, dend = buf, start, stop
                        elif compression == "zstd":
                            import zstandard
                            data = zstandard.ZstdDecompressor().decompress(
                                bytes(buf[start:stop]), max_output_size=uncompressed_size)
                            dpos, dend = 0, len(data)
                        elif compression == "lz4":
                            import lz4.frame
                            data = lz4.frame.decompress(bytes(buf[start:stop]))
                            dpos, dend = 0, len(data)
                        else:
                            raise ValueError(f"unknown chunk compression '{compression}'")
                        if dend - dpos != uncompressed_size:
                            raise ValueError("chunk size does not match its header")
                        staged = ScanResult(path)
                        staged.schemas, staged.channels = (dict(result.schemas),
                                                           dict(result.channels))
                        _parse_data_records(staged, data, dpos, dend, True)
                        result.schemas, result.channels = staged.schemas, staged.channels
                        result.messages.extend(staged.messages)
                        result.chunks += 1
                    elif opcode in (OP_SCHEMA, OP_CHANNEL, OP_MESSAGE):
                        _parse_data_records(result, buf, pos, stop, False)
                    elif opcode == OP_METADATA:
                        name = cur.string()
                        result.metadata.append((name, cur.strmap()))
                    elif opcode == OP_DATA_END:
                        seen_data_end = True
                except (ValueError, struct.error, UnicodeDecodeError) as exc:
                    result.problem = (f"unreadable record (opcode 0x{opcode:02x}) "
                                      f"at byte {pos}: {exc}")
                    break
                except Exception as exc:  # decompression errors of the codecs
                    result.problem = f"unreadable chunk at byte {pos}: {exc}"
                    break
                pos = stop
                if not seen_data_end:
                    result.end_of_data = pos
    return result


def footer_ok(path: str | os.PathLike) -> tuple[bool, str]:
    """Cheap check of both magics and the footer record: (ok, problem)."""
    path = Path(path)
    size = path.stat().st_size
    if size == 0:
        return False, "empty file"
    with open(path, "rb") as fh:
        head = fh.read(8)
        if head != MAGIC:
            return False, "not an MCAP file (bad magic)"
        if size < 8 + 9 + 29 + 8:
            return False, "truncated MCAP file (no footer)"
        fh.seek(size - 37)
        tail = fh.read(37)
    if tail[-8:] != MAGIC or tail[0] != OP_FOOTER or _U64.unpack(tail[1:9])[0] != 20:
        return False, "truncated MCAP file (no footer: the writer did not finish)"
    summary_start = _U64.unpack(tail[9:17])[0]
    if summary_start and not 8 <= summary_start <= size - 37:
        return False, "corrupt MCAP footer (summary offset out of range)"
    return True, ""
