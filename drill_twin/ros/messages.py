"""Message <-> number conversions of the topic contract (:mod:`drill_twin.live.topics`)."""

from __future__ import annotations

import math
import struct

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from drill_twin.live.topics import JOINT_NAMES, MEASUREMENT_JOINTS

NS_PER_S = 1_000_000_000


def time_msg(t_ns: int) -> Time:
    return Time(sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S)


def stamp_ns(stamp) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def clock_msg(t_ns: int) -> Clock:
    return Clock(clock=time_msg(t_ns))


def set_stamp(stamp: Time, t_ns: int) -> None:
    """Write ``t_ns`` into an existing Time in place (no new message objects per publish)."""
    stamp.sec, stamp.nanosec = divmod(t_ns, NS_PER_S)


def new_joint_state() -> JointState:
    """The simulator's one JointState: names set, two entries per array, reused by
    :func:`fill_joint_state` (publish serialises synchronously, so reuse is safe)."""
    msg = JointState()
    msg.name = list(JOINT_NAMES)
    msg.position = msg.velocity = msg.effort = [0.0, 0.0]    # each becomes its own array
    return msg


def fill_joint_state(msg: JointState, t_ns: int, table_angle_rad: float, bit_angle_rad: float,
                     table_speed_rad_s: float, bit_speed_rad_s: float, surface_torque_nm: float,
                     bit_torque_nm: float) -> JointState:
    """Write one plant state into ``msg`` from :func:`new_joint_state`, in place."""
    set_stamp(msg.header.stamp, t_ns)
    position, velocity, effort = msg.position, msg.velocity, msg.effort
    position[0], position[1] = table_angle_rad, bit_angle_rad
    velocity[0], velocity[1] = table_speed_rad_s, bit_speed_rad_s
    effort[0], effort[1] = surface_torque_nm, bit_torque_nm
    return msg


class JointStateBytes:
    """Reads a serialised JointState in the simulator's own layout without building message
    objects: little-endian CDR, empty ``frame_id``, the contract's joint names, two values per
    array. ``read(data)`` gives ``(sec, nanosec, 6 values)``, or None for any other payload
    (the caller then deserialises it the general way). Padding bytes are not compared:
    they carry no meaning (see :mod:`drill_twin.recording.cdr`). ``names``: another pair of
    joints in the same layout (:data:`~drill_twin.live.topics.AXIAL_JOINTS`: hook, bit)."""

    def __init__(self, names=JOINT_NAMES):
        import struct

        from drill_twin.recording.cdr import ARRAYS, joint_state_layout

        lay = joint_state_layout(b"", [n.encode() for n in names], dict.fromkeys(ARRAYS, 2))
        self.size = lay.size
        # the meaningful bytes (not the padding) as one little-endian integer: read()
        # compares them with one AND and one compare
        mask = bytearray(lay.size)
        for at in lay.structure.tolist():
            mask[at] = 0xFF
        self._mask = int.from_bytes(mask, "little")
        self._expected = int.from_bytes(lay.template, "little") & self._mask
        fmt, pos = "<4xiI", 12
        for a in ARRAYS:
            fmt += f"{lay.data[a] - pos}x2d"
            pos = lay.data[a] + 16
        self._values = struct.Struct(fmt)
        self._buf = bytearray(lay.template)      # the writer's one buffer (pack)
        self._stamp = struct.Struct("<iI")
        self._pairs = tuple(lay.data[a] for a in ARRAYS)
        self._pair = struct.Struct("<2d")

    def pack(self, t_ns: int, table_angle_rad: float, bit_angle_rad: float,
             table_speed_rad_s: float, bit_speed_rad_s: float, surface_torque_nm: float,
             bit_torque_nm: float) -> bytes:
        """The simulator's state as CDR bytes (what :func:`fill_joint_state` serialises to,
        with zero padding), for ``publish`` without a message object; :meth:`read` inverts it."""
        buf, pair = self._buf, self._pair
        self._stamp.pack_into(buf, 4, *divmod(t_ns, NS_PER_S))
        at_p, at_v, at_e = self._pairs
        pair.pack_into(buf, at_p, table_angle_rad, bit_angle_rad)
        pair.pack_into(buf, at_v, table_speed_rad_s, bit_speed_rad_s)
        pair.pack_into(buf, at_e, surface_torque_nm, bit_torque_nm)
        return bytes(buf)

    def read(self, data: bytes):
        if len(data) != self.size or \
                int.from_bytes(data, "little") & self._mask != self._expected:
            return None
        return self._values.unpack_from(data)

    def read_all(self, data) -> tuple | None:
        """Many states in this layout, back to back (``size`` bytes each), at once: (stamps
        [ns] as int64, the 6 values of each as an (n, 6) float64 array), the numbers
        :meth:`read` gives one by one; None if any of them is not in this layout."""
        import numpy as np

        rows = np.frombuffer(data, dtype=np.uint8)
        if rows.size % self.size:
            return None
        rows = rows.reshape(-1, self.size)
        mask = np.frombuffer(self._mask.to_bytes(self.size, "little"), dtype=np.uint8)
        expected = np.frombuffer(self._expected.to_bytes(self.size, "little"), dtype=np.uint8)
        if not np.array_equal(rows & mask, np.broadcast_to(expected, rows.shape)):
            return None
        sec = rows[:, 4:8].copy().view("<i4")[:, 0].astype(np.int64)
        nanosec = rows[:, 8:12].copy().view("<u4")[:, 0].astype(np.int64)
        values = np.concatenate([rows[:, at:at + 16].copy().view("<f8")
                                 for at in self._pairs], axis=1)
        return sec * NS_PER_S + nanosec, values


