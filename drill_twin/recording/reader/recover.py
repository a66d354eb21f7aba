"""A cut-off or damaged recording copied into a finished file, for tools that need a summary."""

from __future__ import annotations

from drill_twin.recording.reader.recording import Recording


def recover_mcap(src, dst, overwrite: bool = False):
    """Copy the usable records of ``src`` (its intact part, damaged chunks left out) into a
    finished file ``dst`` (summary, index), message bytes untouched. Returns the
    :class:`~drill_twin.recording.reader.info.McapInfo` of ``dst``; the source's damage is
    in its ``damage``."""
    from mcap.writer import Writer

    from drill_twin.recording.output import SafeOutput

    recording = Recording(src)
    out = SafeOutput(dst, overwrite=overwrite, fsync=True)
    writer, schema_ids, channel_ids, started = Writer(out), {}, {}, False
    for kind, r, _ in recording.walk():
        if kind == "Header" and not started:
            writer.start(profile=r.profile, library=r.library)
            started = True
        elif kind == "Schema" and r.id not in schema_ids:
            schema_ids[r.id] = writer.register_schema(r.name, r.encoding, r.data)
        elif kind == "Channel" and r.id not in channel_ids:
            channel_ids[r.id] = writer.register_channel(
                r.topic, r.message_encoding, schema_ids.get(r.schema_id, 0), r.metadata)
        elif kind == "Message" and r.channel_id in channel_ids:
            writer.add_message(channel_ids[r.channel_id], r.log_time, r.data,
                               r.publish_time, r.sequence)
        elif kind == "Metadata":
            writer.add_metadata(r.name, r.metadata)
    if not started:
        writer.start(profile="", library="")
    writer.finish()
    out.close()
    info = Recording(out.path).describe()
    info.damage = recording.damage
    return info
