"""What a rig run is (:class:`RigConfig`), what it returns (:class:`RigResult`), and the
node parameters a config turns into. No rclpy here.

The run fields take their defaults from :mod:`drill_twin.run.schema` and are checked with its
rows and rules, the same checks the nodes apply, so a config the rig accepts is one the nodes
accept, and a bad value is refused in the nodes' words before any node starts.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from drill_twin.rig.estimates import check_observer, observer_lines
from drill_twin.rig.scenario import (case_parameters, check_scenario, scenario_file,
                                     scenario_options)
from drill_twin.rig.scenario import load as load_scenario_file
from drill_twin.run import schema
from drill_twin.run.schema import CLOCK_MODES as CLOCKS
from drill_twin.run.schema import run_default
from drill_twin.trajectory import CSV_COLUMNS, Trajectory, signal_field


@dataclass
class RigConfig:
    """One rig run. SI units; the set-point is in rpm because users think in rpm.

    ``gains``: overrides by name (``kp_nm_s_rad``, ``ki_nm_rad``, ...), ``table_torque_nm``:
    the open-loop table torque [N m] (default: the steady torque for the set-point).
    ``record``: MCAP output path (needs :mod:`drill_twin.ros.nodes.recorder_node`).
    ``foxglove``: ``[HOST:]PORT`` to serve the topics to Foxglove (127.0.0.1 by default).
    ``rt_priority``: SCHED_FIFO priority (1..99) of the threads that run the executors.
    ``observer``: also run ``drill_observer`` (:mod:`drill_twin.ros.nodes.observer_node`), reading
    ``observer_topic``; the result then carries its estimates.
    ``domain_id``, ``namespace``, ``network``: where the run's nodes live and how far they
    are seen (:mod:`drill_twin.live.isolation`; README "Isolation").
    ``scenario``: a scenario file (or shipped name) the simulator runs; build such a config
    with :meth:`from_scenario` (the scenario sets case, model, duration, set-point and rate;
    :mod:`drill_twin.rig.scenario`). ``feedback_topic``: what the controller reads.
    """

    case: str = run_default("case")
    model: str = run_default("model")
    controller: str = run_default("controller")
    setpoint_rpm: float = run_default("speed_setpoint_rpm")
    duration_s: float = run_default("duration_s")
    clock: str = run_default("clock_mode")
    dt_s: float = run_default("dt_s")
    publish_rate_hz: float = run_default("publish_rate_hz")
    table_torque_nm: float | None = None
    gains: dict = field(default_factory=dict)
    command_timeout_s: float = run_default("command_timeout_s")
    command_timeout_policy: str = run_default("command_timeout_policy")
    executor: str = run_default("executor")
    processes: bool = False
    record: str | None = None
    overwrite: bool = False
    match_timeout_s: float = 30.0
    foxglove: str | None = run_default("foxglove")
    rt_priority: int | None = run_default("rt_priority")
    observer: bool = run_default("observer")
    observer_topic: str = run_default("surface_topic")
    # isolation (drill_twin.live.isolation): None = ROS_DOMAIN_ID; "" = no namespace
    domain_id: int | None = run_default("domain_id")
    namespace: str = run_default("namespace")
    network: bool = run_default("network")
    scenario: str | None = run_default("scenario")
    feedback_topic: str = run_default("feedback_topic")

    @classmethod
    def from_scenario(cls, scenario, **options) -> "RigConfig":
        """The config that runs ``scenario`` (path, shipped name or Scenario); ``options``
        (RigConfig fields, None = not given) that the scenario sets must agree with it.
        Raises ParamError or ScenarioError (one line)."""
        return cls(**scenario_options(scenario, **options))

    @property
    def expected_states(self) -> int:
        """States the simulator publishes: t = 0 and one per control period."""
        return schema.ticks(self.duration_s, self.publish_rate_hz) + 1

    def run_values(self) -> dict:
        """The schema rows this config carries, {parameter name: value}."""
        mine = {f.name for f in fields(self)}
        return {p.name: getattr(self, p.attr) for p in schema.PARAMS if p.attr in mine}

    def check(self):
        """Validate everything a node would reject, before any node starts; returns the Case.

        Raises :class:`~drill_twin.run.schema.ParamError`,
        :class:`~drill_twin.case.CaseError`, :class:`~drill_twin.physics.DtError` or
        ValueError with a one-line reason.
        """
        from drill_twin.case import load_case
        from drill_twin.physics import check_dt

        values = self.run_values()               # in the nodes' order: the case first
        case = load_case(schema.check_values({"case": values.pop("case")})["case"])
        schema.check_values(values)
        from drill_twin.ros.names import check_namespace

        try:
            check_namespace(self.namespace)
        except ValueError as exc:
            raise schema.ParamError(str(exc), "namespace") from None
        if self.duration_s <= 0:
            raise schema.ParamError("duration_s must be > 0 s for a rig run (0 means no end, "
                                    f"for a lone simulator node), got {self.duration_s!r}",
                                    "duration_s")
        check_dt(case, self.model, self.dt_s)
        schema.timing(self.dt_s, self.publish_rate_hz, self.duration_s)
        if self.scenario:
            case = check_scenario(self, case).with_overrides(case)
        self.offline_controller(case)
        if self.feedback_topic != schema.FEEDBACK_TOPICS[0]:
            from drill_twin.control.laws import check_surface_feedback

            location = "surface" if self.feedback_topic == schema.FEEDBACK_TOPICS[1] \
                else "downhole"
            check_surface_feedback(self.controller, location=location)
        if self.observer:
            check_observer(self, case)
        if self.record is not None and Path(self.record).exists() and not self.overwrite:
            raise ValueError(f"output file {self.record} exists; pass --overwrite to replace it")
        if self.foxglove is not None:
            from drill_twin.live.foxglove_address import parse_address

            parse_address(self.foxglove)
        return case

    def offline_controller(self, case):
        """The same law the controller node runs, for ``simulate(controller=...)``."""
        from drill_twin.control import make_controller

        return make_controller(self.controller, case, setpoint_rpm=self.setpoint_rpm,
                               table_torque_nm=self.table_torque_nm, **self.gains)

    # --- node parameters ---
    def _node_values(self, node: str) -> dict:
        values = self.run_values()
        if values.get("scenario"):
            values["scenario"] = scenario_file(values["scenario"])
        else:
            values.pop("scenario", None)          # the node's default: none
        return {**{p.name: p.kind(values[p.name]) for p in schema.node_params(node)
                   if p.name in values},
                **case_parameters(self)}

    def simulator_parameters(self, wait_for_subscribers: int = 1,
                             wait_for_clock_subscribers: int = 0, autostart: bool = True) -> dict:
        params = {**self._node_values(schema.SIMULATOR), "autostart": bool(autostart),
                  "wait_for_subscribers": int(wait_for_subscribers),
                  "wait_for_clock_subscribers": int(wait_for_clock_subscribers)}
        if self.scenario and load_scenario_file(self.scenario).autodriller is not None:
            params["hoist_answers"] = True    # the controller answers the hoist as well
        return params

    def controller_parameters(self, min_command_subscribers: int = 1) -> dict:
        params = {**self._node_values(schema.CONTROLLER),
                  "control_period_s": 1.0 / float(self.publish_rate_hz),
                  "min_command_subscribers": int(min_command_subscribers)}
        params.update({k: float(v) for k, v in self.gains.items()})
        if self.table_torque_nm is not None:
            params["table_torque_nm"] = float(self.table_torque_nm)
        return params

    def observer_parameters(self, min_estimate_subscribers: int = 1) -> dict:
        return {**self._node_values(schema.OBSERVER), "use_sim_time": self.clock == "lockstep",
                "min_estimate_subscribers": int(min_estimate_subscribers)}


# the monitor's state columns, after the stamp (drill_twin.ros.nodes.monitor_node)
MONITOR_COLUMNS = ("table_angle_rad", "bit_angle_rad", "table_speed_rad_s", "bit_speed_rad_s",
                   "surface_torque_nm", "bit_torque_nm")
# /drill/axial_states (hook, bit) as a rig result's columns, in message order: position,
# velocity, effort. The depth of cut is not on the topic (the offline result has it).
AXIAL_COLUMNS = ("hook_travel_m", "bit_travel_m", "hoist_speed_m_s", "bit_axial_velocity_m_s",
                 "hook_load_n", "weight_on_bit_n")


def _axial_columns(monitor, stamps) -> dict | None:
    """The axial states the monitor saw, at the stamps of its joint states."""
    if not len(monitor.axial_stamps_ns):
        return None
    a = np.frombuffer(monitor.axial_values, dtype=float).reshape(-1, 6)
    at = {s: i for i, s in enumerate(np.frombuffer(monitor.axial_stamps_ns, dtype=np.int64))}
    rows = np.full((len(stamps), 6), np.nan)
    for i, s in enumerate(stamps):
        if s in at:
            rows[i] = a[at[s]]
    return {name: rows[:, j] for j, name in enumerate(AXIAL_COLUMNS)}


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
    # what the observer published when the state at t came in: the bit at t - tau (tau:
    # meta["observer_delay_s"]); NaN before its first estimate (drill_twin.rig.estimates)
    bit_speed_estimate_rad_s: np.ndarray | None = signal_field(
        "rad/s", "observer's bit speed (of t - tau)", optional=True)
    bit_torque_estimate_nm: np.ndarray | None = signal_field(
        "N m", "observer's torque on bit (of t - tau)", optional=True)
    wall_time_s: float
    counts: dict = field(default_factory=dict)
    # with axial dynamics, /drill/axial_states at each state's stamp (NaN where none came),
    # by name (AXIAL_COLUMNS); None without them
    extras: dict | None = None

    @classmethod
    def from_monitor(cls, config, monitor, wall_time_s, counts=None) -> "RigResult":
        v = np.frombuffer(monitor.values, dtype=float).reshape(-1, 6).copy()
        stamps = np.frombuffer(monitor.stamps_ns, dtype=np.int64)
        return cls(config=config, time_s=stamps / 1e9,
                   **{name: v[:, i] for i, name in enumerate(MONITOR_COLUMNS)},
                   motor_torque_cmd_nm=np.array(monitor.commands_nm, dtype=float),
                   wall_time_s=wall_time_s, counts=counts or {},
                   extras=_axial_columns(monitor, stamps))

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
        if c.scenario:
            head.append(f"scenario {Path(c.scenario).stem} ({c.scenario}), the controller on "
                        f"{c.feedback_topic}")
        if self.counts:
            head.append("commands: " + ", ".join(f"{k} {v}" for k, v in self.counts.items()))
        if self.bit_speed_estimate_rad_s is not None:
            head += observer_lines(self)
        return head + self.summary().lines()

    def to_dict(self) -> dict:
        return {"config": asdict(self.config), "summary": self.summary().to_dict(),
                "wall_time_s": self.wall_time_s, "counts": self.counts}
