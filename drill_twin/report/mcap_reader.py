"""Read one JointState topic of an MCAP file chunk by chunk, as numpy batches.

Fast path (a finished file with message indexes, as rosbag2 and our recorder write): for
each chunk holding the topic, decompress it, take the topic's message offsets from its
Message Index record and decode all payloads at once (:func:`drill_twin.recording.cdr.
decode_joint_states`); the other topics' messages are never parsed. Otherwise (a cut-off
file, or no index) the messages are streamed in blocks. Memory stays one chunk plus one
block, whatever the file size.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drill_twin.recording import cdr
from drill_twin.recording.reader import iter_messages, open_summary

BLOCK_MESSAGES = 20_000
CHUNK_HEAD = struct.Struct("<BQQQQIi")   # opcode, length, start, end, usize, crc, len(compr.)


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


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.decompress(data)
    if compression == "":
        return data
    raise ValueError(f"unsupported chunk compression {compression!r}")


def _read_chunk(f, index) -> bytes:
    f.seek(index.chunk_start_offset)
    raw = f.read(index.chunk_length)
    opcode, _, _, _, usize, _, clen = CHUNK_HEAD.unpack_from(raw, 0)
    at = CHUNK_HEAD.size
    compression = raw[at:at + clen].decode()
    (dlen,) = struct.unpack_from("<Q", raw, at + clen)
    start = at + clen + 8
    return _decompress(compression, raw[start:start + dlen], usize)


def _message_index(f, offset: int) -> np.ndarray:
    """(log_time, offset-in-chunk) pairs of one Message Index record, as an (n, 2) array."""
    f.seek(offset)
    _, length = struct.unpack("<BQ", f.read(9))
    body = f.read(length)
    (size,) = struct.unpack_from("<I", body, 2)
    return np.frombuffer(body, dtype="<u8", count=size // 8, offset=6).reshape(-1, 2)


def _indexed_batches(f, summary, channel_ids, joints, progress):
    chunks = [c for c in summary.chunk_indexes
              if any(cid in c.message_index_offsets for cid in channel_ids)]
    chunks.sort(key=lambda c: (c.message_start_time, c.chunk_start_offset))
    total = sum(c.chunk_length for c in chunks) or 1
    done = 0
    for index in chunks:
        data = _read_chunk(f, index)
        entries = np.concatenate([_message_index(f, index.message_index_offsets[cid])
                                  for cid in channel_ids if cid in index.message_index_offsets])
        entries = entries[np.argsort(entries[:, 0], kind="stable")]
        view = memoryview(data)
        payloads = []
        for off in entries[:, 1].tolist():
            (length,) = struct.unpack_from("<Q", data, off + 1)
            payloads.append(view[off + 31:off + 9 + length])     # 9 header + 22 fixed fields
        if payloads:
            yield _batch([bytes(p) for p in payloads], entries[:, 0].astype(np.int64), joints)
        done += index.chunk_length
        if progress is not None:
            progress(done / total)


def iter_batches(path, topic: str, joints, progress=None):
    """Yield :class:`Batch` es of ``topic`` in log-time order (file order if cut off)."""
    path = Path(path)
    with open(path, "rb") as f:
        _, summary = open_summary(f)
        if summary is not None and summary.chunk_indexes:
            ids = [cid for cid, ch in summary.channels.items() if ch.topic == topic]
            indexed = ids and all(any(cid in c.message_index_offsets
                                      for c in summary.chunk_indexes) for cid in ids)
            if indexed:
                yield from _indexed_batches(f, summary, ids, joints, progress)
                return
    payloads, logs = [], []
    for msg in iter_messages(path, [topic]):
        payloads.append(msg.data)
        logs.append(msg.log_time_ns)
        if len(payloads) >= BLOCK_MESSAGES:
            yield _batch(payloads, logs, joints)
            payloads, logs = [], []
    if payloads:
        yield _batch(payloads, logs, joints)
    if progress is not None:
        progress(1.0)


def first_message(path, topic: str):
    """The first payload of ``topic`` decoded (names, frame), or None if there is none."""
    for msg in iter_messages(path, [topic]):
        return cdr.parse_joint_state(msg.data)
    return None
