"""One JointState topic of a recording, chunk by chunk, as numpy batches.

Fast path (a finished file with message indexes, as rosbag2 and our recorder write): for
each checked chunk holding the topic, take the topic's message offsets from its Message Index
records and decode all payloads at once (:func:`drill_twin.recording.cdr.
decode_joint_states`); the other topics' messages are never parsed. An index entry that does
not point at a Message of the topic at its time makes the chunk be parsed record by record
instead. Otherwise (a cut-off file, or no index) messages are streamed in blocks. Memory
stays one chunk plus one block, whatever the file size.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from drill_twin.recording import cdr
from drill_twin.recording.reader import records as rec

BLOCK_MESSAGES = 20_000
MESSAGE_FIXED = struct.Struct("<BQHIQQ")   # opcode, length, channel, sequence, log, publish


@dataclass
class Batch:
    """Decoded samples: header stamps and log times [ns], (n, len(joints)) value arrays."""

    stamp_ns: np.ndarray
    log_ns: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray

    def __len__(self) -> int:
        return len(self.stamp_ns)


def _batch(payloads, log_ns, joints) -> Batch:
    d = cdr.decode_joint_states(payloads, joints)
    return Batch(d.stamp_ns, np.asarray(log_ns, dtype=np.int64), d.position, d.velocity,
                 d.effort)


def _message_index(f, offset: int, size: int) -> np.ndarray | None:
    """(log_time, offset-in-chunk) pairs of one Message Index record, or None if damaged."""
    n = rec.message_index_count(f, offset, size)
    if n is None:
        return None
    f.seek(offset + 15)
    body = f.read(16 * n)
    return np.frombuffer(body, dtype="<u8").reshape(-1, 2) if len(body) == 16 * n else None


def _indexed_payloads(data: bytes, entries: np.ndarray, channel_ids) -> list | None:
    """The payloads the index entries point at, or None if any entry is not a Message of
    these channels at its logged time (a damaged index)."""
    view, payloads = memoryview(data), []
    for log_ns, off in entries.tolist():
        if off + MESSAGE_FIXED.size > len(data):
            return None
        opcode, length, channel, _, log, _ = MESSAGE_FIXED.unpack_from(data, off)
        if opcode != rec.OP_MESSAGE or channel not in channel_ids or log != log_ns \
                or length < 22 or off + 9 + length > len(data):
            return None
        payloads.append(bytes(view[off + MESSAGE_FIXED.size:off + 9 + length]))
    return payloads


def _indexed_batches(recording, channel_ids, joints, progress):
    from mcap.records import Message

    chunks = [c for c in recording.index.chunks
              if any(cid in c.message_index_offsets for cid in channel_ids)]
    total, done = sum(c.chunk_length for c in chunks) or 1, 0
    with open(recording.path, "rb") as f:
        for ci, chunk in recording.indexed_chunks(f, channel_ids):
            parts = [_message_index(f, ci.message_index_offsets[cid], recording.size)
                     for cid in channel_ids if cid in ci.message_index_offsets]
            payloads = None
            if all(p is not None for p in parts):
                entries = np.concatenate(parts)
                entries = entries[np.argsort(entries[:, 0], kind="stable")]
                payloads = _indexed_payloads(chunk.data, entries, channel_ids)
                logs = entries[:, 0].astype(np.int64)
            if payloads is None:                   # no usable index: parse the chunk itself
                msgs = [r for r in recording._chunk_messages(chunk) or ()
                        if isinstance(r, Message) and r.channel_id in channel_ids]
                msgs.sort(key=lambda m: m.log_time)
                payloads = [m.data for m in msgs]
                logs = np.array([m.log_time for m in msgs], dtype=np.int64)
            if payloads:
                yield _batch(payloads, logs, joints)
            done += ci.chunk_length
            if progress is not None:
                progress(done / total)


def iter_batches(recording, topic: str, joints, progress=None):
    """Yield :class:`Batch` es of ``topic`` in log-time order (file order if cut off)."""
    if recording.indexed:
        ids = {cid for cid, ch in recording.index.channels.items() if ch.topic == topic}
        if ids and recording.index.message_indexed:
            yield from _indexed_batches(recording, ids, joints, progress)
            return
    payloads, logs = [], []
    for msg in recording.messages([topic]):
        payloads.append(msg.data)
        logs.append(msg.log_time_ns)
        if len(payloads) >= BLOCK_MESSAGES:
            yield _batch(payloads, logs, joints)
            payloads, logs = [], []
    if payloads:
        yield _batch(payloads, logs, joints)
    if progress is not None:
        progress(1.0)


def first_message(recording, topic: str):
    """The first payload of ``topic`` decoded (names, frame), or None if there is none."""
    for msg in recording.messages([topic]):
        return cdr.parse_joint_state(msg.data)
    return None
