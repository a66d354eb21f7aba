"""The run and node parameters: one table, like :mod:`drill_twin.case.schema` for the case keys.

Every parameter of a run or a node that is not a case key is one :class:`Param` row of
:data:`PARAMS`: name (with its unit, as ROS parameter and in Python), type, default, unit,
range or choices, description, CLI flag, the nodes that declare it, and whether it may
change while the node runs. Three readers, no copies:

* the nodes declare their rows as ROS parameters
  (:func:`drill_twin.ros.params.declare_run_parameters`) and check live changes with
  :meth:`Param.check`;
* :class:`drill_twin.rig.RigConfig` takes its defaults from :func:`run_default` and checks a
  run with :func:`check_values` and the rules between rows;
* the CLI builds its options from the rows' flags (:mod:`drill_twin.cli.options`).

One rule, one function, one message: a row's own type, range and choices in
:meth:`Param.check`; the rules between rows in :func:`steps_per_tick`, :func:`dt_ns` and
:func:`ticks` (all three, in order: :func:`timing`). So a node and ``drill-twin rig`` refuse
the same bad value with the same words (``test/test_run_schema_messages.py``).

How to add a row:

1. Append a ``Param`` to :data:`PARAMS`: ``name`` with its unit (``rt_priority``,
   ``feedback_topic``), ``kind`` (float, int, str or bool), ``default``, ``unit`` ("-" if
   none), ``description``, and ``minimum``/``maximum`` or ``choices``.
2. A node parameter: list the node in ``nodes`` (a key of :data:`NODES`; add a key for a
   new node) and read the value from the dict the node's
   :func:`~drill_twin.ros.params.declare_run_parameters` call returns. ``live=True`` only if
   the node's post-set callback applies a change at once (the on-set check is automatic);
   otherwise the parameter is read-only. A ROS parameter needs a default (not None).
3. A CLI option: give ``flag`` (``"--rt-priority"``) and add the name to the command's
   :func:`drill_twin.cli.options.add_options` call; the values are checked by
   :meth:`RigConfig.check` (``drill-twin rig``) or :func:`drill_twin.cli.options.check_options`.
4. Through a rig run: a :class:`~drill_twin.rig.RigConfig` field named ``name`` (or the row's
   ``field``) with ``= run_default(name)``; ``RigConfig.simulator_parameters()`` /
   ``controller_parameters()`` then pass it to the nodes that list it, and ``check()``
   checks it. A rig default that differs from the node's goes in ``run_default``.
5. The README's parameter table gets its row (``test/test_readme.py`` checks that).
"""

from __future__ import annotations

import math
import numbers
import os
from dataclasses import dataclass
from typing import Any, Mapping, NamedTuple

from drill_twin.control import LAWS
from drill_twin.physics.plant import DEFAULT_DT_S, MODELS

SIMULATOR, CONTROLLER = "simulator", "controller"      # the nodes' keys in ``Param.nodes``
OBSERVER = "observer"
NODES = (SIMULATOR, CONTROLLER, OBSERVER)
CLOCK_MODES = ("lockstep", "realtime")
TIMEOUT_POLICIES = ("hold", "zero")
EXECUTORS = ("events", "single")
DEFAULT_RATE_HZ = 100.0
# what the observer reads (drill_twin.ros.nodes.observer_node): the truth's rotary_table entries,
# or what the rig's surface sensors read
SURFACE_TOPICS = ("/drill/joint_states", "/drill/surface_measurements")
# what a built-in controller reads its speed and torque from (the same two, or the downhole
# channels)
FEEDBACK_TOPICS = SURFACE_TOPICS + ("/drill/downhole_measurements",)

_SAME = object()              # run_default: the same as the node's default


