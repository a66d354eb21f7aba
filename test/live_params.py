"""Hypothesis strategies for live parameter changes (test_live_parameter_properties.py): for
every parameter a node declares, random and extreme values of every type a client can send,
and values the parameter's own rule may accept (so both branches of the contract run)."""

from __future__ import annotations

import math

from hypothesis import strategies as st
from rcl_interfaces.msg import ParameterType

from drill_twin.case.schema import keys_by_name
from drill_twin.run.schema import BY_NAME

INT64 = (-2 ** 63, 2 ** 63 - 1)
EXTREMES = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1.7976931348623157e308, 0.0, -0.0,
            -1.0, 5e-324, 1e-300, 1e12, 1e300, INT64[1], INT64[0], 0, -1, 10 ** 18, "",
            "x" * 300, "nan", "1e300", "line\nbreak", True, False, [math.nan],
            [1e308, -1e308], [0.0] * 3, ["", "a"], [INT64[1]]]

_floats = st.floats(allow_nan=True, allow_infinity=True)
JUNK = st.one_of(st.sampled_from(EXTREMES), _floats, st.integers(*INT64),
                 st.text(max_size=30), st.booleans(), st.lists(_floats, min_size=1, max_size=4),
                 st.lists(st.text(max_size=8), min_size=1, max_size=3),
                 st.lists(st.integers(*INT64), min_size=1, max_size=3))


def _bounds(name: str):
    rule = keys_by_name().get(name) or BY_NAME.get(name)
    if rule is None:
        return None, None
    return rule.minimum, rule.maximum


def _near(current, lo, hi):
    """Doubles the parameter's rule may take: in its range, at its ends, near the value."""
    options = []
    if lo is not None and hi is not None:
        options += [st.floats(lo, hi), st.sampled_from([float(lo), float(hi)])]
    if isinstance(current, float) and math.isfinite(current):
        options.append(st.floats(0.5, 2.0).map(lambda f: current * f))
    return st.one_of(options) if options else st.floats(-1e6, 1e6)


def plausible(name: str, descriptor, current):
    """Values of the declared type, mostly within the rule's range."""
    lo, hi = _bounds(name)
    t = descriptor.type
    if t == ParameterType.PARAMETER_DOUBLE:
        return _near(current, lo, hi)
    if t == ParameterType.PARAMETER_INTEGER:
        return st.integers(int(lo if lo is not None else -5), int(hi if hi is not None else 5))
    if t == ParameterType.PARAMETER_BOOL:
        return st.booleans()
    if t == ParameterType.PARAMETER_STRING:
        row = BY_NAME.get(name)
        choices = list(row.choices) if row is not None and row.choices else []
        return st.sampled_from(choices) if choices else st.text(
            st.characters(min_codepoint=32, max_codepoint=126), min_size=1, max_size=20)
    if t == ParameterType.PARAMETER_DOUBLE_ARRAY:
        item = st.floats(lo, hi) if lo is not None and hi is not None else st.floats(-1e3, 1e3)
        return st.lists(item, min_size=1, max_size=4)
    if t == ParameterType.PARAMETER_STRING_ARRAY:
        return st.lists(st.text(st.characters(min_codepoint=48, max_codepoint=122),
                                min_size=1, max_size=8), min_size=1, max_size=4)
    return JUNK


def values(name: str, descriptor, current):
    """Junk one time in three, else a value of the declared type near the rule's range."""
    typed = plausible(name, descriptor, current)
    return st.one_of(JUNK, typed, typed)
