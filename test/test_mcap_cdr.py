"""Our vectorised CDR against rclpy's C serialisation (an independent implementation)."""

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from drill_twin.recording import cdr

RNG = np.random.default_rng(4)


def _joint_state(names, stamp_ns, pos, vel, eff, frame=""):
    m = JointState()
    m.header.stamp.sec, m.header.stamp.nanosec = int(stamp_ns // 10**9), int(stamp_ns % 10**9)
    m.header.frame_id = frame
    m.name, m.position, m.velocity, m.effort = list(names), list(pos), list(vel), list(eff)
    return m


def test_encoded_joint_states_deserialize_in_rclpy():
    n = 50
    stamps = RNG.integers(-5 * 10**9, 10**12, n)
    vals = [RNG.normal(size=(n, 2)) for _ in range(3)]
    rows = cdr.encode_joint_states(stamps, ["rotary_table", "bit"], *vals, frame_id="rig")
    for i in range(n):
        m = deserialize_message(bytes(rows[i]), JointState)
        assert m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == stamps[i]
        assert m.header.frame_id == "rig" and list(m.name) == ["rotary_table", "bit"]
        for got, want in zip((m.position, m.velocity, m.effort), vals):
            assert list(got) == list(want[i])


def test_encoded_float64_and_clock_deserialize_in_rclpy():
    values = RNG.normal(size=20) * 1e3
    for row, v in zip(cdr.encode_float64(values), values):
        assert deserialize_message(bytes(row), Float64).data == v
        assert cdr.decode_float64(bytes(row)) == v
    stamps = np.array([0, 1, 10**9 - 1, -1_700_000_000, 3_000_000_007])
    for row, ns in zip(cdr.encode_clock(stamps), stamps):
        c = deserialize_message(bytes(row), Clock).clock
        assert c.sec * 10**9 + c.nanosec == ns == cdr.leading_stamp_ns(bytes(row))


@pytest.mark.parametrize("names,counts", [
    (["rotary_table", "bit"], (2, 2, 2)),
    (["abcd"], (0, 1, 0)),           # an empty sequence before a float64 one: no alignment
    (["a", "bb", "ccc"], (3, 0, 3)),
    ([], (0, 0, 0)),
])
def test_decoding_rclpy_payloads_of_any_layout(names, counts):
    msgs = [_joint_state(names, int(RNG.integers(0, 10**12)),
                         *(RNG.normal(size=c) for c in counts), frame="f" * int(RNG.integers(4)))
            for _ in range(5)]
    payloads = [serialize_message(m) for m in msgs]      # rclpy leaves padding undefined
    for m, p in zip(msgs, payloads):
        got = cdr.parse_joint_state(p)
        assert (got.name, got.frame_id) == (list(m.name), m.header.frame_id)
        assert got.stamp_ns == m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
        assert list(got.velocity) == list(m.velocity) and list(got.effort) == list(m.effort)


def test_batch_decode_picks_joints_by_name_across_mixed_layouts():
    a = [_joint_state(["rotary_table", "bit"], i, [i, -i], [2.0 * i, 3.0 * i], [4, 5])
         for i in range(10)]
    b = [_joint_state(["bit", "extra", "rotary_table"], 100 + i, [], [7.0, 8.0, 9.0], [1, 2, 3])
         for i in range(3)]
    payloads = [serialize_message(m) for m in a[:5] + b + a[5:]]
    batch = cdr.decode_joint_states(payloads, ("rotary_table", "bit"))
    want_vel = [[2.0 * i, 3.0 * i] for i in range(5)] + [[9.0, 7.0]] * 3 + \
        [[2.0 * i, 3.0 * i] for i in range(5, 10)]
    np.testing.assert_array_equal(batch.velocity, want_vel)
    assert np.isnan(batch.position[5:8]).all()           # b has no positions
    np.testing.assert_array_equal(batch.effort[5], [3.0, 1.0])
    assert list(batch.stamp_ns) == list(range(5)) + [100, 101, 102] + list(range(5, 10))


def test_garbage_is_a_clear_error_not_a_crash():
    with pytest.raises(cdr.CdrError):
        cdr.parse_joint_state(b"\x00\x01\x00\x00\x00\x00")
    good = serialize_message(_joint_state(["a"], 0, [1.0], [1.0], [1.0]))
    with pytest.raises(cdr.CdrError):
        cdr.parse_joint_state(good[:-10])