class ParamError(ValueError):
    """A run or node parameter is invalid. The message is one line that names it; ``name``
    is the parameter and ``flag`` its CLI option when one row's own rule failed (None for a
    rule between rows, whose message names them all)."""

    def __init__(self, message: str, name: str | None = None):
        super().__init__(message)
        self.name = name
        row = BY_NAME.get(name)
        self.flag = row.flag if row is not None else None


@dataclass(frozen=True)
class Param:
    """One run or node parameter.

    ``default`` is what a node declares; ``run_default`` what a rig run and the CLI use when
    it differs (a lone simulator runs without end, a rig run must end). ``minimum`` /
    ``maximum`` bound a number (``exclusive_min``: strictly above), ``choices`` a string.
    ``field``: the :class:`~drill_twin.rig.RigConfig` attribute when it is not ``name``.
    """

    name: str
    kind: type                    # float, int, str or bool
    default: Any
    unit: str
    description: str
    minimum: float | None = None
    maximum: float | None = None
    exclusive_min: bool = False
    choices: tuple = ()
    flag: str | None = None
    nodes: tuple = ()
    live: bool = False
    run_default: Any = _SAME
    field: str | None = None
    metavar: str | None = None    # the CLI's placeholder, when the unit does not make one

    @property
    def rig_default(self) -> Any:
        return self.default if self.run_default is _SAME else self.run_default

    @property
    def attr(self) -> str:
        """The name in :class:`~drill_twin.rig.RigConfig` (and the CLI's run values)."""
        return self.field or self.name

    @property
    def unit_text(self) -> str:
        return "" if self.unit in ("", "-") else f" {self.unit}"

    def constraint(self, with_unit: bool = True) -> str:
        """What a value must be, in words: ``in [0.001, 3600] s``, ``one of hold, zero``."""
        if self.choices:
            return f"one of {', '.join(self.choices)}"
        lo, hi, unit = self.minimum, self.maximum, self.unit_text if with_unit else ""
        if lo is not None and hi is not None:
            return f"in {'(' if self.exclusive_min else '['}{lo:g}, {hi:g}]{unit}"
        if lo is not None:
            return f"{'>' if self.exclusive_min else '>='} {lo:g}{unit}"
        if hi is not None:
            return f"<= {hi:g}{unit}"
        return {float: "a finite number", int: "an integer", bool: "true or false",
                str: "a string"}[self.kind]

    def help(self) -> str:
        """The description with its unit (ROS descriptors; the CLI adds the constraint)."""
        return f"{self.description} [{self.unit}]" if self.unit_text else self.description

    def check(self, value: Any) -> Any:
        """``value`` if it fits this row (an int is taken for a float, a path for a string);
        else ParamError with the one message of this rule."""
        if value is None and (self.default is None or self.rig_default is None):
            return None
        if self.kind is str and isinstance(value, os.PathLike):
            value = os.fspath(value)
        if not _is_kind(value, self.kind):
            article = {float: "a number", int: "an integer", bool: "true or false",
                       str: "a string"}[self.kind]
            unit = f" [{self.unit}]" if self.unit_text else ""
            raise ParamError(f"{self.name} must be {article}{unit}, got "
                             f"{type(value).__name__} {value!r}", self.name)
        if self.kind is str:
            if self.choices and value not in self.choices:
                raise ParamError(f"{self.name} must be {self.constraint()}, got {value!r}",
                                 self.name)
            return value
        if self.kind is bool:
            return value
        value = self.kind(value)
        if not self._in_range(value):
            raise ParamError(f"{self.name} must be {self.constraint()}, got {value!r}",
                             self.name)
        return value

    def _in_range(self, value) -> bool:
        if not math.isfinite(value):
            return False
        if self.minimum is not None and (value <= self.minimum if self.exclusive_min
                                         else value < self.minimum):
            return False
        return self.maximum is None or value <= self.maximum


def _is_kind(value, kind) -> bool:
    if kind is bool or isinstance(value, bool):
        return kind is bool and isinstance(value, bool)
    if kind is float:
        return isinstance(value, numbers.Real)
    if kind is int:
        return isinstance(value, numbers.Integral)
    return isinstance(value, kind)


