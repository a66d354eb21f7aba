"""The MCAP records under the reader: a walk that survives cuts and damage, checked chunks.

Nothing damaged is ever used as data (the way rosbag2's reader treats chunk CRCs):

* every Chunk is decompressed with its stated size as the limit and must give exactly that
  size; its ``uncompressed_crc`` (0: not set) must match; the records inside must parse and
  fill it exactly. Otherwise the chunk is *damaged*: skipped and counted in a
  :class:`Damage`, with the number of messages it held when its Message Index records
  say so;
* the walk over the records of a file stops at the first record that does not fit (a file
  cut off by a kill ends there) and then looks further on for the next whole Chunk: bytes
  it has to pass over are damage too, unless nothing readable follows (a cut);
* the summary is used only when its CRC (``summary_crc`` in the Footer; 0: not set) matches.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field

MAGIC = b"\x89MCAP0\r\n"
(OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_MESSAGE_INDEX,
 OP_CHUNK_INDEX, OP_ATTACHMENT, OP_ATTACHMENT_INDEX, OP_STATISTICS, OP_METADATA,
 OP_METADATA_INDEX, OP_SUMMARY_OFFSET, OP_DATA_END) = range(0x01, 0x10)
RECORD_HEAD = struct.Struct("<BQ")
CHUNK_FIXED = struct.Struct("<QQQI")            # start, end, uncompressed size, crc
FOOTER_BODY = struct.Struct("<QQI")             # summary start, summary offset start, crc
FOOTER_SIZE = RECORD_HEAD.size + FOOTER_BODY.size
COMPRESSIONS = ("", "zstd", "lz4")
# A chunk that says it holds more than this is taken as damaged rather than allocated
# (rosbag2 writes 768 KiB chunks by default, our recorder 1 MiB).
MAX_CHUNK_BYTES = 1 << 30
SCAN_BLOCK = 1 << 20


class McapReadError(ValueError):
    """The file is not an MCAP file (or not one we can read)."""


@dataclass
class Damage:
    """Damaged chunks skipped while reading (each counted once, by its file offset)."""

    chunks: int = 0
    messages: int = 0               # messages in the damaged chunks whose count is known
    unknown: int = 0                # damaged chunks (or gaps) whose message count is unknown
    unlinked: int = 0               # messages on a channel whose definition was lost
    reasons: list = field(default_factory=list)
    _seen: set = field(default_factory=set, repr=False)

    def add(self, offset: int, reason: str, messages: int | None = None) -> None:
        if offset in self._seen:
            return
        self._seen.add(offset)
        self.chunks += 1
        if messages is None:
            self.unknown += 1
        else:
            self.messages += messages
        if len(self.reasons) < 3:
            self.reasons.append(f"byte {offset}: {reason}")

    def __bool__(self) -> bool:
        return bool(self.chunks or self.unlinked)

    @property
    def skipped_text(self) -> str:
        known = self.messages + self.unlinked
        if self.unknown:
            return f"at least {known} messages" if known else "an unknown number of messages"
        return f"{known} message{'s' * (known != 1)}"

    def text(self) -> str:
        """``damaged: 2 chunks, 115 messages skipped (byte 4096: CRC mismatch ...)``."""
        if not self:
            return ""
        where = f" ({'; '.join(self.reasons)})" if self.reasons else ""
        lost = f", {self.unlinked} on channels defined in them" if self.unlinked else ""
        return (f"damaged: {self.chunks} chunk{'s' * (self.chunks != 1)}, "
                f"{self.skipped_text} skipped{lost}{where}")


@dataclass
class ChunkData:
    """A chunk that passed every check: its times, file offset and uncompressed records."""

    offset: int
    start_ns: int
    end_ns: int
    data: bytes
    compression: str = ""


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    """Decompress at most ``size + 1`` bytes; ValueError for any decompression error."""
    if compression == "zstd":
        import zstandard

        try:
            return zstandard.ZstdDecompressor().decompress(data, max_output_size=size + 1)
        except zstandard.ZstdError as exc:
            raise ValueError(str(exc)) from None
    if compression == "lz4":
        import lz4.frame

        try:
            return lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=size + 1)
        except RuntimeError as exc:
            raise ValueError(str(exc)) from None
    return bytes(data)


def check_chunk(raw: bytes, offset: int) -> ChunkData | str:
    """The checked contents of one Chunk record (``raw``: opcode to end), or why not."""
    try:
        opcode, length = RECORD_HEAD.unpack_from(raw, 0)
        if opcode != OP_CHUNK or RECORD_HEAD.size + length != len(raw):
            return "not a whole Chunk record"
        start, end, size, crc = CHUNK_FIXED.unpack_from(raw, 9)
        (clen,) = struct.unpack_from("<I", raw, 37)
        if clen > 8:
            return "bad compression field"
        compression = raw[41:41 + clen].decode("ascii")
        (dlen,) = struct.unpack_from("<Q", raw, 41 + clen)
    except (struct.error, UnicodeDecodeError):
        return "unreadable Chunk header"
    if compression not in COMPRESSIONS:
        return f"unknown compression {compression[:8]!r}"
    at = 49 + clen
    if at + dlen != len(raw):
        return "records length does not match the Chunk length"
    if size > MAX_CHUNK_BYTES:
        return f"implausible uncompressed size {size}"
    try:
        data = _decompress(compression, memoryview(raw)[at:], size)
    except (MemoryError, ValueError) as exc:
        return f"{compression} decompression failed ({' '.join(str(exc).split())[:80]})"
    if len(data) != size:
        return f"decompressed to {len(data)} bytes, not the {size} it states"
    if crc != 0 and zlib.crc32(data) != crc:
        return f"CRC mismatch (stored {crc:#010x}, computed {zlib.crc32(data):#010x})"
    return ChunkData(offset, start, end, data, compression)


def chunk_records(chunk: ChunkData):
    """The (Schema, Channel, Message) records inside a checked chunk, parsed by mcap; raises
    ValueError if they do not parse or do not fill the chunk exactly."""
    from mcap.exceptions import McapError
    from mcap.records import Chunk
    from mcap.stream_reader import breakup_chunk

    plain = Chunk(compression="", data=chunk.data, message_start_time=chunk.start_ns,
                  message_end_time=chunk.end_ns, uncompressed_crc=0,
                  uncompressed_size=len(chunk.data))
    try:
        return breakup_chunk(plain)
    except (McapError, struct.error, ValueError, IndexError, KeyError) as exc:
        raise ValueError(f"records inside do not parse ({type(exc).__name__})") from None


def message_index_count(f, offset: int, size: int) -> int | None:
    """Entries of the Message Index record at ``offset``; None if it is not one."""
    try:
        f.seek(offset)
        head = f.read(15)
        opcode, length = RECORD_HEAD.unpack_from(head, 0)
        (entries,) = struct.unpack_from("<I", head, 11)
    except (struct.error, OSError, ValueError):
        return None
    if opcode != OP_MESSAGE_INDEX or offset + 9 + length > size or entries != length - 6 \
            or entries % 16:
        return None
    return entries // 16


def read_footer(f, size: int) -> tuple[int, int, int] | None:
    """(summary start, summary offset start, summary crc) if the file ends in a Footer."""
    if size < len(MAGIC) * 2 + FOOTER_SIZE:
        return None
    f.seek(size - FOOTER_SIZE - len(MAGIC))
    tail = f.read(FOOTER_SIZE + len(MAGIC))
    opcode, length = RECORD_HEAD.unpack_from(tail, 0)
    if opcode != OP_FOOTER or length != FOOTER_BODY.size or tail[-len(MAGIC):] != MAGIC:
        return None
    return FOOTER_BODY.unpack_from(tail, RECORD_HEAD.size)


def summary_intact(f, size: int, footer) -> bool:
    """The summary section's CRC matches (or is not set) and it lies inside the file."""
    start, _, crc = footer
    foot = size - FOOTER_SIZE - len(MAGIC)
    if not len(MAGIC) < start <= foot:
        return False
    if crc == 0:
        return True
    f.seek(start)
    body = f.read(foot - start + RECORD_HEAD.size + 16)   # up to summary_offset_start
    return zlib.crc32(body) == crc


