"""The rig's topic contract: names, joint names and message layout (users code against it).

* ``/drill/joint_states`` (sensor_msgs/JointState), published by the simulator:
  ``name = ["rotary_table", "bit"]``, ``position`` [rad], ``velocity`` [rad/s],
  ``effort = [surface pipe torque, torque on bit T_ab]`` [N m], ``header.stamp`` = sim time.
* ``/drill/axial_states`` (sensor_msgs/JointState), published by the simulator when the run
  has axial dynamics (lumped_axial with ``axial_dynamics: true``), each just before the
  ``/drill/joint_states`` of the same stamp: ``name = ["hook", "bit"]``, ``position`` [m,
  along the hole, down positive: the block's travel and the bit's since t = 0],
  ``velocity`` [m/s: the hoist's block speed, the bit's axial velocity], ``effort = [hook
  load, weight on bit]`` [N], ``header.stamp`` = sim time.
* ``/drill/hoist_speed_cmd`` (std_msgs/Float64): the hoist's block speed [m/s, down
  positive], held like the torque command until the next one (a run with axial dynamics;
  NaN, infinite or beyond +-``MAX_HOIST_SPEED_M_S`` is refused and counted, the last valid
  one kept). In lockstep with the simulator's ``hoist_answers`` (a controller that commands
  the hoist), a state waits for one answer on this topic as well as its torque answer, and
  both apply to the next control period; one beyond that is counted (``hoist_extra``).
  Without it, a hoist command applies from the next control period on.
* ``/drill/motor_torque_cmd`` (std_msgs/Float64): motor-side torque [N m]; the table gets n T_m.
  In lockstep it answers the newest state: one command per state (it carries nothing that
  says which state it answers; the simulator counts and warns about one beyond that).
* ``/drill/motor_torque_cmd_stamped`` (geometry_msgs/WrenchStamped): the same torque in
  ``wrench.torque.z`` (about the string's axis; the other fields unused), ``header.stamp`` =
  the stamp of the state it answers. In lockstep the simulator drops (and counts) one whose
  stamp is not the state waiting for its answer, so every state is paired with its own answer.
* ``/clock`` (rosgraph_msgs/Clock): published by the simulator whenever it owns time (lockstep).
* ``/diagnostics`` (diagnostic_msgs/DiagnosticArray): the simulator's command counters, 1 Hz of
  sim time.
* ``/drill/bit_estimate`` (sensor_msgs/JointState), published by the observer
  (``drill_observer``): one joint ``bit``, ``velocity`` = estimated bit speed [rad/s],
  ``effort`` = estimated torque on bit [N m], ``header.stamp`` = the time the estimate
  refers to (the surface sample's time minus the wave travel time).
* ``/drill/speed_setpoint`` (std_msgs/Float64), published by the simulator: the table speed
  set-point [rad/s], as it starts up and whenever it changes (the scenario's, or without one the
  simulator's ``speed_setpoint_rpm``); reliable, keep-last 1, transient-local, so a late
  joiner gets the current value. The value at t = 0 goes out as the simulator starts up,
  before the run; a change is published before the state of the control period it applies
  to, and the simulator waits until every reader has acknowledged it before it publishes
  that state. Built-in controllers follow it (the latest value wins: a message
  replaces the ``speed_setpoint_rpm`` parameter, a later parameter change replaces the
  message's value until the next message).
* ``/drill/surface_measurements`` (sensor_msgs/JointState), published by the simulator: what
  the rig's surface sensors read (:mod:`drill_twin.sensors`: sample rate, latency, noise,
  quantisation, seed; ideal without a scenario's sensors). One joint ``rotary_table``;
  ``velocity`` = the table speed sample [rad/s], ``effort`` = the surface torque sample
  [N m], each empty when that channel has no sample of this stamp; ``position`` empty;
  ``header.stamp`` = the sample time. Delivered at the control tick ``latency`` after the
  sample, oldest first. Every control tick ends with a message stamped with the tick's own
  time: the sample taken at that tick if it is delivered at once, else a message with empty
  ``velocity`` and ``effort`` (the tick mark). So a message whose stamp is newer than every
  one before ends a tick: everything delivered up to then is in (what a controller on these
  measurements answers, in lockstep).
* ``/drill/downhole_measurements`` (sensor_msgs/JointState), published by the simulator: what
  the downhole sensor delivers through its telemetry (:mod:`drill_twin.sensors.telemetry`;
  ideal without a scenario's ``downhole`` block). One entry per channel sampled at this
  stamp, ``name`` = the channel (``bit_speed``, ``torque_on_bit``, ``weight_on_bit``, in that
  order; a channel the telemetry does not send never appears), ``position`` = its value in
  SI (rad/s, N m, N); ``velocity`` and ``effort`` empty; ``header.stamp`` = the sample time
  (downhole). The same tick rule as the surface topic: every control tick ends with a
  message stamped with the tick's time, the frame sampled then if delivered at once, else
  the tick mark with no entries.
"""

