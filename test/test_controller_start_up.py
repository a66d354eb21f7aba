"""The controller's start-up: it subscribes to its feedback only once the feedback's writer is
in its graph (the new reader then matches the writer on its own side first), and until its
first feedback has been handled it takes what its readers hold itself, so that a first
message its executor leaves undelivered costs one 50 ms poll, not a stalled lockstep run
(the rig in separate processes stalled at step 0 about once in 500 starts).

The undelivered message is made certain here: the node hides its feedback subscription from
the executor (both rclpy executors collect a node's subscriptions from ``node.subscriptions``).
"""

import pytest
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from drill_twin.case import load_case
from drill_twin.control import make_controller
from drill_twin.live import topics
from drill_twin.ros import qos
from drill_twin.ros.nodes.controller_node import ControllerNode
from drill_twin.ros.take_pending import take_pending
from drill_twin.run.schema import EXECUTORS
from rig_helpers import Feeder, RosEnv, hand_made_state, overrides

PARAMS = {"case": "case2", "controller": "pi", "speed_setpoint_rpm": 50.0,
          "control_period_s": 0.01}


class _Unheard(ControllerNode):
    """A controller whose executor never learns of its feedback subscription."""

    @property
    def subscriptions(self):
        return [s for s in super().subscriptions if s is not self.state_sub]


@pytest.mark.parametrize("executor", EXECUTORS)
def test_a_first_state_the_executor_leaves_is_answered_by_the_start_up_poll(executor):
    env = RosEnv(executor)
    try:
        ctl = env.add(_Unheard(context=env.context, parameter_overrides=overrides(PARAMS)))
        feeder = Feeder(env, ctl)
        env.spin_until_or_fail(lambda: ctl.state_sub is not None, "the controller to join")
        law = make_controller("pi", load_case("case2"), setpoint_rpm=50.0)
        assert feeder.answer(hand_made_state(0, 3.0, 9000.0)) == law.update(3.0, 9000.0, 0.01)
        assert ctl.start_up_takes == 1 and ctl.updates == 1
        # the net is for the start only: once fed, the poll stops
        env.spin_until_or_fail(lambda: ctl._join_poll.is_canceled(), "the poll to stop")
    finally:
        env.close()


def test_the_controller_joins_once_the_feedback_writer_is_in_its_graph(env):
    ctl = env.add(ControllerNode(context=env.context, parameter_overrides=overrides(PARAMS)))
    reader = env.add(Node("command_reader", context=env.context))
    reader.create_subscription(Float64, topics.MOTOR_TORQUE_CMD, lambda _m: None,
                               qos.command_qos())
    env.wait_matched((ctl.command_pub, 1))
    ctl._join_states()                   # its command readers are there, no state writer
    assert ctl.state_sub is None
    writer = env.add(Node("state_writer", context=env.context))
    writer.create_publisher(JointState, topics.JOINT_STATES, qos.state_qos())
    env.spin_until_or_fail(lambda: ctl.state_sub is not None, "the controller to join")
    assert ctl.state_sub.get_publisher_count() == 1     # matched on the reader's side at once


def test_take_pending_hands_over_every_message_in_order(env):
    node = Node("unspun", context=env.context)       # in no executor
    try:
        got = []
        sub = node.create_subscription(Float64, "/take_pending_test", lambda m: got.append(m.data),
                                       qos.command_qos())
        pub = env.add(Node("take_pending_writer", context=env.context)).create_publisher(
            Float64, "/take_pending_test", qos.command_qos())
        env.wait_matched((pub, 1))
        for value in (1.0, 2.0, 3.0):
            pub.publish(Float64(data=value))
        total = 0

        def took_all():
            nonlocal total
            total += take_pending(sub)[0]
            return total == 3

        env.spin_until_or_fail(took_all, "three messages taken")
        assert got == [1.0, 2.0, 3.0] and take_pending(sub) == (0, 0)
    finally:
        node.destroy_node()
