"""An outside controller for the drill_twin rig: a table-speed PI in plain rclpy (no
drill_twin import), as docs/scorecard.md describes one. It answers each state on
/drill/joint_states with one motor torque on /drill/motor_torque_cmd, from the set-point on
/drill/speed_setpoint.

    drill-twin evaluate --controller-cmd "outside=python3 examples/outside_pi.py" --out eval/

Gains on the motor side (the table gets gear_ratio times the torque): 400 N m s/rad and
400 N m/rad, limited to 2500 N m; the integral over the scenarios' 0.01 s control period.

It reads no clock: each answer goes out as its state comes in, and the integral steps by the
fixed period. So it turns off the sim time the evaluation starts it with
(``use_sim_time:=true``), and rclpy's time source stops reading ``/clock``: one message and
one callback fewer each period (the simulator then skips ``/clock``, which no one reads). A
controller with timers or stamps of its own keeps sim time on.

It is spun by rclpy's EventsExecutor, in slices of 0.1 s: the SingleThreadedExecutor behind
``rclpy.spin`` builds the wait set of every entity of the node in Python at each wait, which
costs more than the rest of a period here. The slices are because the EventsExecutor's
unbounded ``spin()`` (rclpy 7.1.6) dispatched nothing in this process. docs/scorecard.md
has the measured costs.
"""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

KP_NM_S_RAD, KI_NM_RAD, LIMIT_NM, PERIOD_S = 400.0, 400.0, 2500.0, 0.01


class OutsidePI(Node):
    def __init__(self):
        super().__init__("outside_pi")
        self.set_parameters([Parameter("use_sim_time", value=False)])     # no clock read
        reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.setpoint_rad_s, self.integral_rad = 0.0, 0.0
        self.command = self.create_publisher(Float64, "/drill/motor_torque_cmd", reliable)
        self.create_subscription(Float64, "/drill/speed_setpoint", self.on_setpoint, latched)
        self.create_subscription(JointState, "/drill/joint_states", self.on_state, reliable)

    def on_setpoint(self, msg):
        self.setpoint_rad_s = msg.data

    def on_state(self, msg):
        error = self.setpoint_rad_s - msg.velocity[list(msg.name).index("rotary_table")]
        self.integral_rad += error * PERIOD_S
        torque = KP_NM_S_RAD * error + KI_NM_RAD * self.integral_rad
        self.command.publish(Float64(data=max(-LIMIT_NM, min(LIMIT_NM, torque))))


def main() -> int:
    rclpy.init(args=sys.argv)
    node = OutsidePI()
    executor = EventsExecutor()
    executor.add_node(node)      # a state that came in before is dispatched all the same
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