def _plausible_chunk_at(buf: bytes, i: int, pos: int, size: int) -> bool:
    """Could a Chunk record start at file offset ``pos`` (``buf[i:]`` holds its head)?"""
    try:
        _, length = RECORD_HEAD.unpack_from(buf, i)
        (clen,) = struct.unpack_from("<I", buf, i + 37)
        if pos + 9 + length > size or clen > 4:
            return False
        name = buf[i + 41:i + 41 + clen].decode("ascii")
        (dlen,) = struct.unpack_from("<Q", buf, i + 41 + clen)
    except (struct.error, UnicodeDecodeError):
        return False
    return name in COMPRESSIONS and 49 + clen + dlen == 9 + length


def next_chunk_offset(f, pos: int, size: int) -> int | None:
    """The offset of the next plausible Chunk record after ``pos``, or None."""
    at = pos + 1
    while at < size:
        f.seek(at)
        buf = f.read(SCAN_BLOCK + 64)
        i = buf.find(bytes([OP_CHUNK]))
        while i != -1 and i < SCAN_BLOCK:
            if _plausible_chunk_at(buf, i, at + i, size):
                return at + i
            i = buf.find(bytes([OP_CHUNK]), i + 1)
        at += SCAN_BLOCK
    return None


@dataclass
class Walk:
    """What a walk over the records found besides them: where the whole records end."""

    intact_bytes: int = len(MAGIC)
    footer: bool = False
    gaps: int = 0


