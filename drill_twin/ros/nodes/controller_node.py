"""``drill_controller``: one control law from :mod:`drill_twin.control` as a ROS 2 node.

Reads its table speed and surface torque from ``feedback_topic`` and answers every control
tick with one ``/drill/motor_torque_cmd``:

* ``/drill/joint_states`` (the truth): each state is a tick;
* ``/drill/surface_measurements`` (what the surface sensors read): it holds the latest
  delivered value of each channel (0 before the first) and answers each message whose stamp
  is newer than every one before, the last message of a tick (the topic contract,
  :mod:`drill_twin.live.topics`), with the values held then: what the offline loop feeds a
  law on sensed feedback. A law that needs a measurement the surface sensors do not give (the
  bit speed) is refused on this topic; none of the built-in laws does.

The law's ``update()`` is the same compiled kernel ``simulate()`` runs; the update interval is
the stamp difference of consecutive ticks (``control_period_s`` for the first one), so a
lockstep run repeats the offline closed loop. It reads no clock, so it needs no ``/clock``
(``use_sim_time:=true`` only stamps its log lines in simulation time).

The set-point follows ``/drill/speed_setpoint`` (rad/s, transient-local): the node starts at
its ``speed_setpoint_rpm`` parameter, and the latest of the two wins, a message once received
or a later live parameter change (until the next message).

With a ``scenario`` whose file has an autodriller (docs/control.md), the node runs it too,
a second loop beside the law: each ``/drill/axial_states`` (hook load, weight on bit) is
answered with one ``/drill/hoist_speed_cmd`` (the block speed [m/s, down positive]), the
update interval again the stamp difference; the simulator waits for both answers in
lockstep (its ``hoist_answers``), so the run repeats ``simulate(scenario=...)``.

Start-up: the node subscribes to its feedback only once its command publisher has every
reader the run needs (``min_command_subscribers``), the latched set-point is in (when its
writer is in the graph), and the feedback's writer is in this process's graph, so that the
new reader matches that writer on its own side first. Until the first feedback has been
handled, a 50 ms poll also takes what the readers hold (:mod:`drill_twin.ros.take_pending`):
a first message the executor leaves undelivered costs one poll, not a stalled lockstep run,
and the node logs it.

Parameters: ``controller`` (open_loop | pi | soft_torque | ztorque), ``speed_setpoint_rpm``
(live), ``feedback_topic``, the law's gains (live; defaults derived from the case, see
:mod:`drill_twin.control.tuning`), ``control_period_s``, ``min_command_subscribers``, and the
case keys (read from the same case YAML as the simulator).
"""

from __future__ import annotations

import math
import sys

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from drill_twin.control import LAWS, make_controller
from drill_twin.control.laws import GAIN_UNITS, check_surface_feedback
from drill_twin.live import topics
from drill_twin.ros import messages as m
from drill_twin.ros import qos
from drill_twin.ros.raw_io import raw_writer
from drill_twin.ros.take_pending import take_pending
from drill_twin.ros.param_guard import LiveParameters
from drill_twin.ros.params import (changed_case, declare_case_parameters, declare_run_parameters,
                                   float_descriptor)
from drill_twin.run import schema
from drill_twin.units import RAD_S_PER_RPM

SETPOINT = "speed_setpoint_rpm"
START_UP_POLL_S = 0.05      # the join poll, then the first messages' safety net (below)


