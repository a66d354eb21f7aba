"""Property-based (hypothesis, stateful): random and extreme values for every parameter a live
simulator or controller node declares, sent through its parameter service by an rclpy client
(its own Context, spun on an executor), interleaved with lockstep steps.

The contract, after every change: it was accepted, or rejected with a non-empty one-line
reason; the node answers (get_parameters gives the new value if accepted, the old one if
not); and it keeps stepping exactly as an offline twin that got the accepted changes and no
others: the simulator's states equal an offline :class:`Plant`'s bit for bit, the
controller's commands an offline copy of its law's. A lockstep stall is allowed only after a
command timeout below the test's answer time was accepted (then the node says so).

The number of runs follows the hypothesis profile (test/conftest.py): a sixth of its
``max_examples`` (25 in the suite), each run up to :data:`STEPS` changes.
"""

import copy
import math

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule
from rcl_interfaces.srv import ListParameters
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from drill_twin.case import case_keys
from drill_twin.case.schema import LIVE_KEYS
from drill_twin.control import LAWS
from drill_twin.live import topics
from drill_twin.physics import MODELS, Plant
from drill_twin.ros import messages as m
from drill_twin.ros import qos
from drill_twin.run.schema import BY_NAME
from drill_twin.units import RAD_S_PER_RPM
from live_params import plausible, values
from rig_helpers import RosEnv, Stepper, make_simulator, overrides, plant_row

RATE_HZ = 10.0
MOTOR_NM = 1500.0
STEPS = 15
CASE_KEY_NAMES = {k.name for k in case_keys()}
RUNS = max(2, settings().max_examples // 6)
MACHINE_SETTINGS = settings(max_examples=RUNS, stateful_step_count=STEPS, deadline=None)
SAFE_TIMEOUT_S = 2.0          # a command timeout from here up never trips in this test
TALLY = {"accepted": 0, "rejected": 0, "stalls": 0, "runs": 0}   # shown with pytest -s


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, (list, tuple)) or hasattr(a, "tolist"):
        a, b = list(a), list(b)
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b and type(a) is type(b)


class LiveNode(RuleBasedStateMachine):
    """What both machines share: the env, the client, one change through the service."""

    def __init__(self):
        super().__init__()
        self.env = RosEnv()
        self.node = None

    def _connect(self, node):
        self.node = node
        client_node = self.env.add(Node("property_client", context=self.env.context))
        self.client = AsyncParameterClient(client_node, node.get_name())
        self.env.spin_until_or_fail(self.client.services_are_ready, "the parameter services")
        self.names = sorted(node.list_parameters(
            [], ListParameters.Request.DEPTH_RECURSIVE).names)
        self.descriptors = dict(zip(self.names, node.describe_parameters(self.names)))
        gains = getattr(getattr(node, "law", None), "gain_names", ())
        self.live = [n for n in self.names if n in LIVE_KEYS or n in gains or
                     (n in BY_NAME and BY_NAME[n].live)]
        return client_node

    def _value(self, name):
        future = self.client.get_parameters([name])
        self.env.spin_until_or_fail(future.done, f"get_parameters {name}")
        got = future.result().values        # empty: declared typed but unset (an empty array)
        return parameter_value_to_python(got[0]) if got else None

    def _change(self, data, likely: bool):
        """Draw one change, send it, check the answer; (name, value, accepted). ``likely``:
        a key a run may change, with a value of its type within its range."""
        name = data.draw(st.sampled_from(self.live if likely else self.names), label="name")
        before = self._value(name)
        draw = plausible if likely else values
        value = data.draw(draw(name, self.descriptors[name], before), label="value")
        future = self.client.set_parameters([Parameter(name, value=value)])
        self.env.spin_until_or_fail(future.done, f"set_parameters {name}")
        (result,) = future.result().results
        if not result.successful:
            assert result.reason.strip() and "\n" not in result.reason, repr(result.reason)
        TALLY["accepted" if result.successful else "rejected"] += 1
        after = self._value(name)                     # the node still answers
        assert _same(after, value if result.successful else before), (name, value, after)
        return name, value, result.successful

    def teardown(self):
        TALLY["runs"] += 1
        self.env.close()
        print(f"live parameter changes so far: {TALLY}")


