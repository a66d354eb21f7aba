"""Live parameters of the real SimulatorNode, set through its ROS parameter service.

Bad changes are rejected with a reason and leave the run exactly as it was (the states are
compared bit for bit with an offline Plant that never saw them); a valid live WOB change
takes effect at the step it was made (the offline Plant gets ``set_case`` there too).
"""

import math

import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from drill_twin.case import CaseError, load_case
from drill_twin.physics import DtError, Plant
from drill_twin.ros.nodes.simulator_node import SimulatorNode
from rig_helpers import Stepper, make_simulator, overrides, reference_rows
from rig_helpers import simulator_params

CASE = load_case("case2")
RATE_HZ = 10.0                  # 100 physics steps per state: 4 s of sim time in 40 steps
# open loop at 1.3 x the static bit torque: the bit breaks free at ~3.3 s and then slides
MOTOR_NM = 1.3 * CASE.static_friction_torque_nm / CASE.gear_ratio

RANGE = "out of range Min:"
BAD_CHANGES = [   # (parameter, value, words the reason must contain)
    ("weight_on_bit_n", -5000.0, f"weight_on_bit_n {RANGE}"),
    ("weight_on_bit_n", math.nan, f"weight_on_bit_n {RANGE}"),
    ("weight_on_bit_n", math.inf, f"weight_on_bit_n {RANGE}"),
    ("weight_on_bit_n", 60000, "Wrong parameter type"),
    ("motor_inertia_kg_m2", -1.0, f"motor_inertia_kg_m2 {RANGE}"),
    ("rotary_table_inertia_kg_m2", 0.0, f"rotary_table_inertia_kg_m2 {RANGE}"),
    # issue 13: an OverflowError inside the callback, and a delay line that cannot be allocated
    ("gear_ratio", 1e300, f"gear_ratio {RANGE}"),
    ("pipe_length_m", 1e12, f"pipe_length_m {RANGE}"),
    ("pipe_inner_diameter_m", CASE.pipe_outer_diameter_m,
     "'pipe_inner_diameter_m' (0.127 m) must be smaller than 'pipe_outer_diameter_m'"),
    # a pipe shorter than the fixed dt_s = 1 ms of wave travel
    ("pipe_length_m", 2.0, "dt_s=0.001 s is too large for case2_2000m with the distributed model"),
    ("model", "quantum", "read-only parameter: model"),
    ("model", "lumped", "read-only parameter: model"),
    ("dt_s", 0.5, "read-only parameter: dt_s"),
    ("dt_s", 5e-4, "read-only parameter: dt_s"),
    ("clock_mode", "realtime", "read-only parameter: clock_mode"),
    ("command_timeout_policy", "explode", "command_timeout_policy must be one of hold, zero"),
]


def _set(env, client, name, value):
    future = client.set_parameters([Parameter(name, value=value)])
    env.spin_until_or_fail(future.done, f"the set_parameters answer for {name}")
    (result,) = future.result().results
    return result