JOINT_STATES = "/drill/joint_states"
MOTOR_TORQUE_CMD = "/drill/motor_torque_cmd"
MOTOR_TORQUE_CMD_STAMPED = "/drill/motor_torque_cmd_stamped"
CLOCK = "/clock"
DIAGNOSTICS = "/diagnostics"
BIT_ESTIMATE = "/drill/bit_estimate"
SPEED_SETPOINT = "/drill/speed_setpoint"
SURFACE_MEASUREMENTS = "/drill/surface_measurements"
DOWNHOLE_MEASUREMENTS = "/drill/downhole_measurements"
AXIAL_STATES = "/drill/axial_states"
HOIST_SPEED_CMD = "/drill/hoist_speed_cmd"
#: sensor location (drill_twin.sensors.channels) -> the topic its channels are published on
MEASUREMENT_TOPICS = {"surface": SURFACE_MEASUREMENTS, "downhole": DOWNHOLE_MEASUREMENTS}

JOINT_NAMES = ("rotary_table", "bit")
AXIAL_JOINTS = ("hook", "bit")
ESTIMATE_JOINTS = ("bit",)
MEASUREMENT_JOINTS = ("rotary_table",)

#: (topic, message type as "pkg/msg/Name") of everything the rig publishes
RIG_TOPICS = (
    (JOINT_STATES, "sensor_msgs/msg/JointState"),
    (MOTOR_TORQUE_CMD, "std_msgs/msg/Float64"),
    (CLOCK, "rosgraph_msgs/msg/Clock"),
    (DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray"),
    (BIT_ESTIMATE, "sensor_msgs/msg/JointState"),
    (SPEED_SETPOINT, "std_msgs/msg/Float64"),
    (SURFACE_MEASUREMENTS, "sensor_msgs/msg/JointState"),
    (DOWNHOLE_MEASUREMENTS, "sensor_msgs/msg/JointState"),
    (MOTOR_TORQUE_CMD_STAMPED, "geometry_msgs/msg/WrenchStamped"),
    (AXIAL_STATES, "sensor_msgs/msg/JointState"),
    (HOIST_SPEED_CMD, "std_msgs/msg/Float64"),
)



def local(name: str) -> str:
    """The name a node creates its endpoint with: relative (``drill/joint_states``), so that
    the node's namespace (``__ns:=/rig1``) moves it (``/rig1/drill/joint_states``); with no
    namespace it is the contract's name. ``/clock`` stays absolute, as ROS reads it; a
    namespaced rig remaps it (:mod:`drill_twin.live.isolation`)."""
    return name if name == CLOCK else name.lstrip("/")


SIMULATOR_NODE = "drill_simulator"
CONTROLLER_NODE = "drill_controller"
OBSERVER_NODE = "drill_observer"
