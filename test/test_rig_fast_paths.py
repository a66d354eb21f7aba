"""The simulator's fast paths give what the plain paths gave: batched physics steps,
kernels loaded ahead, and the JointState and Clock messages reused between publishes."""

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from drill_twin.case import load_case
from drill_twin.physics import Plant
from drill_twin.ros import messages as m


def _snapshot(plant):
    return plant.state.copy(), plant.history.copy(), plant.steps


@pytest.mark.parametrize("model", ("lumped", "distributed"))
def test_batched_steps_equal_single_steps_bit_for_bit(model):
    case = load_case("case2")
    batched, single = Plant(case, model, 1e-3), Plant(case, model, 1e-3)
    stuck = 0
    for k in range(600):                       # 6 s of 100 Hz control: stick and breakaway
        torque = 9250.0 + 900.0 * np.sin(0.05 * k)
        batched.step(torque, 10)
        for _ in range(10):
            single.step(torque)
        stuck += batched.bit_stuck
        assert np.array_equal(batched.state, single.state), k
        assert np.array_equal(batched.history, single.history), k
        assert batched.torques_nm() == single.torques_nm()
    assert batched.steps == single.steps == 6000
    assert stuck > 0                           # the run did stick


@pytest.mark.parametrize("model", ("lumped", "distributed"))
def test_load_kernels_leaves_the_plant_as_it_was(model):
    plant = Plant(load_case("case2"), model, 1e-3)
    plant.step(9000.0, 25)
    before = _snapshot(plant)
    plant.load_kernels()
    after = _snapshot(plant)
    assert np.array_equal(before[0], after[0]) and np.array_equal(before[1], after[1])
    assert before[2] == after[2]


def _fresh_joint_state(t_ns, values) -> JointState:
    msg = JointState(name=["rotary_table", "bit"], position=list(values[0:2]),
                     velocity=list(values[2:4]), effort=list(values[4:6]))
    msg.header.stamp = m.time_msg(t_ns)
    return msg


def _meaning(data: bytes) -> bytes:
    """The bytes of a serialised simulator-layout JointState that carry meaning: rclpy's
    serialiser leaves the CDR padding as it finds the buffer (not always zero)."""
    from drill_twin.live.topics import JOINT_NAMES
    from drill_twin.recording.cdr import ARRAYS, joint_state_layout

    lay = joint_state_layout(b"", [n.encode() for n in JOINT_NAMES], dict.fromkeys(ARRAYS, 2))
    assert len(data) == lay.size
    at = [*lay.structure.tolist(), *range(4, 12)]          # the structure and the stamp
    for a in ARRAYS:
        at.extend(range(lay.data[a], lay.data[a] + 16))   # and the two values of each array
    return bytes(data[i] for i in sorted(at))


def test_reused_joint_state_serialises_like_a_fresh_one():
    msg = m.new_joint_state()
    rows = [(0, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)),
            (1_999_999_999, (1.5, -2.25, 5.0, 0.0, 1.0e4, -3.5e3)),
            (12_000_000_001, (float("nan"), 7.0, -1.0, 2.0, 3.0, 4.0))]
    for t_ns, values in rows:
        filled = m.fill_joint_state(msg, t_ns, *values)
        assert filled is msg
        assert _meaning(serialize_message(msg)) == \
            _meaning(serialize_message(_fresh_joint_state(t_ns, values)))
        assert m.stamp_ns(msg.header.stamp) == t_ns


def test_reused_clock_serialises_like_a_fresh_one():
    msg = Clock()
    for t_ns in (0, 10_000_000, 3_600_000_000_123):
        m.set_stamp(msg.clock, t_ns)
        assert serialize_message(msg) == serialize_message(m.clock_msg(t_ns))


def _serialised(t_ns, values, frame_id="", names=("rotary_table", "bit")) -> bytes:
    msg = _fresh_joint_state(t_ns, values)
    msg.header.frame_id, msg.name = frame_id, list(names)
    return serialize_message(msg)


def test_joint_state_bytes_reads_the_simulator_layout_and_nothing_else():
    reader = m.JointStateBytes()
    values = (0.25, -1.5, 5.2, 0.0, 1.2e4, -7.0e3)
    row = reader.read(_serialised(3_000_000_007, values))
    assert row == (3, 7, *values)
    assert reader.read(_serialised(0, values, frame_id="base")) is None
    assert reader.read(_serialised(0, values, names=("rotary_table", "bot"))) is None
    assert reader.read(_serialised(0, values, names=("table", "bit"))) is None
    three = JointState(name=["rotary_table", "bit", "x"], position=[1.0, 2.0, 3.0],
                       velocity=[1.0, 2.0, 3.0], effort=[1.0, 2.0, 3.0])
    assert reader.read(serialize_message(three)) is None
    big_endian = bytearray(_serialised(0, values))
    big_endian[1] = 0
    assert reader.read(bytes(big_endian)) is None


def test_monitor_stores_any_layout_and_counts_bad_states():
    import rclpy

    from drill_twin.ros.nodes.monitor_node import MonitorNode

    ctx = rclpy.Context()
    rclpy.init(args=[], context=ctx)
    monitor = MonitorNode(expected_states=10, context=ctx)
    try:
        a, b = (1.0, 2.0, 3.0, 4.0, 5.0, 6.0), (-1.0, -2.0, -3.0, -4.0, -5.0, -6.0)
        monitor.take_state(_serialised(10_000_000, a))                      # fast path
        monitor.take_state(_serialised(20_000_000, b, frame_id="world"))    # general path
        short = JointState(name=["rotary_table"], position=[1.0], velocity=[1.0], effort=[1.0])
        monitor.take_state(serialize_message(short))
        assert list(monitor.stamps_ns) == [10_000_000, 20_000_000]
        assert list(monitor.values) == [*a, *b]
        assert monitor.bad_states == 1
    finally:
        monitor.destroy_node()
        rclpy.shutdown(context=ctx)


