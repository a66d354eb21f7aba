"""CDR (XCDR1, as ROS 2 puts on the wire) for the rig's three message types, vectorised.

Layout rules (OMG CDR): a 4-byte encapsulation header (``00 01`` = little endian), then the
fields, each aligned to its own size counted from the end of that header; strings are a
uint32 length including the NUL, then the bytes; sequences a uint32 count, then the elements
(aligned only when there are elements). Padding bytes carry no meaning (rclpy leaves them
uninitialised), so decoders never compare them.

* ``sensor_msgs/msg/JointState``: stamp (int32 sec, uint32 nanosec), frame_id, name[],
  position[], velocity[], effort[] (float64).
* ``std_msgs/msg/Float64`` and ``rosgraph_msgs/msg/Clock``: 12 bytes each.

Many rows of one layout are encoded or decoded at once with numpy; anything unusual
(big endian, differing names) falls back to a per-message parser.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

ENCAP_LE = b"\x00\x01\x00\x00"
NS_PER_S = 1_000_000_000
ARRAYS = ("position", "velocity", "effort")


def split_ns(ns) -> tuple[np.ndarray, np.ndarray]:
    """Nanoseconds -> (sec int32, nanosec uint32), floor division as builtin_interfaces/Time."""
    ns = np.asarray(ns, dtype=np.int64)
    return (ns // NS_PER_S).astype(np.int32), (ns % NS_PER_S).astype(np.uint32)


def leading_stamp_ns(data: bytes) -> int:
    """The Time at the start of a payload (Header.stamp or Clock.clock) in nanoseconds."""
    fmt = "<iI" if data[1] == 1 else ">iI"
    sec, nsec = struct.unpack_from(fmt, data, 4)
    return sec * NS_PER_S + nsec


def _pad(pos: int, align: int) -> int:
    """Offset of the next ``align``-aligned field at or after ``pos`` (counted past the header)."""
    rel = pos - 4
    return pos + (-rel) % align


@dataclass(frozen=True)
class JointStateLayout:
    """Byte offsets of one JointState shape: ``data[a]`` is where array ``a``'s values start."""

    size: int
    template: bytes          # the structure bytes, zeros at padding, stamp and values
    structure: np.ndarray    # indices of the meaningful non-value bytes (lengths, strings)
    data: dict
    counts: dict


def joint_state_layout(frame_id: bytes, names: list[bytes], counts: dict) -> JointStateLayout:
    buf = bytearray(ENCAP_LE)
    structure = [0, 1]

    def put(blob: bytes, align: int) -> int:
        start = _pad(len(buf), align)
        buf.extend(b"\x00" * (start - len(buf)))
        buf.extend(blob)
        return start

    def put_meaningful(blob: bytes) -> None:
        at = put(blob, 4)
        structure.extend(range(at, at + len(blob)))

    put(b"\x00" * 8, 4)                                   # stamp, filled per row
    put_meaningful(struct.pack("<I", len(frame_id) + 1) + frame_id + b"\x00")
    put_meaningful(struct.pack("<I", len(names)))
    for text in names:
        put_meaningful(struct.pack("<I", len(text) + 1) + text + b"\x00")
    data = {}
    for a in ARRAYS:
        n = int(counts[a])
        put_meaningful(struct.pack("<I", n))
        data[a] = put(b"\x00" * (8 * n), 8) if n else len(buf)
    return JointStateLayout(len(buf), bytes(buf), np.asarray(structure, dtype=np.intp),
                            data, {a: int(counts[a]) for a in ARRAYS})


def encode_joint_states(stamp_ns, names, position, velocity, effort, frame_id: str = ""):
    """Rows of JointState CDR payloads, one per time sample: an (N, size) uint8 array.

    ``position``, ``velocity``, ``effort``: (N, len(names)) arrays [rad, rad/s, N m].
    """
    stamp_ns = np.atleast_1d(np.asarray(stamp_ns, dtype=np.int64))
    values = {a: np.asarray(v, dtype="<f8").reshape(len(stamp_ns), -1)
              for a, v in zip(ARRAYS, (position, velocity, effort))}
    lay = joint_state_layout(frame_id.encode(), [n.encode() for n in names],
                             {a: v.shape[1] for a, v in values.items()})
    rows = np.tile(np.frombuffer(lay.template, dtype=np.uint8), (len(stamp_ns), 1))
    sec, nsec = split_ns(stamp_ns)
    rows[:, 4:8] = sec.astype("<i4").view(np.uint8).reshape(-1, 4)
    rows[:, 8:12] = nsec.astype("<u4").view(np.uint8).reshape(-1, 4)
    for a, v in values.items():
        if v.shape[1]:
            at = lay.data[a]
            rows[:, at:at + 8 * v.shape[1]] = v.view(np.uint8).reshape(len(v), -1)
    return rows


def encode_float64(values) -> np.ndarray:
    """``std_msgs/msg/Float64`` payloads, (N, 12) uint8."""
    v = np.atleast_1d(np.asarray(values, dtype="<f8"))
    rows = np.zeros((len(v), 12), dtype=np.uint8)
    rows[:, :4] = np.frombuffer(ENCAP_LE, dtype=np.uint8)
    rows[:, 4:] = v.view(np.uint8).reshape(-1, 8)
    return rows


