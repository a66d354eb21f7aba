"""QoS profiles of the rig's topics: reliable, keep-last, volatile (README, topic contract);
the speed set-point alone is transient-local (a late joiner gets the current value).

Depths: a reliable keep-last writer still drops its oldest sample for a reader that lags by
more than the depth, so the state, command and /clock histories hold 1 s at 1 kHz, longer
than a reader such as the recorder pauses (benchmarks/bench_recorder.py measures the loss at
depth 10 as its baseline). /diagnostics is 1 Hz and needs no more than 10.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

STATE_DEPTH, COMMAND_DEPTH, CLOCK_DEPTH, DIAGNOSTICS_DEPTH = 1000, 1000, 1000, 10
SETPOINT_DEPTH = 1
MEASUREMENT_DEPTH = 3000     # up to three messages a tick (two samples, the tick mark): 1 s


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


def measurement_qos() -> QoSProfile:
    """/drill/surface_measurements (at most three messages per control tick)."""
    return _reliable(MEASUREMENT_DEPTH)


def setpoint_qos() -> QoSProfile:
    """/drill/speed_setpoint: reliable, keep-last 1, transient-local (latched)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=SETPOINT_DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
