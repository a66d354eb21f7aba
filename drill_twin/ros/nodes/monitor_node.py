"""``drill_rig_monitor``: what the rig saw, for its summary (states, commands, diagnostics).

Used by :mod:`drill_twin.rig` in both modes (one process, or nodes as OS processes). It keeps
every ``/drill/joint_states`` and ``/drill/motor_torque_cmd`` sample in growable arrays (and
``/drill/axial_states``) and completes ``done`` once ``expected_states`` states (and, in
lockstep, as many commands; with ``expect_axial``, as many axial states) came in. With
``read_commands`` off it does not subscribe to the commands: whoever builds it hands them to
:meth:`MonitorNode.take_command` (the in-process rig: those the simulator's subscription takes).
With ``read_states`` off it does not subscribe to the states and axial states either: whoever
builds it hands it the bytes the simulator published (:meth:`MonitorNode.take_own_state`,
:meth:`MonitorNode.take_axial`; the simulator node's ``state_tap`` and ``axial_tap``), one
DDS delivery fewer per control period. The simulator's own states are kept as bytes and read
all at once when ``stamps_ns`` or ``values`` is read (the same numbers). Only a monitor in the
simulator's process can do that; the processes rig's monitor reads the topics.
"""

from __future__ import annotations

import time
from array import array

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from drill_twin.live import topics
from drill_twin.ros import messages as m
from drill_twin.ros import qos


OWN_BYTES = 1 << 20      # the simulator's own states are read at least every 1 MiB of them


