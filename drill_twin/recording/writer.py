"""The pure MCAP-writing core of the recorder (no ROS): ros2 profile, chunk policy, counts.

The file is what rosbag2's MCAP storage plugin writes on Jazzy:
* profile ``ros2``; one Schema per type, encoding ``ros2msg``, the full definition with its
  dependencies (:mod:`drill_twin.recording.msgdefs`); one Channel per topic, message
  encoding ``cdr``, metadata ``offered_qos_profiles`` (rosbag2 v9 YAML) and
  ``topic_type_hash``;
* a Metadata record ``rosbag2`` holding ``serialized_metadata`` (the bag's metadata.yaml
  content, version 9, ``ros_distro``), written at start and again, complete, at close;
* compressed chunks (zstd by default, lz4 possible), closed when they reach
  ``chunk_size_bytes`` or when their first message is ``chunk_interval_s`` old, whichever
  comes first; every closed chunk is committed to the OS (and fsynced), so a killed
  recorder loses at most the open chunk;
* Message records carry the raw CDR bytes untouched; ``log_time`` = receive time,
  ``publish_time`` = the message's own time where it has one (the caller decides).

A write error (disk full) does not raise: the writer cuts the file back to its last whole
chunk, ends it validly, sets :attr:`failed` and refuses further messages.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import yaml

from drill_twin import __version__
from drill_twin.recording import msgdefs
from drill_twin.recording.lean_messages import lean_messages
from drill_twin.recording.output import OutputPathError, SafeOutput
from drill_twin.recording.offered_qos import dump_profiles, profile_dict

ROSBAG2_VERSION = 9
DEFAULT_CHUNK_BYTES = 1 << 20
DEFAULT_CHUNK_INTERVAL_S = 0.5


@dataclass
class Counts:
    """Messages received by the recorder and written to the file, per topic."""

    received: dict = field(default_factory=dict)
    written: dict = field(default_factory=dict)

    @property
    def total_received(self) -> int:
        return sum(self.received.values())

    @property
    def total_written(self) -> int:
        return sum(self.written.values())

    def lines(self) -> list[str]:
        topics = sorted(set(self.received) | set(self.written))
        out = [f"{t}: received {self.received.get(t, 0)}, written {self.written.get(t, 0)}"
               for t in topics]
        out.append(f"total: received {self.total_received}, written {self.total_written}")
        return out


@dataclass
class _Topic:
    name: str
    type_name: str
    channel_id: int
    qos: list
    type_hash: str


def _compression(name: str):
    from mcap.writer import CompressionType

    table = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
             "none": CompressionType.NONE}
    if name not in table:
        raise ValueError(f"compression must be one of {', '.join(table)}, not {name!r}")
    return table[name]


class RecordingWriter:
    """Write raw CDR messages into a rosbag2-compatible MCAP file (see the module doc).

    ``clock`` (seconds, default ``time.monotonic``) only times the chunk interval; the
    offline writer passes message times instead via ``now_s``.
    """

    def __init__(self, path, overwrite: bool = False, *,
                 chunk_size_bytes: int = DEFAULT_CHUNK_BYTES,
                 chunk_interval_s: float = DEFAULT_CHUNK_INTERVAL_S,
                 compression: str = "zstd", fsync: bool = True, clock=time.monotonic,
                 ros_distro: str | None = None, file_name: str | None = None):
        from mcap.writer import Writer

        if chunk_interval_s <= 0 or chunk_size_bytes <= 0:
            raise ValueError("chunk_interval_s and chunk_size_bytes must be positive")
        kind = _compression(compression)
        self.out = SafeOutput(path, overwrite=overwrite, fsync=fsync)
        self.path = self.out.path
        # the name the bag metadata gives the file (written under a temporary name first)
        self.file_name = file_name or self.path.name
        self.chunk_interval_s = float(chunk_interval_s)
        self.ros_distro = ros_distro or os.environ.get("ROS_DISTRO") or "jazzy"
        self.failed: str | None = None
        self.error: OSError | None = None         # the write error behind ``failed``
        self.closed = False
        self._clock = clock
        self._topics: dict[str, _Topic] = {}
        self._schemas: dict[str, int] = {}
        self._written: dict[str, int] = {}
        self._committed: dict[str, int] = {}
        self._log_range = [None, None]
        self._chunk_opened_at: float | None = None
        self._mcap = Writer(self.out, chunk_size=int(chunk_size_bytes), compression=kind)
        if not self._guard(self._start):
            raise OutputPathError(self.failed) from self.error
        # each message through the lean path (same bytes, a fraction of the Python), or
        # through add_message where the mcap version is not the one it knows
        lean = lean_messages(self._mcap)
        self._add_message = lean.add if lean is not None else self._mcap.add_message

    # ---- public API -------------------------------------------------------------------
    def add_topic(self, topic: str, type_name: str, offered_qos=(), type_hash: str | None = None,
                  definition: str | None = None) -> bool:
        """Register a topic (once). ``offered_qos``: rclpy QoSProfiles or rosbag2 dicts of the
        publishers seen; ``definition`` defaults to the installed ``.msg`` files."""
        if topic in self._topics:
            return True
        if self.failed or self.closed:
            return False
        type_name = msgdefs.canonical_type(type_name)
        qos = [profile_dict(q) for q in offered_qos]
        if type_hash is None:
            type_hash = msgdefs.type_hash(type_name)
        if definition is None:
            definition = msgdefs.full_definition(type_name)
        return self._guard(self._register, topic, type_name, qos, type_hash, definition)

    def has_topic(self, topic: str) -> bool:
        return topic in self._topics

    def write(self, topic: str, data, log_time_ns: int, publish_time_ns: int,
              now_s: float | None = None, sequence: int = 0) -> bool:
        """Append one message to the open chunk; False if the writer has failed or is closed."""
        if self.failed or self.closed:
            return False
        return self._guard(self._write, topic, data, int(log_time_ns), int(publish_time_ns),
                           self._clock() if now_s is None else now_s, sequence)

    def tick(self, now_s: float | None = None) -> None:
        """Close the open chunk if its first message is ``chunk_interval_s`` old (a timer
        calls this so that a quiet topic still reaches the disk)."""
        now = self._clock() if now_s is None else now_s
        opened = self._chunk_opened_at
        if opened is not None and now - opened >= self.chunk_interval_s:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and commit the file so far to disk."""
        if not (self.failed or self.closed):
            self._guard(self._flush)

    def close(self) -> dict:
        """Finish the file (last chunk, final rosbag2 metadata, summary, index, footer).
        Idempotent; returns the written counts per topic."""
        if not self.closed:
            if not self.failed:
                self._guard(self._finish)
            self.closed = True
        return self.written

    @property
    def written(self) -> dict:
        """Messages per topic that are in the file (after a failure: up to the last commit)."""
        return dict(self._committed if self.failed else self._written)

    # ---- internals --------------------------------------------------------------------
    def _guard(self, fn, *args):
        try:
            fn(*args)
            return True
        except OSError as exc:
            from drill_twin.files.atomic import free_space_text

            reason = f"{exc.strerror or exc}, {free_space_text(self.path)}"
            kept = sum(self._committed.values())
            ended = self.out.salvage()
            self.error = exc
            self.failed = (f"write to {self.path} failed ({reason}); recording stopped; the "
                           f"file keeps {kept} messages up to its last whole chunk"
                           + ("" if ended else " (without footer)"))
            return False

    def _start(self) -> None:
        self._mcap.start(profile="ros2", library=f"drill_twin/{__version__} (mcap-python)")
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": self._bag_metadata()})
        self.out.commit()

    def _register(self, topic, type_name, qos, type_hash, definition) -> None:
        if type_name not in self._schemas:
            self._schemas[type_name] = self._mcap.register_schema(
                name=type_name, encoding="ros2msg", data=definition.encode("utf-8"))
        meta = {"offered_qos_profiles": dump_profiles(qos), "topic_type_hash": type_hash}
        cid = self._mcap.register_channel(topic=topic, message_encoding="cdr",
                                          schema_id=self._schemas[type_name], metadata=meta)
        self._topics[topic] = _Topic(topic, type_name, cid, qos, type_hash)
        self._written.setdefault(topic, 0)

    def _write(self, topic, data, log_ns, pub_ns, now, sequence) -> None:
        info = self._topics[topic]
        before = self.out.tell()
        self._add_message(info.channel_id, log_ns, bytes(data), pub_ns, sequence)
        self._written[topic] += 1
        span = self._log_range
        if span[0] is None:
            span[0] = span[1] = log_ns
        elif log_ns < span[0]:
            span[0] = log_ns
        elif log_ns > span[1]:
            span[1] = log_ns
        if self.out.tell() != before:          # the size bound closed a chunk: commit it
            self._commit()
        elif self._chunk_opened_at is None:
            self._chunk_opened_at = now
        elif now - self._chunk_opened_at >= self.chunk_interval_s:
            self._flush()

    def _commit(self) -> None:
        self.out.commit()
        self._committed = dict(self._written)
        self._chunk_opened_at = None

    def _flush(self) -> None:
        self._mcap.flush()
        self._commit()

    def _finish(self) -> None:
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": self._bag_metadata()})
        self._mcap.finish()
        self._committed = dict(self._written)
        self.out.close()

    def _bag_metadata(self) -> str:
        """The bag's metadata (what ``metadata.yaml`` would hold), rosbag2 version 9."""
        lo, hi = self._log_range
        start, duration = (lo or 0), ((hi - lo) if lo is not None else 0)
        count = sum(self._written.values())
        info = {
            "version": ROSBAG2_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {"topic_metadata": {"name": t.name, "type": t.type_name,
                                    "serialization_format": "cdr",
                                    "offered_qos_profiles": t.qos,
                                    "type_description_hash": t.type_hash},
                 "message_count": self._written.get(t.name, 0)}
                for t in self._topics.values()],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.file_name],
            "files": [{"path": self.file_name,
                       "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": count}],
            "custom_data": {"writer": f"drill_twin {__version__}"},
            "ros_distro": self.ros_distro,
        }
        return yaml.safe_dump(info, sort_keys=False, default_flow_style=False)