def walk_records(f, size: int, damage: Damage, walk: Walk):
    """Yield ``(offset, opcode, raw record)`` of every whole top-level record, in file order.

    A record that does not fit ends the walk unless a whole Chunk follows later (then the
    bytes passed over are counted as damage, their messages unknown)."""
    f.seek(0)
    if f.read(len(MAGIC)) != MAGIC:
        raise McapReadError("not an MCAP file (bad magic)")
    pos = len(MAGIC)
    while True:
        f.seek(pos)
        head = f.read(RECORD_HEAD.size)
        if len(head) < RECORD_HEAD.size:
            walk.intact_bytes = pos
            return
        opcode, length = RECORD_HEAD.unpack_from(head, 0)
        end = pos + RECORD_HEAD.size + length
        known = OP_HEADER <= opcode <= OP_DATA_END or opcode >= 0x80
        if not known or end > size:
            walk.intact_bytes = pos
            resume = next_chunk_offset(f, pos, size)
            if resume is None:
                return                      # cut off here: nothing whole follows
            damage.add(pos, f"{resume - pos} unreadable bytes before the next chunk")
            walk.gaps += 1
            pos = resume
            continue
        if opcode == OP_FOOTER:
            walk.intact_bytes, walk.footer = size if end + len(MAGIC) <= size else end, True
            return
        f.seek(pos)
        yield pos, opcode, f.read(end - pos)
        pos = end


def decode(opcode: int, raw: bytes):
    """The mcap record object of one whole top-level record (``raw``: opcode to end), or
    None for a kind the reader does not use; ValueError if it does not parse."""
    from io import BytesIO

    from mcap.data_stream import ReadDataStream
    from mcap.exceptions import McapError
    from mcap import records as r

    kinds = {OP_HEADER: r.Header, OP_SCHEMA: r.Schema, OP_CHANNEL: r.Channel,
             OP_METADATA: r.Metadata, OP_CHUNK_INDEX: r.ChunkIndex,
             OP_STATISTICS: r.Statistics, OP_METADATA_INDEX: r.MetadataIndex}
    if opcode not in kinds and opcode != OP_MESSAGE:
        return None
    body = raw[RECORD_HEAD.size:]
    stream = ReadDataStream(BytesIO(body))
    try:
        rec = r.Message.read(stream, len(body)) if opcode == OP_MESSAGE \
            else kinds[opcode].read(stream)
    except (McapError, struct.error, ValueError, IndexError, KeyError) as exc:
        raise ValueError(f"unreadable record ({type(exc).__name__})") from None
    return rec