CDR_LE = b"\x00\x01\x00\x00"        # encapsulation header: plain CDR, little endian
_CLOCK = struct.Struct("<4siI")
_FLOAT64 = struct.Struct("<4sd")


def clock_bytes(t_ns: int) -> bytes:
    """A ``rosgraph_msgs/Clock`` at ``t_ns`` as CDR bytes (what :func:`clock_msg` serialises to)."""
    return _CLOCK.pack(CDR_LE, *divmod(t_ns, NS_PER_S))


def float64_bytes(value: float) -> bytes:
    """A ``std_msgs/Float64`` as CDR bytes (what ``Float64(data=value)`` serialises to)."""
    return _FLOAT64.pack(CDR_LE, value)


def read_float64(data: bytes) -> float:
    """The value of a serialised ``std_msgs/Float64``: little-endian CDR without building a
    message, any other encoding the general way."""
    if len(data) == _FLOAT64.size and data[:4] == CDR_LE:
        return _FLOAT64.unpack(data)[1]
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64

    try:
        return float(deserialize_message(data, Float64).data)
    except Exception:            # a payload no Float64 reads: a bad value, not a dead node
        return math.nan


class BadJointState(ValueError):
    """A JointState that does not follow the contract (names, lengths, finite values)."""


def read_joint_state(msg: JointState) -> tuple[int, float, float, float]:
    """(stamp [ns], table speed [rad/s], bit speed [rad/s], surface torque [N m]).

    Raises :class:`BadJointState` if the message breaks the contract.
    """
    if tuple(msg.name) != JOINT_NAMES:
        raise BadJointState(f"joint names {list(msg.name)} are not {list(JOINT_NAMES)}")
    if len(msg.velocity) != 2 or len(msg.effort) != 2:
        raise BadJointState(f"expected 2 velocities and 2 efforts, got {len(msg.velocity)} "
                            f"and {len(msg.effort)}")
    w_rt, w_b, surface = float(msg.velocity[0]), float(msg.velocity[1]), float(msg.effort[0])
    if not (math.isfinite(w_rt) and math.isfinite(w_b) and math.isfinite(surface)):
        raise BadJointState(f"non-finite state: speeds {w_rt}, {w_b}, surface torque {surface}")
    return stamp_ns(msg.header.stamp), w_rt, w_b, surface


