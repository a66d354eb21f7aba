"""The safety net of live parameter changes (drill_twin.ros.param_guard), without DDS: a fake
node that calls the callbacks as rclpy does (on set; store; after set)."""

import math

import pytest
from rclpy.parameter import Parameter

from drill_twin.ros.param_guard import LiveParameters, one_line, reason_of


class FakeNode:
    """rclpy's order: every on-set callback (the first refusal wins), store, post-set."""

    def __init__(self, **values):
        self.values = dict(values)
        self.on_set, self.post_set, self.logged = [], [], []
        self.events = 0

    def add_on_set_parameters_callback(self, cb):
        self.on_set.insert(0, cb)

    def add_post_set_parameters_callback(self, cb):
        self.post_set.insert(0, cb)

    def get_parameter(self, name):
        return Parameter(name, value=self.values[name])

    def get_logger(self):
        node = self

        class Logger:
            def warning(self, text):
                node.logged.append(("warning", text))

            def error(self, text):
                node.logged.append(("error", text))
        return Logger()

    def set_parameters(self, params):
        results = []
        for p in params:
            for cb in self.on_set:
                result = cb([p])
                if not result.successful:
                    break
            results.append(result)
            if result.successful:
                self.values[p.name] = p.value
                self.events += 1
                for cb in self.post_set:
                    cb([p])
        return results


def _guard(node, check=None, apply=None):
    applied = []
    guard = LiveParameters(node, check or (lambda params: {p.name: p.value for p in params}),
                           apply or (lambda staged, params: applied.append(staged)))
    return guard, applied


@pytest.mark.parametrize("error", [
    OverflowError("(34, 'Numerical result out of range')"),     # issue 13: gear_ratio = 1e300
    MemoryError(), RecursionError("maximum recursion depth exceeded"), ZeroDivisionError(),
    TypeError("unsupported operand"), KeyError("pipe_length_m"), AssertionError(),
    RuntimeError("line one\nline two"), Exception(""),
])
def test_any_exception_while_checking_is_a_rejection_with_a_one_line_reason(error):
    node = FakeNode(gear_ratio=7.2)

    def check(_params):
        raise error

    guard, applied = _guard(node, check)
    (result,) = node.set_parameters([Parameter("gear_ratio", value=1e300)])
    assert not result.successful
    assert result.reason and "\n" not in result.reason
    assert type(error).__name__ in result.reason and "gear_ratio" in result.reason
    assert "nothing was changed" in result.reason
    assert node.values == {"gear_ratio": 7.2} and applied == [] and guard.rejected == 1
    assert node.logged == [("warning", f"parameter change rejected: {result.reason}")]


def test_a_value_error_is_rejected_with_its_own_message():
    node = FakeNode(weight_on_bit_n=1.0)

    def check(_params):
        raise ValueError("case2_2000m: 'weight_on_bit_n' must be in [0, 5e6] N,\n got -1.0")

    _guard(node, check)
    (result,) = node.set_parameters([Parameter("weight_on_bit_n", value=-1.0)])
    assert not result.successful
    assert result.reason == "case2_2000m: 'weight_on_bit_n' must be in [0, 5e6] N, got -1.0"


def test_the_run_rows_are_checked_before_the_node_check():
    node = FakeNode(command_timeout_s=2.0)
    calls = []
    _guard(node, lambda params: calls.append(params))
    (result,) = node.set_parameters([Parameter("command_timeout_s", value=math.nan)])
    assert not result.successful and "command_timeout_s must be in [0.001, 3600] s" \
        in result.reason
    assert calls == [] and node.values["command_timeout_s"] == 2.0


def test_what_check_returns_is_what_apply_gets():
    node = FakeNode(weight_on_bit_n=1.0)
    guard, applied = _guard(node, lambda params: ("staged", params[0].value))
    (result,) = node.set_parameters([Parameter("weight_on_bit_n", value=2.0)])
    assert result.successful and applied == [("staged", 2.0)]
    assert node.values["weight_on_bit_n"] == 2.0 and guard.rejected == guard.reverted == 0


def test_an_exception_while_applying_sets_the_parameters_back():
    node = FakeNode(pipe_length_m=2000.0)

    def apply(_staged, _params):
        raise MemoryError("the delay line")

    guard, _ = _guard(node, apply=apply)
    (result,) = node.set_parameters([Parameter("pipe_length_m", value=20000.0)])
    assert result.successful                  # rclpy had stored it: the guard set it back
    assert node.values["pipe_length_m"] == 2000.0 and node.events == 2
    assert guard.reverted == 1
    level, text = node.logged[-1]
    assert level == "error" and "reverted" in text and "MemoryError: the delay line" in text
    # the next change is checked and applied as usual
    node_ok = []
    guard._apply = lambda staged, params: node_ok.append(staged)
    (result,) = node.set_parameters([Parameter("pipe_length_m", value=3000.0)])
    assert result.successful and node_ok == [{"pipe_length_m": 3000.0}]


def test_a_failed_check_leaves_nothing_staged_for_a_later_apply():
    node = FakeNode(a=1.0)
    outcomes = iter([ValueError("no"), "second"])

    def check(_params):
        out = next(outcomes)
        if isinstance(out, Exception):
            raise out
        return out

    _, applied = _guard(node, check)
    assert not node.set_parameters([Parameter("a", value=2.0)])[0].successful
    assert node.set_parameters([Parameter("a", value=3.0)])[0].successful
    assert applied == ["second"]


def test_reasons_are_one_line_and_never_empty():
    assert one_line("") == "rejected"
    assert one_line(" a \n\t b ") == "a b"
    assert len(one_line("x" * 10_000)) == 500
    assert reason_of(ValueError("")) == "ValueError"
    assert reason_of(OverflowError("big"), ["gear_ratio"]).startswith(
        "gear_ratio could not be checked (OverflowError: big)")