def encode_clock(stamp_ns) -> np.ndarray:
    """``rosgraph_msgs/msg/Clock`` payloads, (N, 12) uint8."""
    sec, nsec = split_ns(np.atleast_1d(stamp_ns))
    rows = np.zeros((len(sec), 12), dtype=np.uint8)
    rows[:, :4] = np.frombuffer(ENCAP_LE, dtype=np.uint8)
    rows[:, 4:8] = sec.astype("<i4").view(np.uint8).reshape(-1, 4)
    rows[:, 8:12] = nsec.astype("<u4").view(np.uint8).reshape(-1, 4)
    return rows


def decode_float64(data: bytes) -> float:
    return struct.unpack_from("<d" if data[1] == 1 else ">d", data, 4)[0]


class CdrError(ValueError):
    """A payload is not the CDR of the expected type."""


@dataclass
class JointStateMsg:
    stamp_ns: int
    frame_id: str
    name: list
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def parse_joint_state(data: bytes) -> JointStateMsg:
    """One JointState payload, any endianness, any names (the general, slow path)."""
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        raise CdrError("not a CDR payload (bad encapsulation header)")
    e = "<" if data[1] == 1 else ">"
    pos = 4

    def take(fmt: str, align: int):
        nonlocal pos
        pos = _pad(pos, align)
        out = struct.unpack_from(e + fmt, data, pos)
        pos += struct.calcsize(e + fmt)
        return out

    def string() -> str:
        nonlocal pos
        (n,) = take("I", 4)
        if n == 0 or pos + n > len(data):
            raise CdrError("string runs past the payload")
        text = bytes(data[pos:pos + n - 1]).decode("utf-8")
        pos += n
        return text

    try:
        sec, nsec = take("iI", 4)
        frame_id = string()
        (n_names,) = take("I", 4)
        if n_names > len(data):
            raise CdrError("name[] count exceeds the payload")
        names = [string() for _ in range(n_names)]
        arrays = []
        for _ in ARRAYS:
            (n,) = take("I", 4)
            if n and 8 * n > len(data):
                raise CdrError("array count exceeds the payload")
            arrays.append(np.array(take(f"{n}d", 8) if n else (), dtype=float))
    except struct.error as exc:
        raise CdrError(f"payload too short: {exc}") from None
    return JointStateMsg(sec * NS_PER_S + nsec, frame_id, names, *arrays)


@dataclass
class JointStateBatch:
    """Decoded rows: ``stamp_ns`` (N,), and (N, len(joints)) arrays, NaN where a joint or a
    value is missing."""

    stamp_ns: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def _select(names: list, joints) -> list:
    return [names.index(j) if j in names else -1 for j in joints]


def decode_joint_states(payloads, joints) -> JointStateBatch:
    """Decode many JointState payloads, picking the values of ``joints`` by name.

    Rows that share the first row's length and structure bytes (names, counts) are decoded
    at once with numpy views; the others one by one with :func:`parse_joint_state`.
    """
    n, k = len(payloads), len(joints)
    out = JointStateBatch(np.zeros(n, dtype=np.int64),
                          *(np.full((n, k), np.nan) for _ in ARRAYS))
    lengths = np.fromiter((len(p) for p in payloads), dtype=np.int64, count=n)
    todo = np.ones(n, dtype=bool)
    for size in np.unique(lengths):
        idx = np.flatnonzero(lengths == size)
        first = parse_joint_state(payloads[idx[0]])
        if payloads[idx[0]][1] != 1:
            continue                                   # big endian: slow path below
        lay = joint_state_layout(first.frame_id.encode(), [x.encode() for x in first.name],
                                 {a: len(getattr(first, a)) for a in ARRAYS})
        if lay.size != size:
            continue
        rows = np.frombuffer(b"".join(payloads[i] for i in idx), dtype=np.uint8)
        rows = rows.reshape(len(idx), size)
        ref = np.frombuffer(lay.template, dtype=np.uint8)[lay.structure]
        same = (rows[:, lay.structure] == ref).all(axis=1)
        idx, rows = idx[same], rows[same]
        out.stamp_ns[idx] = (rows[:, 4:8].copy().view("<i4")[:, 0].astype(np.int64) * NS_PER_S
                             + rows[:, 8:12].copy().view("<u4")[:, 0])
        cols = _select(first.name, joints)
        for a in ARRAYS:
            count = lay.counts[a]
            if not count:
                continue
            at = lay.data[a]
            values = rows[:, at:at + 8 * count].copy().view("<f8")
            for j, c in enumerate(cols):
                if 0 <= c < count:
                    getattr(out, a)[idx, j] = values[:, c]
        todo[idx] = False
    for i in np.flatnonzero(todo):
        msg = parse_joint_state(payloads[i])
        out.stamp_ns[i] = msg.stamp_ns
        for j, c in enumerate(_select(msg.name, joints)):
            for a in ARRAYS:
                values = getattr(msg, a)
                if 0 <= c < len(values):
                    getattr(out, a)[i, j] = values[c]
    return out
