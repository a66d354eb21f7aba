"""Control laws for the rotary drive: pure classes over one compiled kernel (no ROS).

    from drill_twin.control import make_controller
    ctl = make_controller("soft_torque", case, setpoint_rpm=50.0)
    simulate(case, controller=ctl, control_period_s=0.01)      # offline closed loop
    motor_torque_nm = ctl.update(table_speed_rad_s, surface_torque_nm, dt_s)   # one step

The hoist has its own loop beside any of them, the autodriller (:class:`Autodriller`: a WOB
or ROP set-point on the block speed).
"""

from __future__ import annotations

from drill_twin.control.autodriller import Autodriller
from drill_twin.control.laws import LAWS, ControlLaw, OpenLoop, SoftTorque, SpeedPI, ZTorque

__all__ = ["Autodriller", "LAWS", "ControlLaw", "OpenLoop", "SoftTorque", "SpeedPI", "ZTorque",
           "make_controller"]


def make_controller(law: str, case, setpoint_rpm: float = 0.0,
                    table_torque_nm: float | None = None, **gain_overrides) -> ControlLaw:
    """A control law by name: ``open_loop``, ``pi``, ``soft_torque`` or ``ztorque``.

    ``case``: a :class:`~drill_twin.case.Case` (defaults derive from it). ``setpoint_rpm``:
    table-speed set-point [rpm]. ``table_torque_nm``: the open-loop table torque [N m]
    (default: the steady torque for the set-point). ``gain_overrides``: named gains
    (``kp_nm_s_rad``, ``ki_nm_rad``, ``impedance_nm_s_rad``, ``torque_filter_s``,
    ``max_motor_torque_nm``). Raises ValueError for an unknown law or gain.
    """
    if law not in LAWS:
        raise ValueError(f"unknown controller {law!r}; choose one of {', '.join(LAWS)}")
    if table_torque_nm is not None:
        if law != "open_loop":
            raise ValueError(f"table_torque_nm applies to open_loop only, not {law}")
        gain_overrides["table_torque_nm"] = table_torque_nm
    return LAWS[law](case, setpoint_rpm=setpoint_rpm, **gain_overrides)
