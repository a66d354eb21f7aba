"""The writing core alone: chunk bounds, bad output paths, a full disk (injected and real)."""

import errno
import os
import subprocess

import numpy as np
import pytest

from drill_twin.recording import cdr, output
from drill_twin.recording.output import OutputPathError
from drill_twin.recording.reader import describe, iter_messages
from drill_twin.recording.writer import RecordingWriter

TOPIC, TYPE = "/drill/joint_states", "sensor_msgs/msg/JointState"


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def _rows(n, start=0):
    i = np.arange(start, start + n)
    return cdr.encode_joint_states(i * 1_000_000, ["rotary_table", "bit"],
                                   np.column_stack([i, -i]), np.column_stack([0.5 * i, i]),
                                   np.column_stack([i, i]))


def _writer(path, clock=None, **kw):
    w = RecordingWriter(path, clock=clock or FakeClock(), **kw)
    w.add_topic(TOPIC, TYPE)
    return w


def _on_disk(path):
    return [cdr.parse_joint_state(m.data).velocity[1] for m in iter_messages(path, [TOPIC])]


def test_open_chunk_reaches_the_disk_after_the_interval_without_more_messages(tmp_path):
    clock = FakeClock()
    w = _writer(tmp_path / "a.mcap", clock, chunk_interval_s=0.5)
    for i, row in enumerate(_rows(10)):
        clock.now = 0.01 * i
        w.write(TOPIC, row, i, i)
    w.tick()
    assert _on_disk(w.path) == []                  # still in the open chunk
    clock.now = 0.49
    w.tick()
    assert _on_disk(w.path) == []
    clock.now = 0.5                                # the first message is 0.5 s old
    w.tick()
    assert _on_disk(w.path) == list(range(10))
    assert not describe(w.path).complete           # not finished: no summary yet
    w.close()
    assert describe(w.path).complete


def test_size_bound_closes_chunks_between_ticks(tmp_path):
    w = _writer(tmp_path / "a.mcap", chunk_size_bytes=4000, chunk_interval_s=1e9)
    rows = _rows(500)
    for i, row in enumerate(rows):
        w.write(TOPIC, row, i, i)
    visible = len(_on_disk(w.path))
    per_chunk = 4000 // (rows.shape[1] + 31) + 1
    assert 500 - per_chunk <= visible < 500
    w.close()
    assert len(_on_disk(w.path)) == 500 == w.written[TOPIC]


def test_output_path_is_checked_before_anything_is_written(tmp_path):
    existing = tmp_path / "run.mcap"
    existing.write_bytes(b"keep me")
    with pytest.raises(OutputPathError, match="exists; pass --overwrite"):
        RecordingWriter(existing)
    assert existing.read_bytes() == b"keep me"
    with pytest.raises(OutputPathError, match="is a directory"):
        RecordingWriter(tmp_path)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(OutputPathError, match="cannot create the folder"):
        RecordingWriter(blocker / "sub" / "run.mcap")
    w = RecordingWriter(existing, overwrite=True)
    w.close()
    assert describe(existing).complete


def _fill(w, clock, limit=100_000):
    """Write until the writer fails; returns the rows offered."""
    rows = _rows(limit)
    for i, row in enumerate(rows):
        clock.now = 0.01 * i
        if not w.write(TOPIC, row, i, i):
            return i
        w.tick()
    raise AssertionError("the disk never filled")


def _check_salvaged(w, offered):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    assert w.failed and "No space left on device" in w.failed and "recording stopped" in w.failed
    kept = w.written[TOPIC]
    assert 0 < kept < offered
    assert not w.write(TOPIC, _rows(1)[0], 0, 0)       # stopped for good
    assert _on_disk(w.path) == list(range(kept))       # the prefix, in order
    with AnyReader([w.path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
        got = [r.deserialize(raw, c.msgtype).velocity[1] for c, _, raw in r.messages()]
    assert got == list(range(kept))                    # ended validly: rosbags scans it


def test_injected_disk_full_keeps_a_readable_file(tmp_path, monkeypatch):
    budget = 60_000
    real_write = os.write

    def write(fd, data):
        if os.fstat(fd).st_size + len(data) > budget:  # a disk with `budget` bytes
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_write(fd, data)

    monkeypatch.setattr(output.os, "write", write)
    clock = FakeClock()
    w = _writer(tmp_path / "a.mcap", clock, chunk_interval_s=0.2)
    offered = _fill(w, clock)
    w.close()
    _check_salvaged(w, offered)


@pytest.fixture
def tiny_tmpfs(tmp_path):
    mnt = tmp_path / "tiny"
    mnt.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=192k", "tmpfs", str(mnt)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=False)


def test_real_disk_full_on_a_tiny_tmpfs(tiny_tmpfs):
    clock = FakeClock()
    w = _writer(tiny_tmpfs / "run.mcap", clock, chunk_interval_s=0.2)
    offered = _fill(w, clock)
    w.close()
    _check_salvaged(w, offered)