def test_read_all_gives_what_read_gives_one_by_one_and_refuses_any_other_layout():
    reader = m.JointStateBytes()
    rng = np.random.default_rng(7)
    stamps = [-1_000_000_000, 0, 7, *rng.integers(0, 10 ** 13, 40).tolist()]
    rows = [rng.normal(0.0, 1e4, 6).tolist() for _ in stamps]
    rows[3][2], rows[4][5] = float("nan"), float("-inf")
    blobs = [reader.pack(t, *v) for t, v in zip(stamps, rows)]
    got_stamps, got_values = reader.read_all(b"".join(blobs))
    for blob, t, v in zip(blobs, got_stamps.tolist(), got_values):
        sec, nanosec, *one = reader.read(blob)
        assert t == sec * m.NS_PER_S + nanosec
        assert np.array(one).tobytes() == v.tobytes()          # bit for bit, NaN included
    assert got_stamps.tolist() == stamps
    other = _serialised(0, rows[0], frame_id="base")
    assert reader.read_all(b"".join(blobs[:3]) + other) is None
    assert reader.read_all(b"".join(blobs[:3]) + b"\x00") is None
    assert [len(x) for x in reader.read_all(b"")] == [0, 0]


def test_monitor_keeps_the_simulators_own_states_in_order_with_the_others(monkeypatch):
    import rclpy

    from drill_twin.ros.nodes import monitor_node
    from drill_twin.ros.nodes.monitor_node import MonitorNode

    monkeypatch.setattr(monitor_node, "OWN_BYTES", 64 * m.JointStateBytes().size)
    ctx = rclpy.Context()
    rclpy.init(args=[], context=ctx)
    monitor = MonitorNode(expected_states=4000, read_states=False, context=ctx)
    try:
        assert monitor.state_sub is None and monitor.axial_sub is None
        pack = m.JointStateBytes().pack
        expect_stamps, expect_values = [], []
        for k in range(3000):                   # past OWN_BYTES: read in slices meanwhile
            values = (0.5 * k, -k, 1.0, 2.0, 3e3 + k, -4.0)
            if k % 1000 == 999:                 # another layout, through take_state
                monitor.take_state(_serialised(k * 10_000_000, values, frame_id="world"))
            else:
                monitor.take_own_state(pack(k * 10_000_000, *values))
            expect_stamps.append(k * 10_000_000)
            expect_values.extend(values)
        assert len(monitor._own) < monitor_node.OWN_BYTES      # the slices were read
        assert monitor.states == 3000 and not monitor.done.done()
        assert list(monitor.stamps_ns) == expect_stamps
        assert list(monitor.values) == expect_values
        assert monitor.sim_time_s == 29.99 and monitor.bad_states == 0
    finally:
        monitor.destroy_node()
        rclpy.shutdown(context=ctx)


def test_state_row_is_the_four_reads_and_the_torques():
    case = load_case("case2")
    for model in ("lumped", "distributed", "multi_section"):
        plant = Plant(case, model, 1e-3)
        for k in range(300):
            plant.step(9250.0 + 900.0 * np.sin(0.05 * k), 10)
            row = plant.state_row()
            reads = (plant.table_angle_rad, plant.bit_angle_rad, plant.table_speed_rad_s,
                     plant.bit_speed_rad_s, *plant.torques_nm())
            assert all(type(x) is float for x in row), model
            assert np.array(row).tobytes() == np.array(reads).tobytes(), (model, k)


STATES = [(0, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)),
          (1_999_999_999, (1.5, -2.25, 5.0, 0.0, 1.0e4, -3.5e3)),
          (12_000_000_001, (float("nan"), 7.0, -1.0, 2.0, float("inf"), 4.0))]


def test_packed_joint_state_is_the_message_the_simulator_serialised():
    from rclpy.serialization import deserialize_message

    packer, reused = m.JointStateBytes(), m.new_joint_state()
    for t_ns, values in STATES:
        data = packer.pack(t_ns, *values)
        plain = serialize_message(m.fill_joint_state(reused, t_ns, *values))
        assert len(data) == len(plain) == packer.size
        back = deserialize_message(data, JointState)
        assert serialize_message(back) == serialize_message(_fresh_joint_state(t_ns, values))
        assert np.array_equal(packer.read(data), (*divmod(t_ns, 10**9), *values), equal_nan=True)
        assert np.array_equal(packer.read(data), packer.read(plain), equal_nan=True)


def test_packed_clock_and_float64_are_the_serialised_messages():
    from rclpy.serialization import deserialize_message
    from std_msgs.msg import Float64

    for t_ns in (0, 10_000_000, 3_600_000_000_123):
        assert m.clock_bytes(t_ns) == serialize_message(m.clock_msg(t_ns))
    for value in (0.0, -0.0, 1.5, -2500.0, 1e308, float("inf")):
        data = m.float64_bytes(value)
        assert data == serialize_message(Float64(data=value))
        assert deserialize_message(data, Float64).data == value == m.read_float64(data)
    assert np.isnan(m.read_float64(m.float64_bytes(float("nan"))))


def test_read_float64_reads_other_encodings_and_survives_garbage():
    big_endian = b"\x00\x00\x00\x00" + np.array([-1234.5], dtype=">f8").tobytes()
    assert m.read_float64(big_endian) == -1234.5
    assert np.isnan(m.read_float64(b"\x00\x01"))           # too short for any Float64
