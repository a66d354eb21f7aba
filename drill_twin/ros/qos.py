"""QoS profiles of the rig's topics: reliable, keep-last, volatile (README, topic contract).

Depths: the state, command and /clock histories hold 1 s at 1 kHz, so that a slower reliable
reader (the recorder) is not overrun by keep-last: with a depth of 10, a recorder lagging
behind a 1 kHz command stream lost about 0.5 % of the commands (benchmarks/bench_recorder.py
keeps that run as its baseline). /diagnostics is 1 Hz.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

STATE_DEPTH, COMMAND_DEPTH, CLOCK_DEPTH, DIAGNOSTICS_DEPTH = 1000, 1000, 1000, 10


def _reliable(depth: int) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def state_qos() -> QoSProfile:
    """/drill/joint_states."""
    return _reliable(STATE_DEPTH)


def command_qos() -> QoSProfile:
    """/drill/motor_torque_cmd."""
    return _reliable(COMMAND_DEPTH)


def clock_qos() -> QoSProfile:
    """/clock as the simulator publishes it (rclpy's own /clock reader is best-effort, depth 1,
    which a reliable writer serves)."""
    return _reliable(CLOCK_DEPTH)


def diagnostics_qos() -> QoSProfile:
    """/diagnostics."""
    return _reliable(DIAGNOSTICS_DEPTH)