class MonitorNode(Node):
    """Collects the rig's topics; ``progress(fraction)`` is called every 1 % of the run."""

    def __init__(self, expected_states: int, wait_for_commands: bool = True, progress=None,
                 expect_axial: bool = False, read_commands: bool = True, read_states: bool = True,
                 **node_kwargs):
        super().__init__("drill_rig_monitor", **node_kwargs)
        self.expected_states, self.wait_for_commands = expected_states, wait_for_commands
        self.progress = progress
        self._stamps_ns = array("q")      # stamps_ns, values: with the unread own states
        self._values = array("d")         # 6 per state: positions, velocities, efforts
        self._own = bytearray()           # the simulator's own states not read yet
        self.states = 0                   # states received
        self.commands_nm = array("d")
        self.expect_axial = expect_axial
        self.axial_stamps_ns = array("q")
        self.axial_values = array("d")    # 6 per axial state: positions, velocities, efforts
        self._axial_fast = m.JointStateBytes(topics.AXIAL_JOINTS)
        self.diagnostics: dict = {}
        self.bad_states = 0
        self.first_state_s = self.last_state_s = None   # time.monotonic() of receipt
        self.done = Future()
        self._every = max(1, expected_states // 100)
        self._fast = m.JointStateBytes()    # the simulator's layout, read without messages
        # {topic: the most writers each reader ever matched} (the rig's graph guard)
        self.matched_writers: dict[str, int] = {}
        # read_states False: the states come through take_own_state and take_axial
        self.state_sub = self.create_subscription(
            JointState, topics.local(topics.JOINT_STATES), self.take_state,
            qos.state_qos(), raw=True,
            event_callbacks=self._matched(topics.JOINT_STATES)) if read_states else None
        # read_commands False: the commands come through take_command (the in-process rig
        # hands it what the simulator's own subscription takes)
        self.command_sub = self.create_subscription(
            Float64, topics.local(topics.MOTOR_TORQUE_CMD), self._on_command,
            qos.command_qos(), raw=True,
            event_callbacks=self._matched(topics.MOTOR_TORQUE_CMD)) if read_commands else None
        self.axial_sub = self.create_subscription(
            JointState, topics.local(topics.AXIAL_STATES), self.take_axial,
            qos.state_qos(), raw=True,
            event_callbacks=self._matched(topics.AXIAL_STATES)) if read_states else None
        # a witness only (the rig's graph guard): the set-point's writers, counted
        self.create_subscription(Float64, topics.local(topics.SPEED_SETPOINT), lambda _m: None,
                                 qos.setpoint_qos(),
                                 event_callbacks=self._matched(topics.SPEED_SETPOINT))
        self.create_subscription(DiagnosticArray, topics.local(topics.DIAGNOSTICS),
                                 self._on_diagnostics, qos.diagnostics_qos(),
                                 event_callbacks=self._matched(topics.DIAGNOSTICS))

    def _matched(self, topic: str) -> SubscriptionEventCallbacks:
        """Keep the cumulative count of writers matched (a writer that came and went too)."""
        def on_matched(info) -> None:
            self.matched_writers[topic] = max(self.matched_writers.get(topic, 0),
                                              info.total_count)
        return SubscriptionEventCallbacks(matched=on_matched)

    @property
    def stamps_ns(self) -> array:
        """The stamp of each state received [ns]."""
        if self._own:
            self._read_own()
        return self._stamps_ns

    @property
    def values(self) -> array:
        """6 values per state received: positions, velocities, efforts."""
        if self._own:
            self._read_own()
        return self._values

    def take_own_state(self, data: bytes) -> None:
        """One state as the simulator publishes it (its own layout: the bytes of its
        ``state_tap``), kept as it is and read with the others when they are read."""
        self._own += data
        if len(self._own) >= OWN_BYTES:
            self._read_own()
        self._received()

    def _read_own(self) -> None:
        own, self._own = bytes(self._own), bytearray()
        rows = self._fast.read_all(own)
        if rows is None:                 # not the simulator's layout after all: one by one
            size = self._fast.size
            for at in range(0, len(own) - size + 1, size):
                row = self._fast.read(own[at:at + size])
                if row is None:
                    self.bad_states += 1
                else:
                    self._stamps_ns.append(row[0] * m.NS_PER_S + row[1])
                    self._values.extend(row[2:])
            return
        stamps, values = rows
        self._stamps_ns.frombytes(stamps.tobytes())
        self._values.frombytes(values.tobytes())

    def take_state(self, data: bytes) -> None:
        """One ``/drill/joint_states`` sample as CDR bytes (as it went out on the topic)."""
        row = self._fast.read(data)
        if row is None:                     # another layout: the general path
            self._on_state(deserialize_message(data, JointState))
            return
        self._store(row[0] * m.NS_PER_S + row[1], row[2:])

    def _on_state(self, msg: JointState) -> None:
        if len(msg.position) != 2 or len(msg.velocity) != 2 or len(msg.effort) != 2:
            self.bad_states += 1
            return
        self._store(m.stamp_ns(msg.header.stamp), (*msg.position, *msg.velocity, *msg.effort))

    def _store(self, stamp_ns: int, values) -> None:
        """One state: stamp [ns] and positions, velocities, efforts (6 values)."""
        if self._own:
            self._read_own()              # in the order they came
        self._stamps_ns.append(stamp_ns)
        self._values.extend(values)
        self._received()

    def _received(self) -> None:
        self.last_state_s = time.monotonic()
        if self.first_state_s is None:
            self.first_state_s = self.last_state_s
        self.states = n = self.states + 1
        if self.progress is not None and n % self._every == 0:
            self.progress(min(1.0, n / self.expected_states))
        if n >= self.expected_states:        # (_check_done's own first test, without a call)
            self._check_done()

    def take_axial(self, data: bytes) -> None:
        """One ``/drill/axial_states`` sample as CDR bytes (as it went out on the topic)."""
        row = self._axial_fast.read(data)
        if row is None:
            msg = deserialize_message(data, JointState)
            if len(msg.position) != 2 or len(msg.velocity) != 2 or len(msg.effort) != 2:
                self.bad_states += 1
                return
            row = (*divmod(m.stamp_ns(msg.header.stamp), m.NS_PER_S), *msg.position,
                   *msg.velocity, *msg.effort)
        self.axial_stamps_ns.append(row[0] * m.NS_PER_S + row[1])
        self.axial_values.extend(row[2:])
        self._check_done()

    def _on_command(self, data: bytes) -> None:
        self.take_command(m.read_float64(data))

    def take_command(self, value: float) -> None:
        """One motor torque command [N m] as it arrived on the topic."""
        self.commands_nm.append(value)
        if self.states >= self.expected_states:
            self._check_done()

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            self.diagnostics[status.name] = {kv.key: kv.value for kv in status.values}

    def counts_text(self) -> str:
        """What has come in against what the run waits for, e.g. ``1201 of 1201 states,
        1200 commands, 1201 axial states`` (for a stalled run's message)."""
        parts = [f"{self.states} of {self.expected_states} states"]
        if self.wait_for_commands:
            parts.append(f"{len(self.commands_nm)} commands")
        if self.expect_axial:
            parts.append(f"{len(self.axial_stamps_ns)} axial states")
        return ", ".join(parts)

    @property
    def sim_time_s(self) -> float:
        """Stamp of the newest state received [s] (0 before the first)."""
        return self.stamps_ns[-1] / 1e9 if self.stamps_ns else 0.0

    @property
    def span_s(self) -> float:
        """Wall time from the first to the last state received [s]."""
        return 0.0 if self.first_state_s is None else self.last_state_s - self.first_state_s

    def _check_done(self) -> None:
        if self.done.done() or self.states < self.expected_states:
            return
        if self.wait_for_commands and len(self.commands_nm) < self.expected_states:
            return
        if self.expect_axial and len(self.axial_stamps_ns) < self.expected_states:
            return
        if self.progress is not None:
            self.progress(1.0)
        self.done.set_result("finished")