class ControllerNode(Node):
    """The controller node; ``law`` is the :class:`~drill_twin.control.ControlLaw` it runs."""

    def __init__(self, case_base=None, **node_kwargs):
        super().__init__(topics.CONTROLLER_NODE, **node_kwargs)
        self.case = declare_case_parameters(self, case_base)
        p = declare_run_parameters(self, schema.CONTROLLER)
        name, setpoint = p["controller"], p[SETPOINT]
        defaults = make_controller(name, self.case, setpoint_rpm=setpoint).gains()
        gains = {}
        for gain in LAWS[name].gain_names:
            gains[gain] = self.declare_parameter(gain, defaults[gain], float_descriptor(
                f"{name} gain [{GAIN_UNITS[gain]}] (default derived from the case)")).value
        self.law = make_controller(name, self.case, setpoint_rpm=setpoint, **gains)
        # load (or compile) the law's kernel now, on a scratch copy, not in the first answer
        make_controller(name, self.case, setpoint_rpm=setpoint, **gains).update(0.0, 0.0, 0.01)
        self.control_period_s = p["control_period_s"]
        self.min_command_subscribers = p["min_command_subscribers"]
        self.feedback_topic = p["feedback_topic"]
        self._truth = self.feedback_topic == topics.JOINT_STATES
        self._location = None if self._truth else next(
            loc for loc, t in topics.MEASUREMENT_TOPICS.items() if t == self.feedback_topic)
        if not self._truth:
            check_surface_feedback(name, location=self._location)
            from drill_twin.sensors.channels import at, feeding

            fed = [feeding(self._location, role) for role in ("speed", "torque")]
            names = [c.name for c in at(self._location)]
            # (index of the speed, of the torque) in a message's values; None: 0.0
            self._feeds = tuple(None if c is None else names.index(c.name) for c in fed)
            self._held = [0.0] * len(names)      # the latest delivered value per channel
        self._fast = m.JointStateBytes()  # the simulator's state layout, read without messages
        self.autodriller = _scenario_autodriller(p["scenario"], self.case)
        self.hoist_updates = 0
        self._last_axial_ns: int | None = None
        self._axial_fast = m.JointStateBytes(topics.AXIAL_JOINTS)
        self.hoist_pub = None if self.autodriller is None else self.create_publisher(
            Float64, topics.local(topics.HOIST_SPEED_CMD), qos.command_qos(),
            event_callbacks=PublisherEventCallbacks(matched=self._on_matched))
        self.axial_sub = None
        self.updates = self.bad_states = self.bad_setpoints = self.setpoints = 0
        self.last_command_nm: float | None = None
        self._last_stamp_ns: int | None = None
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.command_pub = self.create_publisher(
            Float64, topics.local(topics.MOTOR_TORQUE_CMD), qos.command_qos(),
            event_callbacks=PublisherEventCallbacks(matched=self._on_matched))
        self.write_command = raw_writer(self.command_pub)     # once per period: raw_io
        # before the feedback subscription: the simulator's change is in the reader before the
        # state it applies to (it waits for the acknowledgement); the EventsExecutor runs the
        # callbacks in arrival order, the SingleThreadedExecutor a node's ready subscriptions
        # in creation order, so either runs this one first (test_rig_sensors.py checks both)
        # {topic: the most writers a subscription matched}: a witness for the rig's graph
        # guard (a set-point writer that came and went before a poll could see it)
        self.matched_writers: dict[str, int] = {}
        self.setpoint_sub = self.create_subscription(
            Float64, topics.local(topics.SPEED_SETPOINT), self._on_setpoint, qos.setpoint_qos(),
            event_callbacks=self._witness(topics.SPEED_SETPOINT))
        self.state_sub = None             # joined once the answers can reach their readers
        self.start_up_takes = 0           # first messages the start-up poll took itself
        self._join_poll = self.create_timer(START_UP_POLL_S, self._start_up_poll,
                                            clock=self._steady)
        self._join_states()
        self.live_parameters = LiveParameters(self, self._check_change, self._apply_change)
        self.get_logger().info(f"{name} at {setpoint:g} rpm on {self.feedback_topic}: " +
                               ", ".join(f"{k} = {v:.6g}" for k, v in self.law.gains().items()))

    # --- the loop ---
    @property
    def last_stamp_ns(self) -> int | None:
        """The stamp of the last tick answered [ns] (None before the first)."""
        return self._last_stamp_ns

    def _on_state_bytes(self, data: bytes) -> None:
        """A state as CDR bytes: the simulator's layout read directly, any other deserialised
        and checked (:meth:`_on_state`)."""
        row = self._fast.read(data)
        if row is None:
            try:
                msg = deserialize_message(data, JointState)
            except Exception as exc:         # a payload no JointState reads
                self._bad_state(f"cannot read it ({exc})")
                return
            self._on_state(msg)
            return
        sec, nanosec, _q_rt, _q_b, w_rt, w_b, surface, _t_b = row
        if math.isfinite(w_rt) and math.isfinite(w_b) and math.isfinite(surface):
            self._answer(sec * m.NS_PER_S + nanosec, w_rt, surface)
        else:
            self._bad_state(f"non-finite state: speeds {w_rt}, {w_b}, surface torque {surface}")

    def _on_state(self, msg: JointState) -> None:
        try:
            stamp_ns, w_rt, _w_b, surface = m.read_joint_state(msg)
        except m.BadJointState as exc:
            self._bad_state(str(exc))
            return
        self._answer(stamp_ns, w_rt, surface)

    def _answer(self, stamp_ns: int, w_rt: float, surface: float) -> None:
        if self._last_stamp_ns is None:
            dt_s = self.control_period_s
        elif stamp_ns > self._last_stamp_ns:
            dt_s = (stamp_ns - self._last_stamp_ns) / 1e9
        else:
            self._bad_state(f"stamp {stamp_ns} ns does not advance past {self._last_stamp_ns}")
            return
        self._last_stamp_ns = stamp_ns
        self.updates += 1
        self._send(self.law.update(w_rt, surface, dt_s))

    def _on_measurement(self, msg: JointState) -> None:
        try:
            stamp_ns, *values = m.read_measurement(msg, self._location)
        except m.BadJointState as exc:
            self._bad_state(str(exc))
            return
        for i, value in enumerate(values):
            if value is not None:
                self._held[i] = value
        if self._last_stamp_ns is not None and stamp_ns <= self._last_stamp_ns:
            return                        # a late sample of a tick already answered
        dt_s = self.control_period_s if self._last_stamp_ns is None else \
            (stamp_ns - self._last_stamp_ns) / 1e9
        self._last_stamp_ns = stamp_ns
        self.updates += 1
        speed, torque = (0.0 if i is None else self._held[i] for i in self._feeds)
        self._send(self.law.update(speed, torque, dt_s))

    def _on_axial_bytes(self, data: bytes) -> None:
        """An axial state: the autodriller's answer on the hoist (hook load, weight on bit)."""
        row = self._axial_fast.read(data)
        if row is None:
            try:
                msg = deserialize_message(data, JointState)
                names = list(msg.name)
                hook, bit = names.index("hook"), names.index("bit")
                stamp_ns = msg.header.stamp.sec * m.NS_PER_S + msg.header.stamp.nanosec
                hook_load, wob = float(msg.effort[hook]), float(msg.effort[bit])
            except Exception as exc:         # a payload or layout no axial state has
                self._bad_state(f"an axial state it cannot read ({exc})")
                return
        else:
            sec, nanosec, *_rest, hook_load, wob = row
            stamp_ns = sec * m.NS_PER_S + nanosec
        if not (math.isfinite(hook_load) and math.isfinite(wob)):
            self._bad_state(f"non-finite axial state: hook load {hook_load}, WOB {wob}")
            return
        if self._last_axial_ns is None:
            dt_s = self.control_period_s
        elif stamp_ns > self._last_axial_ns:
            dt_s = (stamp_ns - self._last_axial_ns) / 1e9
        else:
            self._bad_state(f"axial stamp {stamp_ns} ns does not advance past "
                            f"{self._last_axial_ns}")
            return
        self._last_axial_ns = stamp_ns
        self.hoist_updates += 1
        self.hoist_pub.publish(m.float64_bytes(self.autodriller.update(hook_load, wob, dt_s)))

    def _on_setpoint(self, msg: Float64) -> None:
        value = float(msg.data)
        if not math.isfinite(value):
            self.bad_setpoints += 1
            self.get_logger().warning(f"ignored a set-point of {value!r} rad/s on "
                                      f"{topics.SPEED_SETPOINT} ({self.bad_setpoints} so far)",
                                      throttle_duration_sec=1.0,
                                      throttle_time_source_type=self._steady)
            return
        self.setpoints += 1
        self.law.setpoint_rad_s = value
        if self.state_sub is None:
            self._join_states()

    def _send(self, motor_torque_nm: float) -> None:
        self.last_command_nm = motor_torque_nm
        self.write_command(m.float64_bytes(motor_torque_nm))

    def _join_states(self) -> None:
        """Subscribe to the states once the command publisher sees
        ``min_command_subscribers`` readers.

        A reliable, volatile command reaches only the readers matched when it is sent, so the
        first answer must wait for every reader the run needs (simulator, monitor, recorder);
        holding the state subscription back does that without queueing answers, and a
        simulator that starts once this subscription is matched (its
        ``wait_for_subscribers``) opens its answer window only when answers can go out. The
        minimum gates the start only: later commands go out whoever still reads them, so a
        recorder that stops does not stall the rig. Polled as well as on matched events,
        which can be missed across processes. With a set-point publisher in the graph, it
        also waits for its latched value (the simulator publishes it before the start), so
        the first answer already follows the topic."""
        if self.state_sub is None and \
                self.command_pub.get_subscription_count() >= self.min_command_subscribers \
                and (self.hoist_pub is None or self.hoist_pub.get_subscription_count() >= 1) \
                and (self.setpoints or not self.setpoint_sub.get_publisher_count()) \
                and self._feedback_writer_known():
            if self.hoist_pub is not None:        # first: the simulator waits for the states'
                self.axial_sub = self.create_subscription(
                    JointState, topics.local(topics.AXIAL_STATES), self._on_axial_bytes,
                    qos.state_qos(), raw=True,
                    event_callbacks=self._witness(topics.AXIAL_STATES))
            self.state_sub = self.create_subscription(
                JointState, topics.local(self.feedback_topic),
                self._on_state_bytes if self._truth else self._on_measurement,
                qos.state_qos() if self._truth else qos.measurement_qos(), raw=self._truth,
                event_callbacks=self._witness(self.feedback_topic))

    def _feedback_writer_known(self) -> bool:
        """This process's graph has a writer of the feedback topic (and of the axial states,
        when the hoist is answered): a reader created now matches it at once, on its own
        side, before the writer can match the reader and send. A reader created before its
        process knew the writer was matched by the writer first, and the writer's first
        samples then race the reader's own match."""
        topics_read = [self.feedback_topic] + ([topics.AXIAL_STATES] if self.hoist_pub else [])
        return all(self.count_publishers(self.resolve_topic_name(topics.local(t))) >= 1
                   for t in topics_read)

    def _start_up_poll(self) -> None:
        """Join (:meth:`_join_states`); once joined, until the first feedback (and the
        first axial state, when the hoist is answered) has been handled, take what the
        readers hold, set-point first (:mod:`drill_twin.ros.take_pending`): a first
        message the executor does not deliver costs one poll period, not a stall."""
        if self.state_sub is None:
            self._join_states()
            return
        fed = self.updates or self.bad_states
        axial_fed = self.axial_sub is None or self.hoist_updates
        if fed and axial_fed:
            self._join_poll.cancel()
            return
        take_pending(self.setpoint_sub)
        for sub, done in ((self.axial_sub, axial_fed), (self.state_sub, fed)):
            if done:
                continue
            n, age_ns = take_pending(sub)
            if n:
                self.start_up_takes += n
                late = age_ns > START_UP_POLL_S * 1e9 / 2
                self.get_logger().info(
                    f"took {n} message(s) on {sub.topic_name} that the executor had not "
                    f"delivered{f' in {age_ns / 1e6:.0f} ms' if late else ''} (start-up poll)")

    def _on_matched(self, _info) -> None:
        self._join_states()

    def _witness(self, topic: str) -> SubscriptionEventCallbacks:
        def on_matched(info) -> None:
            self.matched_writers[topic] = max(self.matched_writers.get(topic, 0),
                                              info.total_count)
        return SubscriptionEventCallbacks(matched=on_matched)

    def _bad_state(self, reason: str) -> None:
        self.bad_states += 1
        self.get_logger().warning(f"ignored a joint state ({self.bad_states} so far): {reason}",
                                  throttle_duration_sec=1.0,
                                  throttle_time_source_type=self._steady)

    # --- live parameters (guarded: drill_twin.ros.param_guard) ---
    def _check_change(self, params):
        """The new case of a change (None: no case key changes), with the law's gains checked
        on it. Raises to reject."""
        new = changed_case(self.case, params)
        gains = {p.name: p.value for p in params if p.name in self.law.gain_names}
        if gains:
            make_controller(self.law.name, new or self.case, **{**self.law.gains(), **gains})
        return new

    def _apply_change(self, new, params) -> None:
        if new is not None:
            self.case = self.law.case = new
        gains = {p.name: p.value for p in params if p.name in self.law.gain_names}
        if gains:
            self.law.set_gains(**gains)
        for p in params:
            if p.name == SETPOINT:
                self.law.setpoint_rad_s = float(p.value) * RAD_S_PER_RPM   # as the law does
        if gains or any(p.name == SETPOINT for p in params):
            self.get_logger().info(f"now {self.law.describe()}")


def _scenario_autodriller(scenario: str, case):
    """The autodriller of the scenario file (None: no scenario, or none in it), on the
    node's case (the scenario's overrides are among its case parameters)."""
    if not scenario:
        return None
    from drill_twin.scenario import load_scenario

    return load_scenario(scenario).make_autodriller(case)


def main(args=None) -> int:
    """Console script: init, spin until Ctrl-C."""
    from drill_twin.ros.spin import run_node

    return run_node(ControllerNode, args, prog="controller_node", description=__doc__,
                    params_node=schema.CONTROLLER)


if __name__ == "__main__":
    sys.exit(main())
