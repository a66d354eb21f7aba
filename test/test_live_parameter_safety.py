"""Issue 13: no exception raised inside a node's parameter callbacks kills the node.

Through the parameter service (an rclpy client in its own Context), each finding: a change
the memory budget refuses (it used to pass validation and fail while applying), an
exception of any type inside the check (gear_ratio = 1e300 raised OverflowError there) and
one while applying. The change is rejected with its reason, or set back; the node still
answers and keeps stepping exactly as an offline Plant that never saw the change.
"""

import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient

from drill_twin.case import Case, load_case
from drill_twin.physics import Plant
from drill_twin.physics.budget import ENV_VAR
from drill_twin.ros.nodes.controller_node import ControllerNode
from drill_twin.ros.nodes.observer_node import ObserverNode
from rig_helpers import Stepper, make_simulator, overrides, reference_rows

CASE = load_case("case2")
RATE_HZ = 10.0
MOTOR_NM = 1.3 * CASE.static_friction_torque_nm / CASE.gear_ratio


def _client(env, node):
    client = AsyncParameterClient(env.add(Node("safety_test_client", context=env.context)),
                                  node.get_name())
    env.spin_until_or_fail(client.services_are_ready, f"{node.get_name()}'s parameter services")
    return client


def _set(env, client, name, value):
    future = client.set_parameters([Parameter(name, value=value)])
    env.spin_until_or_fail(future.done, f"the set_parameters answer for {name}")
    (result,) = future.result().results
    return result


def _get(env, client, name):
    future = client.get_parameters([name])
    env.spin_until_or_fail(future.done, f"the get_parameters answer for {name}")
    return parameter_value_to_python(future.result().values[0])


def _run_with(env, monkeypatch, change, patch=None):
    """A lockstep simulator stepped 5 times, ``change`` sent through the parameter service
    (with ``patch`` applied), 10 more steps; returns (result, the node, its states)."""
    sim = make_simulator(env, publish_rate_hz=RATE_HZ)
    stepper = Stepper(env, sim)
    client = _client(env, sim)
    stepper.start()
    for _ in range(5):
        stepper.step(MOTOR_NM)
    if patch is not None:
        patch(monkeypatch)
    result = _set(env, client, *change)
    assert _get(env, client, change[0]) == CASE.to_dict()[change[0]], "the value was kept"
    for _ in range(10):
        stepper.step(MOTOR_NM)
    return result, sim, np.array(stepper.states)


def _unchanged_rows():
    return reference_rows(Plant(CASE, "distributed", 1e-3),
                          [CASE.gear_ratio * MOTOR_NM] * 15, round(1 / (RATE_HZ * 1e-3)))


def test_a_change_beyond_the_memory_budget_is_rejected_before_it_is_applied(env, monkeypatch):
    """The 20 km pipe needs 98 KiB of delay line; with a 64 KiB budget the plant's own check
    refuses it (on main it passed validation and raised while applying: a dead node)."""
    monkeypatch.setenv(ENV_VAR, "64KiB")
    result, sim, states = _run_with(env, monkeypatch, ("pipe_length_m", 20000.0))
    assert not result.successful
    assert "needs 108 KiB" in result.reason and "memory budget is 64 KiB" in result.reason
    assert "\n" not in result.reason
    assert sim.case == CASE
    np.testing.assert_array_equal(states, _unchanged_rows())


def test_an_overflow_inside_the_check_is_a_rejection(env, monkeypatch):
    """The reported finding: OverflowError raised inside the validation callback."""
    def overflow(self, **changes):
        raise OverflowError("(34, 'Numerical result out of range')")

    result, sim, states = _run_with(
        env, monkeypatch, ("gear_ratio", 50.0),
        lambda mp: mp.setattr(Case, "with_changes", overflow))
    assert not result.successful
    assert result.reason.startswith("gear_ratio could not be checked (OverflowError:")
    np.testing.assert_array_equal(states, _unchanged_rows())


def test_a_failure_while_applying_sets_the_parameter_back(env, monkeypatch):
    """A delay line that fails to allocate after the check passed: set back, run unchanged."""
    def no_memory(self, case):
        raise MemoryError("cannot allocate the delay line")

    result, sim, states = _run_with(
        env, monkeypatch, ("pipe_length_m", 3000.0),
        lambda mp: mp.setattr(Plant, "set_case", no_memory))
    assert result.successful          # stored by rclpy, then set back by the safety net
    assert sim.get_parameter("pipe_length_m").value == CASE.pipe_length_m
    assert sim.live_parameters.reverted == 1 and sim.case == CASE
    np.testing.assert_array_equal(states, _unchanged_rows())


@pytest.mark.parametrize("node_class, target, name, value", [
    (ControllerNode, "drill_twin.ros.nodes.controller_node.make_controller", "kp_nm_s_rad", 1e300),
    (ObserverNode, "drill_twin.ros.nodes.observer_node.line_for_case", "weight_on_bit_n", 9e4),
], ids=["controller", "observer"])
def test_the_other_nodes_reject_any_exception_too(env, monkeypatch, node_class, target, name,
                                                 value):
    node = env.add(node_class(context=env.context,
                              parameter_overrides=overrides({"case": "case2"})))
    client = _client(env, node)
    before = node.get_parameter(name).value

    def boom(*_a, **_k):
        raise ArithmeticError("overflow in a derived constant")

    monkeypatch.setattr(target, boom)
    result = _set(env, client, name, value)
    assert not result.successful
    assert "(ArithmeticError: overflow in a derived constant)" in result.reason
    monkeypatch.undo()
    assert _get(env, client, name) == before            # alive, and unchanged
    ok = _set(env, client, name, before * 1.01)
    assert ok.successful and node.get_parameter(name).value == before * 1.01


def test_a_time_step_limit_just_below_dt_is_shown_below_it():
    """Found by the live property test: a WOB that put case 2's limit at 0.99998 ms, and
    the rejection said "dt_s=0.001 s is too large ...: it must be at most 0.001 s". (The
    limit is now the bit's implicit root condition: WOB 141888.16 N with the steepest Stribeck
    decay puts it there.)"""
    from drill_twin.physics import DtError, check_dt, max_dt_s

    case = CASE.with_changes(friction_decay_s_rad=100.0, weight_on_bit_n=141888.16)
    limit = max_dt_s(case, "distributed")
    assert 0.999e-3 < limit < 1e-3
    with pytest.raises(DtError) as info:
        check_dt(case, "distributed", 1e-3)
    shown = str(info.value).split("at most ")[1].split(" s")[0]
    assert float(shown) < 1e-3 and float(shown) == pytest.approx(limit, rel=1e-6), shown