class SimulatorUnderChanges(LiveNode):
    @initialize(model=st.sampled_from(MODELS))
    def start(self, model):
        sim = make_simulator(self.env, model=model, publish_rate_hz=RATE_HZ)
        self._connect(sim)
        self.stepper = Stepper(self.env, sim)
        self.case, self.twin = sim.case, Plant(sim.case, model, sim.dt_s)
        self.may_stall = self.stalled = False
        np.testing.assert_array_equal(self.stepper.start(), plant_row(self.twin))

    @rule(data=st.data(), likely=st.booleans())
    def change_then_step(self, data, likely):
        sim = self.node
        case_before = sim.case
        name, value, accepted = self._change(data, likely)
        if accepted and name in CASE_KEY_NAMES:
            self.case = self.case.with_changes(**{name: value})   # what the twin must get
            assert sim.case == self.case
            self.twin.set_case(self.case)
        else:
            assert sim.case is case_before
        if accepted and name == "command_timeout_s" and value < SAFE_TIMEOUT_S:
            self.may_stall = True
        self._step()

    def _step(self):
        sim, states = self.node, self.stepper.states
        if self.stalled:
            return
        n = len(states)
        self.stepper.publish(MOTOR_NM)
        self.env.spin_until_or_fail(lambda: len(states) > n or sim.stalled, "the next state")
        if len(states) == n:
            assert self.may_stall and "lockstep stalled" in sim.failure, sim.failure
            self.stalled = True
            TALLY["stalls"] += 1
            return
        limit = self.case.max_motor_torque_nm
        self.twin.step(self.case.gear_ratio * max(-limit, min(limit, MOTOR_NM)),
                       sim.steps_per_tick)
        np.testing.assert_array_equal(states[-1], plant_row(self.twin))

    @invariant()
    def the_node_did_not_fail_unannounced(self):
        if self.node is not None and not self.stalled:
            assert self.node.failure is None


class ControllerUnderChanges(LiveNode):
    @initialize(law=st.sampled_from(sorted(LAWS)))
    def start(self, law):
        from drill_twin.ros.nodes.controller_node import ControllerNode

        ctl = self.env.add(ControllerNode(context=self.env.context, parameter_overrides=overrides(
            {"case": "case2", "controller": law, "speed_setpoint_rpm": 50.0})))
        client_node = self._connect(ctl)
        self.commands = []
        client_node.create_subscription(Float64, topics.MOTOR_TORQUE_CMD,
                                        lambda msg: self.commands.append(msg.data),
                                        qos.command_qos())
        self.state_pub = client_node.create_publisher(JointState, topics.JOINT_STATES,
                                                      qos.state_qos())
        self.env.wait_matched((self.state_pub, 1))
        self.twin = copy.deepcopy(ctl.law)       # the law as it was, changed only as told
        self.case = ctl.case
        self.k = 0

    @rule(data=st.data(), likely=st.booleans())
    def change_then_answer(self, data, likely):
        ctl = self.node
        name, value, accepted = self._change(data, likely)
        if accepted and name in CASE_KEY_NAMES:
            self.case = self.case.with_changes(**{name: value})
            assert ctl.case == self.case
            self.twin.case = self.case
        elif accepted and name in self.twin.gain_names:
            self.twin.set_gains(**{name: value})
        elif accepted and name == "speed_setpoint_rpm":
            self.twin.setpoint_rad_s = float(value) * RAD_S_PER_RPM
        self._answer()

    def _answer(self):
        """One state in (table speed and torque varying with k), one command out."""
        self.k += 1
        w_rt, surface = 4.0 + math.sin(self.k), 9000.0 + 500.0 * math.cos(self.k)
        msg = m.fill_joint_state(m.new_joint_state(), self.k * 10 ** 7, 0.0, 0.0, w_rt, 1.0,
                                 surface, 0.0)
        n = len(self.commands)
        self.state_pub.publish(msg)
        self.env.spin_until_or_fail(lambda: len(self.commands) > n, "the command")
        dt_s = self.node.control_period_s if self.k == 1 else 0.01
        assert _same(self.commands[-1], self.twin.update(w_rt, surface, dt_s))


TestSimulatorUnderChanges = SimulatorUnderChanges.TestCase
TestSimulatorUnderChanges.settings = MACHINE_SETTINGS
TestControllerUnderChanges = ControllerUnderChanges.TestCase
TestControllerUnderChanges.settings = MACHINE_SETTINGS


def test_the_plausible_values_are_mostly_accepted():
    """Guard for the strategies: most values ``plausible`` draws for a live key are accepted
    by a fresh simulator (so the accepted branch above is well used); junk is not."""
    from hypothesis import given

    env = RosEnv()
    outcomes = []
    try:
        sim = make_simulator(env)
        desc = sim.describe_parameter("weight_on_bit_n")

        @given(plausible("weight_on_bit_n", desc, sim.case.weight_on_bit_n))
        @settings(max_examples=20)
        def send(value):
            (result,) = sim.set_parameters([Parameter("weight_on_bit_n", value=value)])
            outcomes.append(result.successful)

        send()
        assert sum(outcomes) >= len(outcomes) / 2, outcomes
        assert not sim.set_parameters([Parameter("weight_on_bit_n", value=math.nan)])[0].successful
    finally:
        env.close()
