"""The one way to read MCAP recordings: streaming, cut-off files, damaged chunks skipped.

    from drill_twin.recording.reader import Recording, describe
    rec = Recording("run.mcap")                 # McapReadError if it is not MCAP
    info = rec.describe()                       # topics, counts, times, state
    for msg in rec.messages(["/drill/joint_states"]):   # RawMessage, log-time order
        ...
    for batch in rec.joint_state_batches("/drill/joint_states", ("rotary_table", "bit")):
        ...                                     # numpy arrays, chunk by chunk
    if rec.damage:                              # what was skipped, counted once per chunk
        print(rec.damage.text())                # "damaged: 2 chunks, 115 messages skipped (...)"

A finished file (intact summary) is read through its chunk index in log-time order; a
cut-off one (no summary) or one whose summary fails its CRC by walking its records, in file
order, up to its last whole record, resuming at the next whole chunk after damage. Every
chunk's size, decompression and CRC are checked before any of its records is used, as
rosbag2's reader does: a damaged chunk is skipped and counted (its messages from its Message
Index records when they are readable, else "unknown"), never used as data. The module-level
functions (``describe``, ``iter_messages``, ...) are one-pass shorthands.
"""

from __future__ import annotations

from drill_twin.recording.reader.info import McapInfo, TopicInfo
from drill_twin.recording.reader.joint_states import Batch
from drill_twin.recording.reader.records import Damage, McapReadError
from drill_twin.recording.reader.recording import RawMessage, Recording
from drill_twin.recording.reader.recover import recover_mcap


def describe(path, verify: bool = False) -> McapInfo:
    """:meth:`Recording.describe` of ``path``."""
    return Recording(path).describe(verify)


def iter_messages(path, topics=None):
    """:class:`RawMessage` s of ``topics`` (all if None) of one pass over ``path``."""
    return Recording(path).messages(topics)


def iter_batches(path, topic: str, joints, progress=None):
    return Recording(path).joint_state_batches(topic, joints, progress)


def first_message(path, topic: str):
    return Recording(path).first_joint_state(topic)


__all__ = ["Batch", "Damage", "McapInfo", "McapReadError", "RawMessage", "Recording",
           "TopicInfo", "describe", "first_message", "iter_batches", "iter_messages",
           "recover_mcap"]