PARAMS: tuple[Param, ...] = (
    Param("case", str, "case2", "-", "shipped case (case1, case2, case3) or a case YAML "
          "path; it gives the case keys' values", flag="--case",
          nodes=(SIMULATOR, CONTROLLER, OBSERVER)),
    Param("model", str, "distributed", "-", "drill-string model", choices=MODELS,
          flag="--model", nodes=(SIMULATOR, OBSERVER)),
    Param("dt_s", float, DEFAULT_DT_S, "s", "physics time step (at most the case's limit, "
          "drill_twin.physics.max_dt_s; the observer: the multi_section plant's step, whose "
          "sub-lines and nodes it inverts)", minimum=1e-6, flag="--dt",
          nodes=(SIMULATOR, OBSERVER)),
    Param("publish_rate_hz", float, DEFAULT_RATE_HZ, "Hz", "state publish and control rate "
          "(1/rate a whole number of dt_s steps)", minimum=0.1, maximum=10000.0,
          flag="--rate", nodes=(SIMULATOR,)),
    Param("clock_mode", str, "lockstep", "-", "lockstep: the simulator owns time and "
          "publishes /clock (deterministic, as fast as possible); realtime: a wall-clock "
          "timer", choices=CLOCK_MODES, flag="--clock", field="clock", nodes=(SIMULATOR,)),
    Param("duration_s", float, 0.0, "s", "simulated time (the simulator node alone: 0 = no "
          "end)", minimum=0.0, maximum=1e9,
          flag="--duration", run_default=60.0, nodes=(SIMULATOR,)),
    Param("command_timeout_s", float, 2.0, "s", "no motor torque command for this long: "
          "the timeout policy (realtime) or a stall (the lockstep watchdog)", minimum=1e-3,
          maximum=3600.0, flag="--command-timeout", live=True, nodes=(SIMULATOR,)),
    Param("command_timeout_policy", str, "hold", "-", "realtime, on a command timeout: "
          "hold the last command or apply zero torque", choices=TIMEOUT_POLICIES,
          flag="--timeout-policy", live=True, nodes=(SIMULATOR,)),
    Param("autostart", bool, True, "-", "start by itself once the endpoints below are "
          "matched (false: the rig calls start())", nodes=(SIMULATOR,)),
    Param("wait_for_subscribers", int, 1, "-", "autostart once /drill/joint_states has this "
          "many subscribers", minimum=0, maximum=100, nodes=(SIMULATOR,)),
    Param("wait_for_clock_subscribers", int, 0, "-", "lockstep autostart also waits for this "
          "many /clock subscribers", minimum=0, maximum=100, nodes=(SIMULATOR,)),
    Param("wait_for_setpoint_subscribers", int, 0, "-", "autostart also waits for this "
          "many /drill/speed_setpoint subscribers", minimum=0, maximum=100,
          nodes=(SIMULATOR,)),
    Param("wait_for_measurement_subscribers", int, 0, "-", "autostart also waits for this "
          "many /drill/surface_measurements subscribers", minimum=0, maximum=100,
          nodes=(SIMULATOR,)),
    Param("wait_for_downhole_subscribers", int, 0, "-", "autostart also waits for this "
          "many /drill/downhole_measurements subscribers", minimum=0, maximum=100,
          nodes=(SIMULATOR,)),
    Param("wait_for_axial_subscribers", int, 0, "-", "autostart also waits for this "
          "many /drill/axial_states subscribers (a run with axial dynamics)", minimum=0,
          maximum=100, nodes=(SIMULATOR,)),
    Param("hoist_answers", bool, False, "-", "lockstep: each state also waits for its "
          "answer on /drill/hoist_speed_cmd (a controller that commands the hoist; needs "
          "axial dynamics), and autostart for a hoist command publisher",
          nodes=(SIMULATOR,)),
    Param("scenario", str, "", "-", "scenario YAML file or shipped name "
          "(standard/steady_60rpm): the simulator runs its timeline (events, drilling ahead, "
          "set-points) and its surface sensors; its case, model, duration and control period "
          "are the run's; the controller runs its autodriller, if it has one, on the hoist "
          "(\"\": none)", flag="--scenario", run_default=None, metavar="FILE",
          nodes=(SIMULATOR, CONTROLLER)),
    Param("controller", str, "pi", "-", "control law", choices=tuple(LAWS),
          flag="--controller", nodes=(CONTROLLER,)),
    Param("speed_setpoint_rpm", float, 0.0, "rpm", "table speed set-point (the simulator "
          "publishes it on /drill/speed_setpoint when it runs no scenario; the controller "
          "starts with it and then follows that topic)", minimum=-1000.0,
          maximum=1000.0, flag="--setpoint-rpm", field="setpoint_rpm", run_default=50.0,
          live=True, nodes=(SIMULATOR, CONTROLLER)),
    Param("control_period_s", float, 1.0 / DEFAULT_RATE_HZ, "s", "update interval of the "
          "first state (later: the stamp differences)", minimum=1e-6, maximum=10.0,
          nodes=(CONTROLLER,)),
    Param("feedback_topic", str, FEEDBACK_TOPICS[0], "-", "what the controller reads: the "
          "rotary_table entries of /drill/joint_states (the truth) or "
          "/drill/surface_measurements (what the surface sensors read; it answers each "
          "control tick's last message) or /drill/downhole_measurements (the downhole "
          "channels through their telemetry; the bit speed is the speed it regulates)",
          choices=FEEDBACK_TOPICS, flag="--feedback-topic",
          nodes=(CONTROLLER,)),
    Param("min_command_subscribers", int, 1, "-", "join /drill/joint_states once "
          "/drill/motor_torque_cmd has this many subscribers (gates the start only)",
          minimum=0, maximum=100, nodes=(CONTROLLER,)),
    Param("observer", bool, False, "-", "also run the drill_observer node: the bit speed and "
          "torque on bit estimated from the surface channels alone, on /drill/bit_estimate "
          "(each one wave travel time late); the summary adds its RMS error against the "
          "true bit", flag="--observer"),
    Param("surface_topic", str, SURFACE_TOPICS[0], "-", "what the observer reads: the "
          "rotary_table entries of /drill/joint_states (the true surface channels) or "
          "/drill/surface_measurements (what the surface sensors read)",
          choices=SURFACE_TOPICS, flag="--observer-topic", field="observer_topic",
          nodes=(OBSERVER,)),
    Param("min_estimate_subscribers", int, 1, "-", "join the surface topic once "
          "/drill/bit_estimate has this many subscribers (gates the start only)", minimum=0,
          maximum=100, nodes=(OBSERVER,)),
    Param("executor", str, "events", "-", "rclpy executor (events: the EventsExecutor, "
          "chosen on the benchmark numbers; single: the SingleThreadedExecutor)",
          choices=EXECUTORS, flag="--executor"),
    Param("rt_priority", int, None, "-", "run the executor threads (with --processes: each "
          "node process) under SCHED_FIFO at this priority (Linux: 1 to 99), memory locked "
          "where allowed; if the system refuses, it says so and runs at normal priority "
          "(default: normal priority)", minimum=1, maximum=99, flag="--rt-priority",
          metavar="N"),
    Param("foxglove", str, None, "-", "[HOST:]PORT: serve the rig's topics live over the "
          "Foxglove WebSocket protocol (ros2msg schemas, CDR, sim time); bound to 127.0.0.1 "
          "unless a HOST is given (0.0.0.0: every interface). In Foxglove: Open connection "
          "-> Foxglove WebSocket -> ws://localhost:PORT", flag="--foxglove",
          metavar="[HOST:]PORT"),
    # isolation (drill_twin.live.isolation, README "Isolation"): process-level, not node
    # parameters; the node scripts take ROS_DOMAIN_ID and --ros-args -r __ns:=NS
    Param("domain_id", int, None, "-", "ROS domain of every node of the run (rigs on "
          "different domains never see each other; default: ROS_DOMAIN_ID, else 0)",
          minimum=0, maximum=232, flag="--domain-id", metavar="N"),
    Param("namespace", str, "", "-", "ROS namespace of the run's nodes and topics "
          "(/rig1: /rig1/drill/joint_states, ..., and /clock remapped to /rig1/clock), so "
          "that rigs on one domain keep apart (default: none)", flag="--namespace",
          metavar="NS"),
    Param("network", bool, False, "-", "let DDS discovery reach other hosts on the LAN "
          "(default: this host only, unless ROS_AUTOMATIC_DISCOVERY_RANGE, "
          "ROS_LOCALHOST_ONLY or ROS_STATIC_PEERS say otherwise)", flag="--network"),
)