def test_bad_changes_are_rejected_with_a_reason_and_a_good_one_takes_effect(env):
    sim = make_simulator(env, publish_rate_hz=RATE_HZ)
    stepper = Stepper(env, sim)
    client = AsyncParameterClient(env.add(Node("rig_test_params", context=env.context)),
                                  sim.get_name())
    env.spin_until_or_fail(client.services_are_ready, "the simulator's parameter services")
    stepper.start()
    for _ in range(5):
        stepper.step(MOTOR_NM)
    case_before, plant_params = sim.case, sim.plant.params.copy()
    values_before = {name: sim.get_parameter(name).value for name, _, _ in BAD_CHANGES}
    for name, value, words in BAD_CHANGES:
        result = _set(env, client, name, value)
        assert not result.successful, (name, value)
        assert words in result.reason, (name, value, result.reason)
        assert sim.case is case_before
        assert sim.get_parameter(name).value == values_before[name]
    assert sim.timeout_policy == "hold"
    np.testing.assert_array_equal(sim.plant.params, plant_params)
    while sim.tick < 40:
        stepper.step(MOTOR_NM)
    # a valid live change: 20 % less weight on the (now sliding) bit
    new_wob_n = 0.8 * CASE.weight_on_bit_n
    result = _set(env, client, "weight_on_bit_n", new_wob_n)
    assert result.successful and result.reason == ""
    assert sim.case.weight_on_bit_n == new_wob_n and sim.case is not case_before
    for _ in range(10):
        stepper.step(MOTOR_NM)
    torques = [CASE.gear_ratio * MOTOR_NM] * 50
    new_case = CASE.with_changes(weight_on_bit_n=new_wob_n)
    expected = reference_rows(Plant(CASE, "distributed", 1e-3), torques, sim.steps_per_tick,
                              changes={40: new_case})
    unchanged = reference_rows(Plant(CASE, "distributed", 1e-3), torques, sim.steps_per_tick)
    states = np.array(stepper.states)
    np.testing.assert_array_equal(states, expected)
    assert states[40, 4] > 1.0                        # the bit was sliding at the change
    assert not np.array_equal(states[41:], unchanged[41:])   # the change showed at once


def test_live_timeout_parameters_are_applied(env):
    sim = make_simulator(env)
    assert [r.successful for r in sim.set_parameters(
        [Parameter("command_timeout_s", value=0.5),
         Parameter("command_timeout_policy", value="zero")])] == [True, True]
    assert (sim.command_timeout_s, sim.timeout_policy) == (0.5, "zero")
    (bad,) = sim.set_parameters([Parameter("command_timeout_s", value=0.0)])
    assert not bad.successful and "command_timeout_s must be in [0.001, 3600] s" in bad.reason
    assert sim.command_timeout_s == 0.5


@pytest.mark.parametrize("changes, error, words", [
    ({"model": "quantum"}, ValueError, "model must be one of distributed, lumped"),
    ({"clock_mode": "sometimes"}, ValueError, "clock_mode must be one of lockstep"),
    ({"command_timeout_policy": "explode"}, ValueError, "command_timeout_policy must be one"),
    ({"dt_s": 0.5, "publish_rate_hz": 2.0}, DtError, "dt_s=0.5 s is too large for case2"),
    ({"dt_s": 3e-3}, ValueError, "must be a whole number of dt_s = 0.003 s steps"),
    ({"weight_on_bit_n": -1.0}, CaseError, "weight_on_bit_n"),
    ({"motor_inertia_kg_m2": 0.0}, CaseError, "motor_inertia_kg_m2 out of range Min: 1e-07"),
    ({"pipe_length_m": 1e12}, CaseError, "pipe_length_m out of range"),
])
def test_bad_start_up_parameters_are_refused_with_a_reason(env, changes, error, words):
    with pytest.raises(error) as info:
        SimulatorNode(context=env.context,
                      parameter_overrides=overrides(simulator_params(**changes)))
    assert words in str(info.value)


@pytest.mark.parametrize("node", ["simulator", "controller"])
def test_a_live_case_change_builds_the_new_case_once(env, monkeypatch, node):
    from drill_twin.case import Case
    from drill_twin.ros.nodes.controller_node import ControllerNode

    built = []
    real = Case.with_changes

    def counting(self, **changes):
        built.append(changes)
        return real(self, **changes)

    monkeypatch.setattr(Case, "with_changes", counting)
    if node == "simulator":
        n, other = make_simulator(env), ("command_timeout_s", 1.5)
    else:
        n = env.add(ControllerNode(context=env.context,
                                   parameter_overrides=overrides({"case": "case2"})))
        other = ("speed_setpoint_rpm", 40.0)
    (result,) = n.set_parameters([Parameter("weight_on_bit_n", value=70000.0)])
    assert result.successful and built == [{"weight_on_bit_n": 70000.0}]   # validated once
    assert n.case.weight_on_bit_n == 70000.0
    case, built[:] = n.case, []
    (result,) = n.set_parameters([Parameter(other[0], value=other[1])])
    assert result.successful and built == [] and n.case is case        # no case key: no case