def diagnostics_msg(t_ns: int, name: str, level_warn: bool, message: str,
                    values: dict) -> DiagnosticArray:
    status = DiagnosticStatus(
        level=DiagnosticStatus.WARN if level_warn else DiagnosticStatus.OK, name=name,
        message=message, hardware_id="drill_twin",
        values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
    arr = DiagnosticArray(status=[status])
    arr.header.stamp = time_msg(t_ns)
    return arr


def _slots(location: str):
    """The channels of ``location`` (their rows say where each sits in a message)."""
    from drill_twin.sensors.channels import at

    return at(location)


class MeasurementBytes:
    """Measurement messages of one location's topic as CDR bytes (little endian, empty
    ``frame_id``), filled per message without building message objects (rclpy publishes bytes
    as they are). ``/drill/surface_measurements``: joint ``rotary_table``, each surface
    channel one value in its array (table speed: velocity, surface torque: effort) or empty.
    ``/drill/downhole_measurements``: one entry per channel with a sample, named after it,
    its value in ``position`` (velocity and effort empty). :func:`measurement_msg` is the same
    message as an object."""

    def __init__(self, location: str = "surface"):
        import struct

        self.location = location
        self.channels = _slots(location)
        self._layouts = {}
        self._stamp, self._value = struct.Struct("<iI"), struct.Struct("<d")

    def _layout(self, present: tuple):
        from drill_twin.recording.cdr import joint_state_layout

        names, counts, arrays = _message_shape(self.location, self.channels, present)
        lay = joint_state_layout(b"", [n.encode() for n in names], counts)
        at = {}
        for c, array in arrays:
            at[c] = lay.data[array] + 8 * sum(1 for d, a in arrays if a == array and d < c)
        return bytearray(lay.template), tuple(at[i] for i in sorted(at))

    def pack(self, t_ns: int, *values) -> bytes:
        """One message: ``values`` one per channel of the location, in table order (None: no
        sample of that channel at this stamp)."""
        present = tuple(v is not None for v in values)
        layout = self._layouts.get(present)
        if layout is None:
            layout = self._layouts[present] = self._layout(present)
        buf, offsets = layout
        self._stamp.pack_into(buf, 4, *divmod(t_ns, NS_PER_S))
        for at, value in zip(offsets, (v for v in values if v is not None)):
            self._value.pack_into(buf, at, value)
        return bytes(buf)


def _message_shape(location, channels, present):
    """(joint names, array counts, [(channel index, array)] of the present channels)."""
    if location == "surface":
        arrays = [(i, c.joint_slot[1]) for i, (c, p) in enumerate(zip(channels, present)) if p]
        counts = {a: sum(1 for _i, b in arrays if b == a) for a in ("position", "velocity",
                                                                     "effort")}
        return MEASUREMENT_JOINTS, counts, arrays
    names = [c.name for c, p in zip(channels, present) if p]
    arrays = [(i, "position") for i, p in enumerate(present) if p]
    return names, {"position": len(names), "velocity": 0, "effort": 0}, arrays


def measurement_msg(t_ns: int, *values, location: str = "surface") -> JointState:
    """One measurement message of ``location``'s topic (see :class:`MeasurementBytes`):
    ``values`` one per channel of the location, None where it has no sample (the surface:
    the speed sample in ``velocity``, the torque sample in ``effort``, each empty when
    None)."""
    channels = _slots(location)
    names, _counts, arrays = _message_shape(location, channels,
                                            tuple(v is not None for v in values))
    msg = JointState(name=list(names))
    set_stamp(msg.header.stamp, t_ns)
    for i, array in arrays:
        getattr(msg, array).append(float(values[i]))
    return msg


def read_measurement(msg: JointState, location: str = "surface") -> tuple:
    """(stamp [ns], then one value or None per channel of ``location`` in table order) of
    one measurement message: on the surface topic (stamp, table speed, surface torque).
    Raises :class:`BadJointState` if it breaks the contract (joint names, array lengths, a
    non-finite value)."""
    channels = _slots(location)
    if location != "surface":
        return _read_named(msg, channels)
    if tuple(msg.name) != MEASUREMENT_JOINTS:
        raise BadJointState(f"joint names {list(msg.name)} are not {list(MEASUREMENT_JOINTS)}")
    values = {}
    for field in dict.fromkeys(c.joint_slot[1] for c in channels):   # arrays in table order
        array = getattr(msg, field)
        if len(array) > 1:
            raise BadJointState(f"{len(array)} {field} values for one joint")
        value = float(array[0]) if len(array) else None
        if value is not None and not math.isfinite(value):
            raise BadJointState(f"non-finite {field} {value}")
        values[field] = value
    return (stamp_ns(msg.header.stamp),) + tuple(values[c.joint_slot[1]] for c in channels)


def _read_named(msg, channels) -> tuple:
    names = [c.name for c in channels]
    if len(msg.velocity) or len(msg.effort):
        raise BadJointState("a downhole message carries its values in position only")
    if len(msg.position) != len(msg.name):
        raise BadJointState(f"{len(msg.name)} names but {len(msg.position)} values")
    values = dict.fromkeys(names)
    for name, value in zip(msg.name, msg.position):
        if name not in values:
            raise BadJointState(f"unknown channel {name!r}; channels: {', '.join(names)}")
        if values[name] is not None:
            raise BadJointState(f"channel {name} given twice")
        if not math.isfinite(value):
            raise BadJointState(f"non-finite {name} {value}")
        values[name] = float(value)
    return (stamp_ns(msg.header.stamp),) + tuple(values[n] for n in names)
