"""The recorder's lean message path writes what mcap's own ``add_message`` writes.

:mod:`drill_twin.recording.lean_messages` appends Message records to the mcap writer's open
chunk itself. Two files of the same messages, one through the lean path and one through
``Writer.add_message``, must be the same bytes: chunks, message indexes, statistics,
summary. The messages are out of order in time, on several channels, of many sizes, so
that chunks close on their size and the index and time ranges are not trivially sorted.
"""

import io
import random

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from drill_twin.recording.lean_messages import LeanMessages, lean_messages
from drill_twin.recording.writer import RecordingWriter


def _messages(n: int = 3000, seed: int = 7):
    rng = random.Random(seed)
    t = 1_700_000_000_000_000_000
    out = []
    for i in range(n):
        t += rng.choice((0, 0, 1, 7, 999, 1000, 250_000, 2_000_000))    # ties, tiny steps
        back = rng.choice((1, 3, 4_000_000, 50_000_000)) if i % 17 == 5 else 0
        log = t - back                  # some go back in time: a little, or before the start
        out.append((rng.randrange(1, 4), log, rng.randbytes(rng.randrange(0, 300)),
                    log - rng.randrange(0, 1000), rng.randrange(0, 2 ** 32)))
    return out


def _file(lean: bool, messages, chunk_size: int, compression) -> bytes:
    stream = io.BytesIO()
    w = Writer(stream, chunk_size=chunk_size, compression=compression)
    w.start(profile="ros2", library="test")
    sid = w.register_schema(name="std_msgs/msg/Float64", encoding="ros2msg", data=b"float64 data")
    for topic in ("/a", "/b", "/c"):
        w.register_channel(topic=topic, message_encoding="cdr", schema_id=sid)
    fast = lean_messages(w) if lean else None
    assert (fast is not None) == lean
    for channel_id, log, data, pub, seq in messages:
        if fast is not None:
            fast.add(channel_id, log, data, pub, seq)
        else:
            w.add_message(channel_id=channel_id, log_time=log, data=data, publish_time=pub,
                          sequence=seq)
    w.finish()
    return stream.getvalue()


@pytest.mark.parametrize("chunk_size", [512, 4096, 1 << 20])
@pytest.mark.parametrize("compression", [CompressionType.ZSTD, CompressionType.NONE])
def test_the_lean_path_writes_the_same_file_as_add_message(chunk_size, compression):
    messages = _messages()
    lean, plain = (_file(x, messages, chunk_size, compression) for x in (True, False))
    assert lean == plain
    reader = make_reader(io.BytesIO(lean))
    stats = reader.get_summary().statistics
    assert stats.message_count == len(messages)
    assert stats.message_start_time == min(m[1] for m in messages)
    assert stats.message_end_time == max(m[1] for m in messages)
    if chunk_size == 512:
        assert stats.chunk_count > 10


def test_the_recording_writer_takes_the_lean_path_and_falls_back_without_it(tmp_path,
                                                                            monkeypatch):
    w = RecordingWriter(tmp_path / "a.mcap")
    assert isinstance(getattr(w._add_message, "__self__", None), LeanMessages)
    w.close()
    # an mcap without the state the lean path knows: add_message, and a file all the same
    monkeypatch.setattr("drill_twin.recording.writer.lean_messages", lambda _w: None)
    w = RecordingWriter(tmp_path / "b.mcap")
    assert w._add_message == w._mcap.add_message
    w.add_topic("/x", "std_msgs/msg/Float64")
    assert w.write("/x", b"\x00\x01\x00\x00" + bytes(8), 5, 5)
    w.close()
    with open(tmp_path / "b.mcap", "rb") as f:
        assert sum(1 for _ in make_reader(f).iter_messages()) == 1


def test_a_writer_without_chunks_gets_no_lean_path():
    w = Writer(io.BytesIO(), use_chunking=False)
    w.start(profile="ros2", library="test")
    assert lean_messages(w) is None
