"""The rig's topic contract: names, joint names and message layout (users code against it).

* ``/drill/joint_states`` (sensor_msgs/JointState), published by the simulator:
  ``name = ["rotary_table", "bit"]``, ``position`` [rad], ``velocity`` [rad/s],
  ``effort = [surface pipe torque, torque on bit T_ab]`` [N m], ``header.stamp`` = sim time.
* ``/drill/motor_torque_cmd`` (std_msgs/Float64): motor-side torque [N m]; the table gets n T_m.
* ``/clock`` (rosgraph_msgs/Clock): published by the simulator whenever it owns time (lockstep).
* ``/diagnostics`` (diagnostic_msgs/DiagnosticArray): the simulator's command counters, 1 Hz of
  sim time.
* ``/drill/bit_estimate`` (sensor_msgs/JointState), published by the observer
  (``drill_observer``): one joint ``bit``, ``velocity`` = estimated bit speed [rad/s],
  ``effort`` = estimated torque on bit [N m], ``header.stamp`` = the time the estimate
  refers to (the surface sample's time minus the wave travel time).
"""

JOINT_STATES = "/drill/joint_states"
MOTOR_TORQUE_CMD = "/drill/motor_torque_cmd"
CLOCK = "/clock"
DIAGNOSTICS = "/diagnostics"
BIT_ESTIMATE = "/drill/bit_estimate"

JOINT_NAMES = ("rotary_table", "bit")
ESTIMATE_JOINTS = ("bit",)

#: (topic, message type as "pkg/msg/Name") of everything the rig publishes
RIG_TOPICS = (
    (JOINT_STATES, "sensor_msgs/msg/JointState"),
    (MOTOR_TORQUE_CMD, "std_msgs/msg/Float64"),
    (CLOCK, "rosgraph_msgs/msg/Clock"),
    (DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray"),
    (BIT_ESTIMATE, "sensor_msgs/msg/JointState"),
)



def local(name: str) -> str:
    """The name a node creates its endpoint with: relative (``drill/joint_states``), so that
    the node's namespace (``__ns:=/rig1``) moves it (``/rig1/drill/joint_states``); with no
    namespace it is the contract's name. ``/clock`` stays absolute, as ROS reads it; a
    namespaced rig remaps it (:mod:`drill_twin.ros.isolation`)."""
    return name if name == CLOCK else name.lstrip("/")


SIMULATOR_NODE = "drill_simulator"
CONTROLLER_NODE = "drill_controller"
OBSERVER_NODE = "drill_observer"
