"""Streaming reading of MCAP recordings, including files cut off by a kill or a power cut.

A finished file (summary, index, footer) is read through ``mcap``'s seeking reader, in
log-time order. A cut-off file has no summary: we walk the record headers to find where the
last whole record ends, then let ``mcap``'s stream reader read exactly that much, in file
order (which is receive order for our recordings). Nothing is loaded whole.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from drill_twin.recording.offered_qos import load_profiles

MAGIC = b"\x89MCAP0\r\n"
OP_FOOTER = 0x02


class McapReadError(ValueError):
    """The file is not an MCAP file (or not one we can read)."""


@dataclass
class RawMessage:
    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    sequence: int = 0


@dataclass
class TopicInfo:
    topic: str
    type_name: str
    count: int
    qos: list
    schema_encoding: str
    message_encoding: str


@dataclass
class McapInfo:
    """What a file holds. ``complete``: it has a summary (it was finished cleanly)."""

    path: Path
    size: int
    complete: bool
    intact_bytes: int
    profile: str
    library: str
    topics: dict = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    compression: set = field(default_factory=set)
    chunk_count: int = 0
    rosbag2: dict | None = None

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self.topics.values())


class _Limited:
    """A read-only view of the first ``end`` bytes of a file (for the stream reader)."""

    def __init__(self, f, end: int):
        self._f, self._end = f, end

    def read(self, n: int = -1) -> bytes:
        left = self._end - self._f.tell()
        if left <= 0:
            return b""
        return self._f.read(left if n is None or n < 0 else min(n, left))


def intact_prefix(f, size: int) -> tuple[int, bool]:
    """(end offset of the last whole record, whether a Footer was reached)."""
    f.seek(0)
    if f.read(8) != MAGIC:
        raise McapReadError("not an MCAP file (bad magic)")
    pos = 8
    while True:
        head = f.read(9)
        if len(head) < 9:
            return pos, False
        opcode, length = struct.unpack("<BQ", head)
        end = pos + 9 + length
        if end > size:
            return pos, False
        if opcode == OP_FOOTER:
            return (size if end + 8 <= size else end), True
        f.seek(end)
        pos = end


def open_summary(f):
    """(seeking reader, summary) of an open file; (None, None) if it has no summary."""
    from mcap.exceptions import McapError
    from mcap.reader import SeekingReader

    try:
        f.seek(0)
        reader = SeekingReader(f)
        return reader, reader.get_summary()
    except (McapError, struct.error, ValueError, OSError):
        return None, None       # a cut-off file ends inside a record, not in a footer


def iter_records(path):
    """Every record of the intact part of the file (mcap record objects); a Chunk is
    yielded itself, then the records inside it."""
    from mcap.exceptions import EndOfFile
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader, breakup_chunk

    path = Path(path)
    with open(path, "rb") as f:
        end, footer = intact_prefix(f, path.stat().st_size)
        f.seek(0)
        stream = StreamReader(_Limited(f, end), emit_chunks=True)
        try:
            for rec in stream.records:
                yield rec
                if isinstance(rec, Chunk):
                    yield from breakup_chunk(rec)
        except EndOfFile:
            if footer:
                raise


def iter_messages(path, topics=None):
    """:class:`RawMessage` s of ``topics`` (all if None), log-time order if the file has a
    summary, else file order."""
    from mcap.records import Channel, Message, Schema

    path = Path(path)
    wanted = None if topics is None else set(topics)
    with open(path, "rb") as f:
        reader, summary = open_summary(f)
        if summary is not None and summary.chunk_indexes:
            for schema, channel, msg in reader.iter_messages(topics=wanted, log_time_order=True):
                yield RawMessage(channel.topic, schema.name if schema else "", msg.log_time,
                                 msg.publish_time, msg.data, msg.sequence)
            return
    schemas, channels = {}, {}
    for rec in iter_records(path):
        if isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message):
            ch = channels.get(rec.channel_id)
            if ch is None or (wanted is not None and ch.topic not in wanted):
                continue
            schema = schemas.get(ch.schema_id)
            yield RawMessage(ch.topic, schema.name if schema else "", rec.log_time,
                             rec.publish_time, rec.data, rec.sequence)


def _topic_infos(schemas, channels, counts) -> dict:
    out = {}
    for cid, ch in channels.items():
        schema = schemas.get(ch.schema_id)
        try:
            qos = load_profiles(ch.metadata.get("offered_qos_profiles", ""))
        except (ValueError, yaml.YAMLError):
            qos = []
        out[ch.topic] = TopicInfo(ch.topic, schema.name if schema else "", counts.get(cid, 0),
                                  qos, schema.encoding if schema else "", ch.message_encoding)
    return out


def _rosbag2_metadata(meta) -> dict | None:
    text = meta.metadata.get("serialized_metadata") if meta.name == "rosbag2" else None
    try:
        return yaml.safe_load(text) if text else None
    except yaml.YAMLError:
        return None


def describe(path) -> McapInfo:
    """Topics, types, counts, times and compression of a file, from its summary if it has
    one, else from a scan of its intact part."""
    from mcap.records import Channel, Chunk, Header, Message, Metadata, Schema

    path = Path(path)
    size = path.stat().st_size
    with open(path, "rb") as f:
        end, footer = intact_prefix(f, size)
        reader, summary = open_summary(f)
        if summary is not None:
            header = reader.get_header()
            stats = summary.statistics
            info = McapInfo(path, size, True, size, header.profile, header.library,
                            _topic_infos(summary.schemas, summary.channels,
                                         dict(stats.channel_message_counts) if stats else {}),
                            stats.message_start_time if stats else None,
                            stats.message_end_time if stats else None,
                            {c.compression for c in summary.chunk_indexes},
                            len(summary.chunk_indexes))
            for meta in reader.iter_metadata():
                info.rosbag2 = _rosbag2_metadata(meta) or info.rosbag2
            return info
    info = McapInfo(path, size, False, end, "", "")
    schemas, channels, counts = {}, {}, {}
    for rec in iter_records(path):
        if isinstance(rec, Header):
            info.profile, info.library = rec.profile, rec.library
        elif isinstance(rec, Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, Channel):
            channels[rec.id] = rec
        elif isinstance(rec, Message):
            counts[rec.channel_id] = counts.get(rec.channel_id, 0) + 1
            t = rec.log_time
            info.start_ns = t if info.start_ns is None else min(info.start_ns, t)
            info.end_ns = t if info.end_ns is None else max(info.end_ns, t)
        elif isinstance(rec, Metadata):
            info.rosbag2 = _rosbag2_metadata(rec) or info.rosbag2
        elif isinstance(rec, Chunk):
            info.compression.add(rec.compression)
            info.chunk_count += 1
    info.topics = _topic_infos(schemas, channels, counts)
    return info


def recover_mcap(src, dst, overwrite: bool = False) -> McapInfo:
    """Copy the intact part of a cut-off recording into a finished file (summary, index),
    raw bytes untouched, for tools that need a summary. Returns :func:`describe` of ``dst``."""
    from mcap.records import Channel, Header, Message, Metadata, Schema
    from mcap.writer import Writer

    from drill_twin.recording.output import SafeOutput

    out = SafeOutput(dst, overwrite=overwrite, fsync=True)
    writer, schema_ids, channel_ids = Writer(out), {}, {}
    for rec in iter_records(src):
        if isinstance(rec, Header):
            writer.start(profile=rec.profile, library=rec.library)
        elif isinstance(rec, Schema) and rec.id not in schema_ids:
            schema_ids[rec.id] = writer.register_schema(rec.name, rec.encoding, rec.data)
        elif isinstance(rec, Channel) and rec.id not in channel_ids:
            channel_ids[rec.id] = writer.register_channel(
                rec.topic, rec.message_encoding, schema_ids.get(rec.schema_id, 0), rec.metadata)
        elif isinstance(rec, Message) and rec.channel_id in channel_ids:
            writer.add_message(channel_ids[rec.channel_id], rec.log_time, rec.data,
                               rec.publish_time, rec.sequence)
        elif isinstance(rec, Metadata):
            writer.add_metadata(rec.name, rec.metadata)
    writer.finish()
    out.close()
    return describe(out.path)