BY_NAME: dict[str, Param] = {p.name: p for p in PARAMS}


def param(name: str) -> Param:
    return BY_NAME[name]


def node_params(node: str) -> tuple[Param, ...]:
    """The rows ``node`` (:data:`SIMULATOR`, :data:`CONTROLLER`) declares, in table order."""
    return tuple(p for p in PARAMS if node in p.nodes)


def run_default(name: str) -> Any:
    """The default of a rig run and of the CLI (:attr:`Param.rig_default`)."""
    return BY_NAME[name].rig_default


def check_values(values: Mapping[str, Any]) -> dict:
    """Check every {name: value} against its row, in table order; the checked values."""
    return {p.name: p.check(values[p.name]) for p in PARAMS if p.name in values}


# --- rules between rows: one function, one message each ---
class Timing(NamedTuple):
    steps_per_tick: int      # physics steps per published state
    dt_ns: int               # the step in whole nanoseconds
    ticks: int               # control periods in duration_s (0: duration_s is 0)


def timing(dt_s: float, publish_rate_hz: float, duration_s: float) -> Timing:
    """The rules between dt_s, publish_rate_hz and duration_s, in the order every reader
    applies them (the node and RigConfig alike)."""
    return Timing(steps_per_tick(dt_s, publish_rate_hz), dt_ns(dt_s),
                  ticks(duration_s, publish_rate_hz))



