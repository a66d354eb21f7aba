"""``drill_simulator``: the drill-string plant as live ROS 2 topics (console: ``simulator_node``).

Publishes ``/drill/joint_states`` (and ``/clock`` in lockstep while read, ``/diagnostics`` each second of
sim time), ``/drill/speed_setpoint``, ``/drill/surface_measurements`` and
``/drill/downhole_measurements``, with axial dynamics ``/drill/axial_states`` (just before each
joint state), subscribes
``/drill/motor_torque_cmd`` (Float64) and ``/drill/motor_torque_cmd_stamped`` (WrenchStamped:
``torque.z`` with the stamp of the state it answers); the table gets ``n * T_m``; and
``/drill/hoist_speed_cmd`` (Float64, the block speed [m/s, down positive], held; in lockstep
with ``hoist_answers`` every state waits for it as well as for its torque). The physics is
:class:`drill_twin.physics.Plant`, the command checks :class:`~drill_twin.live.command_gate.
CommandGate`, when to advance :class:`~drill_twin.live.pacing.Pacing`, the scenario, set-point
and sensors of each tick :class:`~drill_twin.live.scenario_ticks.ScenarioTicks`, the parameters
the rows of :mod:`drill_twin.run.schema`; this node declares, converts messages and publishes.
With ``scenario`` (a file or shipped name) the node runs its timeline and sensors; its case,
model and rate must be the scenario's, ``duration_s`` too (0: the scenario's), and the case
keys and the set-point are the scenario's while it runs (live changes refused).

Clocks (``clock_mode``):

* ``lockstep``: the node owns time. It publishes the state of step k and advances only in the
  callback of the command that answers it (event-driven, the executor never blocks). A
  stamped command answers the state of its stamp: one with another stamp is dropped and
  counted (``dropped``). A plain command answers the newest state; one before the first
  state or beyond the answer to the last is counted (``extra``) and warned about: the plain
  type cannot say which state it answers, so such a controller's run is not exact. A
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
from rclpy.duration import Duration
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.task import Future
from std_msgs.msg import Float64
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState

from drill_twin.live import topics
from drill_twin.live.command_gate import MAX_HOIST_SPEED_M_S, CommandGate
from drill_twin.live.pacing import Event, Pacing
from drill_twin.live.scenario_ticks import ScenarioTicks, node_scenario
from drill_twin.physics import Plant, check_dt
from drill_twin.ros import messages as m
from drill_twin.ros import qos
from drill_twin.ros.param_guard import LiveParameters
from drill_twin.ros.raw_io import raw_taker, raw_writer
from drill_twin.ros.params import (case_key_names, changed_case, declare_case_parameters,
                                   declare_run_parameters)
from drill_twin.run import schema
from drill_twin.units import RAD_S_PER_RPM


class SimulatorNode(Node):
    """The plant node. Read ``failure``/``stalled``/``finished``/``gate.counts()`` from tests."""

    def __init__(self, case_base=None, **node_kwargs):
        super().__init__(topics.SIMULATOR_NODE, **node_kwargs)
        self.case = declare_case_parameters(self, case_base)
        p = declare_run_parameters(self, schema.SIMULATOR)
        self.model, self.dt_s, self.rate_hz = p["model"], p["dt_s"], p["publish_rate_hz"]
        self.clock_mode, self.duration_s = p["clock_mode"], p["duration_s"]
        self.autostart = p["autostart"]
        self.wait_for_subscribers = p["wait_for_subscribers"]
        self.wait_for_clock_subscribers = p["wait_for_clock_subscribers"]
        self.wait_for_setpoint_subscribers = p["wait_for_setpoint_subscribers"]
        self.wait_for_measurement_subscribers = p["wait_for_measurement_subscribers"]
        self.wait_for_downhole_subscribers = p["wait_for_downhole_subscribers"]
        self.hoist_answers = p["hoist_answers"]
        self.wait_for_axial_subscribers = p["wait_for_axial_subscribers"]
        check_dt(self.case, self.model, self.dt_s)
        self.scenario = timeline = None
        if p["scenario"]:
            self.scenario, timeline = node_scenario(p["scenario"], self.case, self.model,
                                                    self.dt_s, self.rate_hz, self.duration_s)
            self.case, self.duration_s = timeline.initial_case, timeline.duration_s
        self.steps_per_tick, self.dt_ns, ticks = schema.timing(self.dt_s, self.rate_hz,
                                                               self.duration_s)
        self.lockstep = self.clock_mode == "lockstep"
        self.plant = Plant(self.case, self.model, self.dt_s)
        if self.hoist_answers:
            self.plant.require_axial("hoist_answers")
        self.pacing = Pacing(self.lockstep, p["command_timeout_s"], p["command_timeout_policy"],
                             ticks if self.duration_s > 0 else -1, self.hoist_answers)
        self.plant.load_kernels()         # here, not in the first step (~0.3 s)
        self.ticks = ScenarioTicks(
            self.plant, 1.0 / self.rate_hz, self.steps_per_tick * self.dt_ns, timeline,
            None if self.scenario is None else self.scenario.sensors,
            p["speed_setpoint_rpm"] * RAD_S_PER_RPM)
        self.ticks.warm_up()              # the case changes' compiled paths, not mid-run
        self.gate = CommandGate(self.case.max_motor_torque_nm)
        self.failure: str | None = None
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)   # timers and log throttling
        self._state_bytes = m.JointStateBytes()    # states and clock published as CDR bytes
        self._diagnostics_every = max(1, round(self.rate_hz))
        self.tick_wall_ns = None          # set by enable_timing() (benchmarks)
        self.applied_table_torque_nm = None   # a list once keep_applied_torque() is called
        self.state_pub = self.create_publisher(
            JointState, topics.local(topics.JOINT_STATES), qos.state_qos(),
            event_callbacks=PublisherEventCallbacks(matched=self._on_matched))
        # readers of the topics published only when read, kept from the matched events (a
        # get_subscription_count per period costs more than the rest of the tick's Python)
        self._readers = {"clock": 0, "measurement": 0, "downhole": 0}
        self.clock_pub = self.create_publisher(
            ClockMsg, topics.CLOCK, qos.clock_qos(),
            event_callbacks=self._count_readers("clock")) if self.lockstep else None
        self.diagnostics_pub = self.create_publisher(DiagnosticArray,
                                                     topics.local(topics.DIAGNOSTICS),
                                                     qos.diagnostics_qos())
        self.setpoint_pub = self.create_publisher(Float64, topics.local(topics.SPEED_SETPOINT),
                                                  qos.setpoint_qos())
        self.measurement_pub = self.create_publisher(
            JointState, topics.local(topics.SURFACE_MEASUREMENTS), qos.measurement_qos(),
            event_callbacks=self._count_readers("measurement"))
        self._measurement_bytes = m.MeasurementBytes()
        self.downhole_pub = self.create_publisher(
            JointState, topics.local(topics.DOWNHOLE_MEASUREMENTS), qos.measurement_qos(),
            event_callbacks=self._count_readers("downhole"))
        self._downhole_bytes = m.MeasurementBytes("downhole")
        self.axial_pub = self.create_publisher(
            JointState, topics.local(topics.AXIAL_STATES), qos.state_qos()) \
            if self.plant.axial else None
        self._axial_bytes = m.JointStateBytes(topics.AXIAL_JOINTS)
        self._setpoint_msg = Float64(data=self.ticks.announce())
        self.setpoint_pub.publish(self._setpoint_msg)     # latched: readers have it at start
        self.setpoints_published = 1
        self.setpoint_unacked = 0         # set-points not acknowledged in time (warned)
        # command_tap(value): each plain command this subscription takes, as it takes it (the
        # in-process rig's monitor reads the commands here: one DDS delivery fewer per period)
        self.command_tap = None
        # state_tap(data), axial_tap(data): the bytes of each state and axial state, as they
        # are published (the in-process rig's monitor keeps them: no reader of its own)
        self.state_tap = self.axial_tap = None
        self.matched_writers: dict[str, int] = {}    # a witness for the rig's graph guard
        self.command_sub = self.create_subscription(
            Float64, topics.local(topics.MOTOR_TORQUE_CMD), self._on_command, qos.command_qos(),
            raw=True, event_callbacks=SubscriptionEventCallbacks(matched=self._command_matched))
        self.stamped_command_sub = self.create_subscription(
            WrenchStamped, topics.local(topics.MOTOR_TORQUE_CMD_STAMPED),
            self._on_stamped_command, qos.command_qos(),
            event_callbacks=SubscriptionEventCallbacks(matched=self._on_matched))
        self.hoist_sub = self.create_subscription(
            Float64, topics.local(topics.HOIST_SPEED_CMD), self._on_hoist, qos.command_qos(),
            raw=True, event_callbacks=SubscriptionEventCallbacks(matched=self._on_matched))
        # the per-period publishes and takes at the middleware call's cost (raw_io); the
        # state's writer is an attribute of its own so that a benchmark can time it
        self.write_state = raw_writer(self.state_pub)
        self._write_clock = raw_writer(self.clock_pub) if self.clock_pub is not None else None
        self._write_measurement = raw_writer(self.measurement_pub)
        self._write_downhole = raw_writer(self.downhole_pub)
        self._write_axial = raw_writer(self.axial_pub) if self.axial_pub is not None else None
        self._take_plain_command = raw_taker(self.command_sub)
        self._take_hoist = raw_taker(self.hoist_sub)
        self._last_hoist_answered = False     # lockstep: the last state's hoist answer
        self.state_stamp_ns = -1          # the stamp of the newest state published
        self._last_answered = False       # lockstep: the last state got its (one) answer
        self.on_drop = None               # on_drop(kind) after each dropped/extra (evaluate)
        period = min(0.05, self.command_timeout_s / 5)
        self._watchdog = self.create_timer(period, self._on_watchdog, clock=self._steady)
        self._ticker = None
        self.stop_future = Future()       # completed on a lockstep stall (main exits 1)
        self.live_parameters = LiveParameters(self, self._check_change, self._apply_change)
        self.get_logger().info(
            f"{self.case.case_name}, {self.model} model, dt {self.dt_s:g} s, "
            f"{self.rate_hz:g} Hz ({self.steps_per_tick} steps per tick), {self.clock_mode} "
            f"clock, command timeout {self.command_timeout_s:g} s ({self.timeout_policy})"
            + ("" if self.scenario is None else
               f", scenario {self.scenario.name} ({self.duration_s:g} s, "
               f"{len(timeline.events)} events)"))

    @property
    def last_answered(self) -> bool:
        """Lockstep: the answer to the last state came in."""
        return self._last_answered

    # --- what the pacing knows, for the rig, tests and diagnostics ---
    tick = property(lambda self: self.pacing.tick)          # index k of the last state sent
    started = property(lambda self: self.pacing.started)
    finished = property(lambda self: self.pacing.finished)
    stalled = property(lambda self: self.pacing.stalled)
    timeouts = property(lambda self: self.pacing.timeouts)
    command_timeout_s = property(lambda self: self.pacing.command_timeout_s)
    timeout_policy = property(lambda self: self.pacing.timeout_policy)

    # --- live parameters (guarded: drill_twin.ros.param_guard) ---
    def _check_change(self, params):
        """The new case of a change, checked as the plant will apply it (time step, memory
        budget); None if no case key changes. Raises to reject."""
        if self.scenario is not None:
            names = case_key_names()
            scenario_keys = [p.name for p in params if p.name in names
                             or p.name == "speed_setpoint_rpm"]
            if scenario_keys:
                raise ValueError(f"{scenario_keys[0]}: the scenario {self.scenario.name} sets "
                                 f"the case and the set-point while it runs")
        new = changed_case(self.case, params)
        if new is not None:
            self.plant.check_case(new)
        return new

    def _apply_change(self, new, params) -> None:
        if new is not None:
            self.plant.set_case(new)
            self.case = new
            self.gate.max_motor_torque_nm = new.max_motor_torque_nm
            self.get_logger().info("case changed at t = %.3f s: %s" % (self.plant.time_s, ", ".join(
                f"{p.name}={p.value}" for p in params if p.name in new.to_dict())))
        for p in params:
            if p.name == "speed_setpoint_rpm":
                self.ticks.set_setpoint(p.value * RAD_S_PER_RPM)     # published next tick
            elif p.name == "command_timeout_s":
                self.pacing.command_timeout_s = p.value
            elif p.name == "command_timeout_policy":
                self.pacing.timeout_policy = p.value

    # --- start ---
    def _count_readers(self, which: str) -> PublisherEventCallbacks:
        def on_matched(info) -> None:
            self._readers[which] = info.current_count
            self._on_matched(info)
        return PublisherEventCallbacks(matched=on_matched)

    def _refresh_readers(self) -> None:
        """The reader counts from the graph (at the start: a matched event may still be
        queued behind the check that found the readers there)."""
        for which, pub in (("clock", self.clock_pub), ("measurement", self.measurement_pub),
                           ("downhole", self.downhole_pub)):
            if pub is not None:
                self._readers[which] = pub.get_subscription_count()

    def _command_matched(self, info) -> None:
        self.matched_writers[topics.MOTOR_TORQUE_CMD] = max(
            self.matched_writers.get(topics.MOTOR_TORQUE_CMD, 0), info.total_count)
        self._on_matched(info)

    def _on_matched(self, _info) -> None:
        if self.autostart and not self.started and self.ready():
            self.start()

    def ready(self) -> bool:
        """True once the endpoints autostart waits for are matched."""
        if self.state_pub.get_subscription_count() < self.wait_for_subscribers:
            return False
        if self.setpoint_pub.get_subscription_count() < self.wait_for_setpoint_subscribers:
            return False
        if self.measurement_pub.get_subscription_count() < \
                self.wait_for_measurement_subscribers:
            return False
        if self.downhole_pub.get_subscription_count() < self.wait_for_downhole_subscribers:
            return False
        if self.axial_pub is not None and \
                self.axial_pub.get_subscription_count() < self.wait_for_axial_subscribers:
            return False
        if self.lockstep:
            if self.clock_pub.get_subscription_count() < self.wait_for_clock_subscribers:
                return False
            if self.hoist_answers and self.hoist_sub.get_publisher_count() < 1:
                return False
            return self.command_sub.get_publisher_count() + \
                self.stamped_command_sub.get_publisher_count() >= 1
        return True

    def start(self) -> None:
        """Publish the state at t = 0 and begin (lockstep: wait for its answer)."""
        if self.started:
            return
        self._wait_setpoint_acked()   # the set-point at t = 0 is in every reader
        self._refresh_readers()
        self._publish_state()     # first: the answer window opens once the state is out
        self.pacing.start(time.monotonic_ns())
        if not self.lockstep:
            self._ticker = self.create_timer(1.0 / self.rate_hz, self._on_tick,
                                             clock=self._steady)

    # --- commands, ticks and the watchdog: Pacing decides, the node acts ---
    def _on_command(self, data: bytes) -> None:
        value = m.read_float64(data)
        if self.command_tap is not None:
            self.command_tap(value)
        if self.lockstep and not self.pacing.awaiting:
            if self.finished and not self._last_answered:
                self._last_answered = True        # the answer to the last state: counted
                self.gate.accept(value)           # as every answer, moves nothing
                return
            when = "after the answer to the last state" if self.finished else \
                "before the first state"
            self._drop("extra", f"motor torque command {value!r} N m answers no state "
                                f"({when}); a plain Float64 cannot say which state it "
                                f"answers: send one per state, or use "
                                f"{topics.MOTOR_TORQUE_CMD_STAMPED}")
            return
        self._take(value)

    def _on_stamped_command(self, msg: WrenchStamped) -> None:
        value, stamp_ns = msg.wrench.torque.z, m.stamp_ns(msg.header.stamp)
        if self.lockstep:
            current = stamp_ns == self.state_stamp_ns
            if current and not self.pacing.awaiting and self.finished \
                    and not self._last_answered:
                self._last_answered = True
                self.gate.accept(value)
                return
            if not (current and self.pacing.awaiting):
                self._drop("dropped", f"stamped motor torque command {value!r} N m for "
                                      f"t = {stamp_ns * 1e-9:.6f} s dropped: it is not the "
                                      f"state waiting for an answer "
                                      f"(t = {self.state_stamp_ns * 1e-9:.6f} s)")
                return
        self._take(value, "dropped")

    def _on_hoist(self, data: bytes) -> None:
        """A hoist command: through the gate, held. In lockstep with ``hoist_answers`` it is
        the hoist's answer to the waiting state (a second one is counted, never applied)."""
        value = m.read_float64(data)
        if self.lockstep and self.hoist_answers:
            if not self.pacing.awaiting or self.pacing.answered("hoist"):
                if self.finished and not self._last_hoist_answered:
                    self._last_hoist_answered = True    # the last state's: counted, moves
                    self._gate_hoist(value)             # nothing
                    return
                n = self.gate.drop_hoist()
                self.get_logger().warning(
                    f"hoist speed command {value!r} m/s answers no state (a second answer, "
                    f"or none is waiting): not applied ({n} hoist_extra so far)",
                    throttle_duration_sec=1.0, throttle_time_source_type=self._steady)
                if self.on_drop is not None:
                    self.on_drop("extra")
                return
            self._gate_hoist(value)
            self._act(self.pacing.command(True, time.monotonic_ns(), "hoist"))
            return
        self._gate_hoist(value)

    def _gate_hoist(self, value) -> None:
        if not self.plant.axial:
            self.gate.hoist_received += 1
            self.gate.hoist_rejected += 1
            self.get_logger().warning(
                f"hoist speed command {value!r} m/s ignored: the {self.model} model of "
                f"{self.case.case_name} has no axial dynamics ({self.gate.hoist_rejected} so "
                f"far)", throttle_duration_sec=5.0, throttle_time_source_type=self._steady)
            return
        if self.gate.accept_hoist(value) != "ok":
            self.get_logger().warning(
                f"hoist speed command {value!r} m/s rejected (not a finite speed within "
                f"+-{MAX_HOIST_SPEED_M_S:g} m/s; {self.gate.hoist_rejected} rejected so "
                f"far); kept the last valid one", throttle_duration_sec=1.0,
                throttle_time_source_type=self._steady)

    def halt(self) -> None:
        """Publish no more states (the caller's verdict on the run is in): a controller that
        floods the rig with answers then stops, since no state asks for more."""
        self.pacing.halt()

    def _drop(self, kind: str, why: str) -> None:
        n = self.gate.drop(kind)
        self.get_logger().warning(f"{why} ({n} {kind} so far)", throttle_duration_sec=1.0,
                                  throttle_time_source_type=self._steady)
        if self.on_drop is not None:
            self.on_drop(kind)

    def _take(self, value, second: str = "extra") -> None:
        """One command that answers the newest state (lockstep) or applies now (realtime);
        a second torque answer to a state still waiting for its hoist answer is counted as
        ``second`` and not applied."""
        if self.lockstep and self.pacing.awaiting and self.pacing.answered("torque"):
            self._drop(second, f"motor torque command {value!r} N m is a second answer to "
                               f"the state waiting for its hoist answer: not applied")
            return
        verdict = self.gate.accept(value)
        if verdict != "ok":
            self.get_logger().warning(
                f"motor torque command {value!r} N m {verdict} "
                f"({self.gate.rejected} rejected, {self.gate.clamped} clamped so far); "
                f"{'kept the last valid one' if verdict == 'rejected' else 'limited to +-max'}",
                throttle_duration_sec=1.0, throttle_time_source_type=self._steady)
        self._act(self.pacing.command(verdict != "rejected", time.monotonic_ns()))

    def _on_tick(self) -> None:
        if self.tick_wall_ns is not None and self.tick < len(self.tick_wall_ns):
            self.tick_wall_ns[self.tick] = time.monotonic_ns()
        self._act(self.pacing.timer_tick(time.monotonic_ns()))

    def _on_watchdog(self) -> None:
        if self.autostart and not self.started and self.ready():
            self.start()       # matched events alone can be missed across processes
        self._act(self.pacing.watchdog(time.monotonic_ns()))

    def _act(self, events) -> None:
        for event in events:
            if event is Event.ADVANCE:
                torque = self.case.gear_ratio * self.gate.motor_torque_nm
                if self.applied_table_torque_nm is not None:
                    self.applied_table_torque_nm.append(torque)
                self.plant.step(torque, self.steps_per_tick,
                                hoist_speed_m_s=self.gate.take_hoist())
                self._publish_state()
                self.pacing.published(time.monotonic_ns())
            elif event is Event.FINISHED:
                if self._ticker is not None:
                    self._ticker.cancel()
                self.get_logger().info(f"finished at t = {self.plant.time_s:.3f} s "
                                       f"({self.tick} steps of {1 / self.rate_hz:g} s)")
            elif event is Event.RESUMED:
                self.get_logger().info("commands resumed")
            elif event is Event.ANSWERED_AGAIN:
                self.get_logger().info(
                    f"controller answered step {self.pacing.stalled_tick} again")
            elif event in (Event.TIMEOUT_HOLD, Event.TIMEOUT_ZERO):
                self._on_timeout(event)
            elif event is Event.STALLED:
                self._on_stall()

    def _on_timeout(self, event) -> None:
        if event is Event.TIMEOUT_ZERO:
            self.gate.zero()
            action = "applying zero motor torque"
        else:
            action = f"holding the last command ({self.gate.motor_torque_nm:.1f} N m)"
        self.get_logger().warning(f"no motor torque command for {self.pacing.idle_s:.2f} s "
                                  f"(command_timeout_s = {self.command_timeout_s:g}): {action}")

    def _on_stall(self) -> None:
        what = " and ".join({"torque": "motor torque", "hoist": "hoist speed"}[c]
                            for c in self.pacing.missing())
        self.failure = (
            f"lockstep stalled: no {what} command answered step {self.tick} "
            f"(t = {self.plant.time_s:.3f} s) within command_timeout_s = "
            f"{self.command_timeout_s:g} s; is the controller running and subscribed to "
            f"{topics.JOINT_STATES}?")
        self.get_logger().error(self.failure)
        self.stop_future.set_result(self.failure)
        self._publish_diagnostics(self.plant.steps * self.dt_ns)

    # --- publishing ---
    def _publish_tick(self) -> None:
        """The set-point (if it changes at this tick) and the surface and downhole
        measurements of the tick, before its state. A set-point change must be in every
        reader before the state it applies to: the node waits (at most
        ``command_timeout_s``) for the readers to acknowledge it (DDS does not order two
        topics)."""
        # volatile topics: with no reader there is no one to deliver to, the ideal sensors'
        # messages are not built
        downhole, surface = self._readers["downhole"] > 0, self._readers["measurement"] > 0
        out = self.ticks.before_state(self.tick, downhole, surface)
        if out.setpoint_rad_s is not None:
            self._setpoint_msg.data = out.setpoint_rad_s
            self.setpoint_pub.publish(self._setpoint_msg)
            self.setpoints_published += 1
            self._wait_setpoint_acked()
        if surface:
            for stamp_ns, *values in out.measurements:
                self._write_measurement(self._measurement_bytes.pack(stamp_ns, *values))
        if downhole:
            for stamp_ns, *values in out.downhole:
                self._write_downhole(self._downhole_bytes.pack(stamp_ns, *values))

    def _wait_setpoint_acked(self) -> None:
        if not self.setpoint_pub.wait_for_all_acked(
                Duration(nanoseconds=round(self.command_timeout_s * 1e9))):
            self.setpoint_unacked += 1
            self.get_logger().warning(
                f"the set-point {self._setpoint_msg.data:.6g} rad/s was not acknowledged by "
                f"every reader within {self.command_timeout_s:g} s; going on",
                throttle_duration_sec=1.0, throttle_time_source_type=self._steady)

    def _drain_plain_commands(self) -> None:
        """Lockstep, before the next state goes out: a plain command already here cannot
        answer it (it was sent before the state): an extra answer to an earlier one. Taken
        from the subscription's queue (both executors then find it empty)."""
        while (data := self._take_plain_command()) is not None:
            value = m.read_float64(data)
            if self.command_tap is not None:
                self.command_tap(value)
            self._drop("extra", f"motor torque command {value!r} N m arrived "
                                f"before the state it would answer went out: a second "
                                f"answer to an earlier state, not applied (a plain "
                                f"Float64 cannot say which state it answers; use "
                                f"{topics.MOTOR_TORQUE_CMD_STAMPED})")
        if not self.hoist_answers:
            return
        while (data := self._take_hoist()) is not None:
            n = self.gate.drop_hoist()
            self.get_logger().warning(
                f"hoist speed command {m.read_float64(data)!r} m/s arrived before the state "
                f"it would answer went out: a second answer to an earlier state, not applied "
                f"({n} hoist_extra so far)", throttle_duration_sec=1.0,
                throttle_time_source_type=self._steady)

    def _publish_state(self) -> None:
        if self.lockstep:
            self._drain_plain_commands()
        self._publish_tick()
        t_ns = self.plant.steps * self.dt_ns
        self.state_stamp_ns = t_ns
        if self.clock_pub is not None and self._readers["clock"]:   # volatile: as above
            self._write_clock(m.clock_bytes(t_ns))
        p = self.plant
        if self.axial_pub is not None:          # the Plant's axial properties, in one read
            ax = p.extra_outputs()
            data = self._axial_bytes.pack(
                t_ns, p.hook_travel_m, p.bit_travel_m, p.hoist_speed_m_s,
                ax["bit_axial_velocity_m_s"], ax["hook_load_n"], ax["weight_on_bit_n"])
            self._write_axial(data)
            if self.axial_tap is not None:
                self.axial_tap(data)
        data = self._state_bytes.pack(t_ns, *p.state_row())
        self.write_state(data)
        if self.state_tap is not None:
            self.state_tap(data)
        if self.tick % self._diagnostics_every == 0:
            self._publish_diagnostics(t_ns)

    def _publish_diagnostics(self, t_ns: int) -> None:
        c = self.gate.counts()
        warn = bool(c["rejected"] or c["clamped"] or c["dropped"] or c["extra"]
                    or c.get("hoist_rejected") or c.get("hoist_extra")
                    or self.timeouts or self.stalled)
        self.diagnostics_pub.publish(m.diagnostics_msg(
            t_ns, f"{self.get_name()}: commands", warn,
            "stalled" if self.stalled else ("bad commands or timeouts" if warn else "ok"),
            {**c, "timeouts": self.timeouts, "clock_mode": self.clock_mode,
             "sim_time_s": f"{t_ns * 1e-9:.3f}", "bit_stuck": self.plant.bit_stuck}))

    # --- benchmarks ---
    def enable_timing(self, max_ticks: int) -> None:
        """Keep the steady-clock time [ns] of each realtime tick (for benchmarks/bench_rig)."""
        import numpy as np

        self.tick_wall_ns = np.zeros(max_ticks, dtype=np.int64)

    def keep_applied_torque(self) -> list:
        """From now on, append the table torque T_rt [N m] the plant steps with in each
        control period (after the command gate) to the returned list (off by default: a
        live node runs for days). The evaluation scores what was applied, whoever sent what."""
        if self.applied_table_torque_nm is None:
            self.applied_table_torque_nm = []
        return self.applied_table_torque_nm


def main(args=None) -> int:
    """Console script: init, spin until Ctrl-C (exit 0) or a lockstep stall (exit 1)."""
    from drill_twin.ros.spin import run_node

    return run_node(SimulatorNode, args, prog="simulator_node", description=__doc__,
                    params_node=schema.SIMULATOR)


if __name__ == "__main__":
    sys.exit(main())
