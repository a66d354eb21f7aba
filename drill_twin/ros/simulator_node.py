"""``drill_simulator``: the drill-string plant as live ROS 2 topics (console: ``simulator_node``).

Publishes ``/drill/joint_states`` (and ``/clock`` in lockstep, ``/diagnostics`` each second of
sim time), subscribes ``/drill/motor_torque_cmd``; the table gets ``n * T_m``. The physics is
:class:`drill_twin.physics.Plant`; this node only converts messages and keeps time.

Clocks (``clock_mode``):

* ``lockstep``: the node owns time. It publishes the state of step k and advances only in the
  callback of the command that answers it (event-driven, the executor never blocks). A
  steady-clock watchdog reports a controller that does not answer within
  ``command_timeout_s`` (``stalled``, ``failure``) instead of hanging silently.
* ``realtime``: a steady wall-clock timer at ``publish_rate_hz`` advances
  ``1 / (publish_rate_hz dt_s)`` physics steps per tick with the newest command held (ZOH);
  if no command arrives for ``command_timeout_s`` the ``command_timeout_policy`` applies
  (``hold`` the last one or ``zero`` torque) and the node says so.
"""

from __future__ import annotations

import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.task import Future
from rcl_interfaces.msg import SetParametersResult
from std_msgs.msg import Float64
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState

from drill_twin.physics import DtError, Plant, check_dt
from drill_twin.ros import messages as m
from drill_twin.ros import qos, topics
from drill_twin.ros.command_gate import CommandGate
from drill_twin.ros.params import (changed_case, declare_case_parameters, float_descriptor,
                                   int_descriptor, str_descriptor)

CLOCK_MODES, TIMEOUT_POLICIES, MODELS = ("lockstep", "realtime"), ("hold", "zero"), \
    ("distributed", "lumped")