def steps_per_tick(dt_s: float, publish_rate_hz: float) -> int:
    """Physics steps per published state; 1/publish_rate_hz must be a whole number of
    dt_s steps (the node never rounds a rate)."""
    steps = round(1.0 / (publish_rate_hz * dt_s))
    if steps < 1 or abs(steps * dt_s * publish_rate_hz - 1.0) > 1e-9:
        raise ParamError(f"1/publish_rate_hz = {1 / publish_rate_hz:g} s must be a whole "
                         f"number of dt_s = {dt_s:g} s steps")
    return steps


def dt_ns(dt_s: float) -> int:
    """dt_s in whole nanoseconds (the stamps are integer ns, so they never drift)."""
    ns = round(dt_s * 1e9)
    if abs(ns * 1e-9 - dt_s) > 1e-15:
        raise ParamError(f"dt_s = {dt_s!r} s must be a whole number of nanoseconds", "dt_s")
    return ns


def ticks(duration_s: float, publish_rate_hz: float) -> int:
    """Control periods in ``duration_s``, which must be a whole number of them."""
    n = duration_s * publish_rate_hz
    if abs(n - round(n)) > 1e-6:
        raise ParamError(f"duration_s = {duration_s:g} s must be a whole number of control "
                         f"periods (1/publish_rate_hz = {1 / publish_rate_hz:g} s)")
    return int(round(n))
