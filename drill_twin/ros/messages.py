"""Message <-> number conversions of the topic contract (:mod:`drill_twin.ros.topics`)."""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from drill_twin.ros.topics import JOINT_NAMES

NS_PER_S = 1_000_000_000


def time_msg(t_ns: int) -> Time:
    return Time(sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S)


def stamp_ns(stamp) -> int:
    return stamp.sec * NS_PER_S + stamp.nanosec


def clock_msg(t_ns: int) -> Clock:
    return Clock(clock=time_msg(t_ns))


def new_joint_state() -> JointState:
    msg = JointState()
    msg.name = list(JOINT_NAMES)
    return msg


def fill_joint_state(msg: JointState, t_ns: int, table_angle_rad: float, bit_angle_rad: float,
                     table_speed_rad_s: float, bit_speed_rad_s: float, surface_torque_nm: float,
                     bit_torque_nm: float) -> JointState:
    """Write one plant state into ``msg`` (reused between publishes)."""
    msg.header.stamp = time_msg(t_ns)
    msg.position = [table_angle_rad, bit_angle_rad]
    msg.velocity = [table_speed_rad_s, bit_speed_rad_s]
    msg.effort = [surface_torque_nm, bit_torque_nm]
    return msg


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