class SimulatorNode(Node):
    """The plant node. Read ``failure``/``stalled``/``finished``/``gate.counts()`` from tests."""

    def __init__(self, **node_kwargs):
        super().__init__(topics.SIMULATOR_NODE, **node_kwargs)
        self.case = declare_case_parameters(self)
        self._declare()
        self.plant = Plant(self.case, self.model, self.dt_s)
        self.plant.load_kernels()         # here, not in the first step (~0.3 s)
        self.gate = CommandGate(self.case.max_motor_torque_nm)
        self.tick = 0                     # index k of the last published state
        self.started = self.finished = self.stalled = False
        self.failure: str | None = None
        self.timeouts = 0
        self._timed_out, self._awaiting = False, False
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)   # timers and log throttling
        self._last_event_ns = 0           # time.monotonic_ns() of the last state sent / command
        self._msg, self._clock_msg = m.new_joint_state(), ClockMsg()   # reused per publish
        self._diagnostics_every = max(1, round(self.rate_hz))
        self.tick_wall_ns = None          # set by enable_timing() (benchmarks)
        self.state_pub = self.create_publisher(
            JointState, topics.JOINT_STATES, qos.state_qos(),
            event_callbacks=PublisherEventCallbacks(matched=self._on_matched))
        self.clock_pub = self.create_publisher(
            ClockMsg, topics.CLOCK, qos.clock_qos(),
            event_callbacks=PublisherEventCallbacks(matched=self._on_matched)) \
            if self.lockstep else None
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS,
                                               qos.diagnostics_qos())
        self.command_sub = self.create_subscription(
            Float64, topics.MOTOR_TORQUE_CMD, self._on_command, qos.command_qos(),
            event_callbacks=SubscriptionEventCallbacks(matched=self._on_matched))
        period = min(0.05, self.command_timeout_s / 5)
        self._watchdog = self.create_timer(period, self._on_watchdog, clock=self._steady)
        self._ticker = None
        self.stop_future = Future()       # completed on a lockstep stall (main exits 1)
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.add_post_set_parameters_callback(self._apply_parameters)
        self.get_logger().info(
            f"{self.case.case_name}, {self.model} model, dt {self.dt_s:g} s, "
            f"{self.rate_hz:g} Hz ({self.steps_per_tick} steps per tick), {self.clock_mode} "
            f"clock, command timeout {self.command_timeout_s:g} s ({self.timeout_policy})")

    # --- parameters ---
    def _declare(self) -> None:
        def get(name, default, desc):
            return self.declare_parameter(name, default, desc).value

        self.model = get("model", "distributed", str_descriptor(
            "drill-string model: distributed | lumped", read_only=True))
        self.dt_s = get("dt_s", 1e-3, float_descriptor("physics time step [s]", 1e-6, 0.1,
                                                        read_only=True))
        self.rate_hz = get("publish_rate_hz", 100.0, float_descriptor(
            "state publish (and control) rate [Hz]", 0.1, 10000.0, read_only=True))
        self.clock_mode = get("clock_mode", "lockstep", str_descriptor(
            "lockstep (sim owns time, /clock) | realtime (wall-clock timer)", read_only=True))
        self.command_timeout_s = get("command_timeout_s", 2.0, float_descriptor(
            "no command for this long: timeout policy (realtime) or stall (lockstep) [s]",
            1e-3, 3600.0))
        self.timeout_policy = get("command_timeout_policy", "hold", str_descriptor(
            "on command timeout (realtime): hold the last command | zero torque"))
        self.duration_s = get("duration_s", 0.0, float_descriptor(
            "stop advancing at this sim time, 0 = never [s]", 0.0, 1e9, read_only=True))
        self.autostart = get("autostart", True, None)
        self.wait_for_subscribers = get("wait_for_subscribers", 1, int_descriptor(
            "autostart once /drill/joint_states has this many subscribers", 0, 100, True))
        self.wait_for_clock_subscribers = get("wait_for_clock_subscribers", 0, int_descriptor(
            "lockstep autostart also waits for this many /clock subscribers", 0, 100, True))
        for name, value, choices in (("model", self.model, MODELS),
                                     ("clock_mode", self.clock_mode, CLOCK_MODES),
                                     ("command_timeout_policy", self.timeout_policy,
                                      TIMEOUT_POLICIES)):
            if value not in choices:
                raise ValueError(f"parameter {name} must be one of {', '.join(choices)}, "
                                 f"got {value!r}")
        check_dt(self.case, self.model, self.dt_s)
        steps = round(1.0 / (self.rate_hz * self.dt_s))
        if steps < 1 or abs(steps * self.dt_s * self.rate_hz - 1.0) > 1e-9:
            raise ValueError(f"1/publish_rate_hz = {1 / self.rate_hz:g} s must be a whole "
                             f"number of dt_s = {self.dt_s:g} s steps")
        self.steps_per_tick = steps
        self.dt_ns = round(self.dt_s * 1e9)
        if abs(self.dt_ns * 1e-9 - self.dt_s) > 1e-15:
            raise ValueError(f"dt_s = {self.dt_s!r} s must be a whole number of nanoseconds")
        self.lockstep = self.clock_mode == "lockstep"
        self.max_ticks = round(self.duration_s * self.rate_hz) if self.duration_s > 0 else -1

    def _validate_parameters(self, params) -> SetParametersResult:
        new, reason = changed_case(self.case, params)
        if new is not None and new is not self.case:
            try:
                check_dt(new, self.model, self.dt_s)
            except DtError as exc:
                new, reason = None, str(exc)
        for p in params:
            if p.name == "command_timeout_policy" and p.value not in TIMEOUT_POLICIES:
                reason = f"command_timeout_policy must be one of {', '.join(TIMEOUT_POLICIES)}"
        if reason:
            self.get_logger().warning(f"parameter change rejected: {reason}")
            return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _apply_parameters(self, params) -> None:
        new, _ = changed_case(self.case, params)
        if new is not None and new is not self.case:
            self.plant.set_case(new)
            self.case = new
            self.gate.max_motor_torque_nm = new.max_motor_torque_nm
            self.get_logger().info("case changed at t = %.3f s: %s" % (self.plant.time_s, ", ".join(
                f"{p.name}={p.value}" for p in params if p.name in new.to_dict())))
        for p in params:
            if p.name == "command_timeout_s":
                self.command_timeout_s = p.value
            elif p.name == "command_timeout_policy":
                self.timeout_policy = p.value

    # --- start ---
    def _on_matched(self, _info) -> None:
        if self.autostart and not self.started and self.ready():
            self.start()

    def ready(self) -> bool:
        """True once the endpoints autostart waits for are matched."""
        if self.state_pub.get_subscription_count() < self.wait_for_subscribers:
            return False
        if self.lockstep:
            if self.clock_pub.get_subscription_count() < self.wait_for_clock_subscribers:
                return False
            return self.command_sub.get_publisher_count() >= 1
        return True

    def start(self) -> None:
        """Publish the state at t = 0 and begin (lockstep: wait for its answer)."""
        if self.started:
            return
        self.started = True
        self._publish_state()     # first: the answer window opens once the state is out
        self._last_event_ns = time.monotonic_ns()
        if self.lockstep:
            self._awaiting = self.max_ticks != 0
        else:
            self._ticker = self.create_timer(1.0 / self.rate_hz, self._on_tick,
                                             clock=self._steady)

    # --- commands and stepping ---
    def _on_command(self, msg: Float64) -> None:
        verdict = self.gate.accept(msg.data)
        if verdict != "ok":
            self.get_logger().warning(
                f"motor torque command {msg.data!r} N m {verdict} "
                f"({self.gate.rejected} rejected, {self.gate.clamped} clamped so far); "
                f"{'kept the last valid one' if verdict == 'rejected' else 'limited to +-max'}",
                throttle_duration_sec=1.0, throttle_time_source_type=self._steady)
        if verdict == "rejected" and not self.lockstep:
            return      # realtime: a controller that sends only NaN is not heard from
        self._last_event_ns = time.monotonic_ns()
        if self._timed_out:
            self._timed_out = False
            self.get_logger().info("commands resumed")
        if self.lockstep and self._awaiting:
            if self.stalled:
                self.stalled = False
                self.get_logger().info(f"controller answered step {self.tick} again")
            self._advance()

    def _advance(self) -> None:
        self.plant.step(self.case.gear_ratio * self.gate.motor_torque_nm, self.steps_per_tick)
        self.tick += 1
        self._publish_state()
        if self.tick == self.max_ticks:
            self._finish()

    def _on_tick(self) -> None:
        if self.tick_wall_ns is not None and self.tick < len(self.tick_wall_ns):
            self.tick_wall_ns[self.tick] = time.monotonic_ns()
        self._check_command_timeout()
        self._advance()

    def _finish(self) -> None:
        self.finished, self._awaiting = True, False
        if self._ticker is not None:
            self._ticker.cancel()
        self.get_logger().info(f"finished at t = {self.plant.time_s:.3f} s "
                               f"({self.tick} steps of {1 / self.rate_hz:g} s)")

    def _publish_state(self) -> None:
        t_ns = self.plant.steps * self.dt_ns
        if self.clock_pub is not None:
            m.set_stamp(self._clock_msg.clock, t_ns)
            self.clock_pub.publish(self._clock_msg)
        surface, bit = self.plant.torques_nm()
        p = self.plant
        self.state_pub.publish(m.fill_joint_state(
            self._msg, t_ns, p.table_angle_rad, p.bit_angle_rad, p.table_speed_rad_s,
            p.bit_speed_rad_s, surface, bit))
        if self.tick % self._diagnostics_every == 0:
            self._publish_diagnostics(t_ns)

    def _publish_diagnostics(self, t_ns: int) -> None:
        c = self.gate.counts()
        warn = bool(c["rejected"] or c["clamped"] or self.timeouts or self.stalled)
        self.diagnostics_pub.publish(m.diagnostics_msg(
            t_ns, f"{self.get_name()}: commands", warn,
            "stalled" if self.stalled else ("bad commands or timeouts" if warn else "ok"),
            {**c, "timeouts": self.timeouts, "clock_mode": self.clock_mode,
             "sim_time_s": f"{t_ns * 1e-9:.3f}", "bit_stuck": self.plant.bit_stuck}))

    # --- timeouts ---
    def _check_command_timeout(self) -> None:
        idle_s = (time.monotonic_ns() - self._last_event_ns) * 1e-9
        if self._timed_out or idle_s <= self.command_timeout_s:
            return
        self._timed_out = True
        self.timeouts += 1
        if self.timeout_policy == "zero":
            self.gate.zero()
            action = "applying zero motor torque"
        else:
            action = f"holding the last command ({self.gate.motor_torque_nm:.1f} N m)"
        self.get_logger().warning(f"no motor torque command for {idle_s:.2f} s "
                                  f"(command_timeout_s = {self.command_timeout_s:g}): {action}")

    def _on_watchdog(self) -> None:
        if self.autostart and not self.started and self.ready():
            self.start()       # matched events alone can be missed across processes
        if not (self.lockstep and self._awaiting) or self.stalled:
            return
        idle_s = (time.monotonic_ns() - self._last_event_ns) * 1e-9
        if idle_s > self.command_timeout_s:
            self.stalled = True
            self.timeouts += 1
            self.failure = (
                f"lockstep stalled: no motor torque command answered step {self.tick} "
                f"(t = {self.plant.time_s:.3f} s) within command_timeout_s = "
                f"{self.command_timeout_s:g} s; is the controller running and subscribed to "
                f"{topics.JOINT_STATES}?")
            self.get_logger().error(self.failure)
            self.stop_future.set_result(self.failure)
            self._publish_diagnostics(self.plant.steps * self.dt_ns)

    # --- benchmarks ---
    def enable_timing(self, max_ticks: int) -> None:
        """Keep the steady-clock time [ns] of each realtime tick (for benchmarks/bench_rig)."""
        import numpy as np

        self.tick_wall_ns = np.zeros(max_ticks, dtype=np.int64)


def main(args=None) -> int:
    """Console script: init, spin until Ctrl-C (exit 0) or a lockstep stall (exit 1)."""
    from drill_twin.ros.spin import run_node

    return run_node(SimulatorNode, args, prog="simulator_node", description=__doc__)


if __name__ == "__main__":
    sys.exit(main())
