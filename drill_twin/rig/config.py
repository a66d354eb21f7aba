"""What a rig run is (:class:`RigConfig`), what it returns (:class:`RigResult`), and the
node parameters a config turns into. No rclpy here."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from drill_twin.trajectory import Trajectory

CLOCKS = ("lockstep", "realtime")


class RigError(RuntimeError):
    """The rig could not run or did not finish (a stall, endpoints that never matched,
    a node process that died). The message says which and why."""


@dataclass
class RigConfig:
    """One rig run. SI units; the set-point is in rpm because users think in rpm.

    ``gains``: overrides by name (``kp_nm_s_rad``, ``ki_nm_rad``, ...), ``table_torque_nm``:
    the open-loop table torque [N m] (default: the steady torque for the set-point).
    ``record``: MCAP output path (needs :mod:`drill_twin.ros.recorder_node`).
    ``foxglove``: ``[HOST:]PORT`` to serve the topics to Foxglove (127.0.0.1 by default).
    ``rt_priority``: SCHED_FIFO priority (1..99) of the threads that run the executors.
    """

    case: str = "case2"
    model: str = "distributed"
    controller: str = "pi"
    setpoint_rpm: float = 50.0
    duration_s: float = 60.0
    clock: str = "lockstep"
    dt_s: float = 1e-3
    publish_rate_hz: float = 100.0
    table_torque_nm: float | None = None
    gains: dict = field(default_factory=dict)
    command_timeout_s: float = 2.0
    command_timeout_policy: str = "hold"
    executor: str | None = None
    processes: bool = False
    record: str | None = None
    overwrite: bool = False
    match_timeout_s: float = 30.0
    foxglove: str | None = None
    rt_priority: int | None = None

    @property
    def expected_states(self) -> int:
        """States the simulator publishes: t = 0 and one per control period."""
        return int(round(self.duration_s * self.publish_rate_hz)) + 1

    def check(self):
        """Validate everything a node would reject, before any node starts; returns the Case.

        Raises :class:`~drill_twin.case.CaseError`, :class:`~drill_twin.physics.DtError` or
        ValueError with a one-line reason.
        """
        from drill_twin.case import load_case
        from drill_twin.control import make_controller
        from drill_twin.physics import check_dt
        from drill_twin.ros.spin import EXECUTORS

        case = load_case(self.case)
        if self.model not in ("distributed", "lumped"):
            raise ValueError(f"model must be distributed or lumped, got {self.model!r}")
        if self.clock not in CLOCKS:
            raise ValueError(f"clock must be one of {', '.join(CLOCKS)}, got {self.clock!r}")
        if self.executor is not None and self.executor not in EXECUTORS:
            raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}")
        check_dt(case, self.model, self.dt_s)
        for name, value, lo in (("duration_s", self.duration_s, 0.0),
                                ("publish_rate_hz", self.publish_rate_hz, 0.0),
                                ("command_timeout_s", self.command_timeout_s, 0.0)):
            if not (math.isfinite(value) and value > lo):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        steps = round(1.0 / (self.publish_rate_hz * self.dt_s))
        if steps < 1 or abs(steps * self.dt_s * self.publish_rate_hz - 1.0) > 1e-9:
            raise ValueError(f"1/publish_rate_hz = {1 / self.publish_rate_hz:g} s must be a "
                             f"whole number of dt = {self.dt_s:g} s steps")
        ticks = self.duration_s * self.publish_rate_hz
        if abs(ticks - round(ticks)) > 1e-6:
            raise ValueError(f"duration {self.duration_s:g} s must be a whole number of "
                             f"control periods (1/{self.publish_rate_hz:g} s)")
        if self.command_timeout_policy not in ("hold", "zero"):
            raise ValueError("command_timeout_policy must be hold or zero")
        make_controller(self.controller, case, setpoint_rpm=self.setpoint_rpm,
                        table_torque_nm=self.table_torque_nm, **self.gains)
        if self.record is not None and Path(self.record).exists() and not self.overwrite:
            raise ValueError(f"output file {self.record} exists; pass --overwrite to replace it")
        if self.foxglove is not None:
            from drill_twin.ros.foxglove_address import parse_address

            parse_address(self.foxglove)
        if self.rt_priority is not None:
            from drill_twin.ros.rt_priority import check_priority

            check_priority(self.rt_priority)
        return case

    def offline_controller(self, case):
        """The same law the controller node runs, for ``simulate(controller=...)``."""
        from drill_twin.control import make_controller

        return make_controller(self.controller, case, setpoint_rpm=self.setpoint_rpm,
                               table_torque_nm=self.table_torque_nm, **self.gains)

    # --- node parameters ---
    def simulator_parameters(self, wait_for_subscribers: int = 1,
                             wait_for_clock_subscribers: int = 0, autostart: bool = True) -> dict:
        return {"case": str(self.case), "model": self.model, "dt_s": float(self.dt_s),
                "publish_rate_hz": float(self.publish_rate_hz), "clock_mode": self.clock,
                "duration_s": float(self.duration_s),
                "command_timeout_s": float(self.command_timeout_s),
                "command_timeout_policy": self.command_timeout_policy,
                "autostart": bool(autostart), "wait_for_subscribers": int(wait_for_subscribers),
                "wait_for_clock_subscribers": int(wait_for_clock_subscribers)}

    def controller_parameters(self, min_command_subscribers: int = 1) -> dict:
        params = {"case": str(self.case), "controller": self.controller,
                  "speed_setpoint_rpm": float(self.setpoint_rpm),
                  "control_period_s": 1.0 / float(self.publish_rate_hz),
                  "use_sim_time": self.clock == "lockstep",
                  "min_command_subscribers": int(min_command_subscribers)}
        params.update({k: float(v) for k, v in self.gains.items()})
        if self.table_torque_nm is not None:
            params["table_torque_nm"] = float(self.table_torque_nm)
        return params


# the monitor's state columns, after the stamp (drill_twin.ros.monitor_node)
MONITOR_COLUMNS = ("table_angle_rad", "bit_angle_rad", "table_speed_rad_s", "bit_speed_rad_s",
                   "surface_torque_nm", "bit_torque_nm")


@dataclass(frozen=True, kw_only=True, eq=False)
class RigResult(Trajectory):
    """The states the rig saw (one row per published state, SI), the commands and counts.

    The signals are those of every :class:`~drill_twin.trajectory.Trajectory`
    (``table_torque_nm`` is absent: the rig sees motor torque commands, not the held table
    torque). ``motor_torque_cmd_nm`` is every command seen in arrival order, not a signal
    on the time axis.
    """

    config: RigConfig
    motor_torque_cmd_nm: np.ndarray
    wall_time_s: float
    counts: dict = field(default_factory=dict)

    @classmethod
    def from_monitor(cls, config, monitor, wall_time_s, counts=None) -> "RigResult":
        v = np.frombuffer(monitor.values, dtype=float).reshape(-1, 6).copy()
        t = np.frombuffer(monitor.stamps_ns, dtype=np.int64) / 1e9
        return cls(config=config, time_s=t,
                   **{name: v[:, i] for i, name in enumerate(MONITOR_COLUMNS)},
                   motor_torque_cmd_nm=np.array(monitor.commands_nm, dtype=float),
                   wall_time_s=wall_time_s, counts=counts or {})

    def title(self) -> str:
        c = self.config
        return (f"rig: {c.case}, {c.model} model, {c.controller} at {c.setpoint_rpm:g} rpm, "
                f"{c.clock} clock")

    @property
    def steps(self) -> int:
        """Closed-loop steps done (states after the first)."""
        return max(0, len(self.time_s) - 1)

    def lines(self) -> list[str]:
        c = self.config
        head = [f"{self.title()}, {'processes' if c.processes else 'one process'}",
                f"{self.steps} closed-loop steps ({self.time_s[-1]:.2f} s simulated) in "
                f"{self.wall_time_s:.2f} s wall ({self.steps / max(self.wall_time_s, 1e-9):.0f}"
                f" steps/s)"]
        if self.counts:
            head.append("commands: " + ", ".join(f"{k} {v}" for k, v in self.counts.items()))
        return head + self.summary().lines()

    def to_dict(self) -> dict:
        return {"config": asdict(self.config), "summary": self.summary().to_dict(),
                "wall_time_s": self.wall_time_s, "counts": self.counts}
