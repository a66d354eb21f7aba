"""Message records into an ``mcap.writer.Writer``'s open chunk, at a fraction of the cost.

``Writer.add_message`` (mcap 1.6.0) builds a ``Message`` object and writes it field by field
into the chunk: seven ``struct.pack`` calls and stream writes and a seek back for the record
length, about 10 us a message. The rig's recorder writes five messages a control period,
so that was most of a recorded lockstep period. :class:`LeanMessages` writes the same
bytes (the Message record: opcode 0x05, length, channel id, sequence, log time, publish
time, data) with one pack, and keeps the writer's statistics and the chunk's message index
exactly as ``add_message`` does; the writer then closes, compresses and indexes the chunk
itself, as before.

It reaches into the writer's private state (name-mangled attributes of mcap 1.6.0, which
``requirements.txt`` pins). :func:`lean_messages` returns None where that state is not
there (another mcap version, or a writer without chunks), and the caller uses
``add_message``. ``test/test_recording_lean.py`` checks that both give the same file, byte
for byte.
"""

from __future__ import annotations

import struct

MESSAGE_OPCODE = 0x05
# opcode, record length, channel id, sequence, log time, publish time (then the data)
_HEAD = struct.Struct("<BQHIQQ")
_FIELDS = _HEAD.size - 9          # the record's fixed fields after opcode and length


class LeanMessages:
    """``add(channel_id, log_time, data, publish_time, sequence)``: as the writer's
    ``add_message``, into its open chunk (closed by the writer once past its size)."""

    def __init__(self, writer, stats, chunks, finalize, chunk_size: int):
        from mcap.records import MessageIndex

        self._writer, self._stats, self._chunks = writer, stats, chunks
        self._finalize, self._chunk_size = finalize, chunk_size
        self._index = MessageIndex

    def add(self, channel_id: int, log_time: int, data: bytes, publish_time: int,
            sequence: int = 0) -> None:
        stats = self._stats
        if stats.message_count == 0 or log_time < stats.message_start_time:
            stats.message_start_time = log_time
        if log_time > stats.message_end_time:
            stats.message_end_time = log_time
        stats.channel_message_counts[channel_id] += 1
        stats.message_count += 1
        chunk = self._chunks
        if chunk.num_messages == 0 or log_time < chunk.message_start_time:
            chunk.message_start_time = log_time
        if log_time > chunk.message_end_time:
            chunk.message_end_time = log_time
        index = chunk.message_indices.get(channel_id)
        if index is None:
            index = chunk.message_indices[channel_id] = self._index(channel_id=channel_id,
                                                                    records=[])
        buf = chunk.record_writer._buffer        # a new one after each chunk: read it here
        index.records.append((log_time, buf.tell()))
        chunk.num_messages += 1
        buf.write(_HEAD.pack(MESSAGE_OPCODE, _FIELDS + len(data), channel_id, sequence,
                             log_time, publish_time))
        buf.write(data)
        if buf.tell() > self._chunk_size:
            self._finalize()


def lean_messages(writer) -> LeanMessages | None:
    """The lean message path of ``writer`` (an ``mcap.writer.Writer`` after ``start``), or
    None if its private state is not the one this module knows."""
    try:
        stats = writer._Writer__statistics
        chunks = writer._Writer__chunk_builder
        finalize = writer._Writer__maybe_finalize_chunk
        chunk_size = int(writer._Writer__chunk_size)
        buffer = chunks.record_writer._buffer
        fields = (chunks.num_messages, chunks.message_start_time, chunks.message_end_time,
                  chunks.message_indices, stats.message_count, stats.message_start_time,
                  stats.message_end_time, stats.channel_message_counts)
    except AttributeError:
        return None
    if not (hasattr(buffer, "tell") and hasattr(buffer, "write")
            and isinstance(fields[3], dict) and hasattr(fields[7], "__getitem__")):
        return None
    return LeanMessages(writer, stats, chunks, finalize, chunk_size)
