"""Every case key has a physical lower and upper bound (issue 13, 'bounds for every parameter').

An absurd value (``gear_ratio: 1e300``, ``pipe_length_m: 1e12``) is an ordinary one-line
CaseError naming the key and its range, never an OverflowError or a MemoryError; a case at any
corner of the allowed box has finite derived constants and a usable time-step limit.
"""

import itertools
import math
import random
import re

import pytest

from drill_twin.case import Case, CaseError, case_keys, case_path, load_case
from drill_twin.case.loader import range_text
from drill_twin.case.schema import DIAMETER_PAIRS, MIN_WALL_M
from drill_twin.physics import max_dt_s
from drill_twin.physics.models import model_named

BASE = case_path("case2").read_text()
NUMBER_KEYS = [k for k in case_keys() if k.kind is float and not k.array]
ARRAY_KEYS = [k for k in case_keys() if k.kind is float and k.array]   # bounds per element


def _set(key, value_text, text=BASE):
    new, n = re.subn(rf"^(\s+{key}:)[^\n]*$", rf"\g<1> {value_text}", text, flags=re.M)
    assert n == 1, key
    return new


def _one_line_error(call) -> str:
    with pytest.raises(CaseError) as info:
        call()
    message = str(info.value)
    assert "\n" not in message
    return message


def test_every_number_has_both_bounds_and_a_reason():
    for key in NUMBER_KEYS + ARRAY_KEYS:
        assert key.minimum is not None and key.maximum is not None, key.name
        assert math.isfinite(key.minimum) and math.isfinite(key.maximum), key.name
        assert key.minimum < key.maximum, key.name
        assert key.why, f"{key.name}: say where the bounds come from"


def test_the_shipped_cases_lie_inside_the_bounds():
    for name in ("case1", "case2", "case3", "case4"):
        case = load_case(name)
        for key in NUMBER_KEYS:
            assert key.minimum <= getattr(case, key.name) <= key.maximum, (name, key.name)
        for key in ARRAY_KEYS:
            assert all(key.minimum <= v <= key.maximum for v in getattr(case, key.name)), \
                (name, key.name)


@pytest.mark.parametrize("key", ARRAY_KEYS, ids=lambda k: k.name)
@pytest.mark.parametrize("side", ["above", "below"])
def test_an_array_element_outside_the_bounds_names_key_index_and_range(key, side):
    bad = key.maximum * 10.0 + 1.0 if side == "above" else key.minimum - 1.0
    msg = _one_line_error(lambda: load_case("case4").with_changes(**{key.name: [
        *getattr(load_case("case4"), key.name)[:1], bad]}))
    assert f"'{key.name}'[1] must be in {range_text(key)}" in msg and key.why in msg


@pytest.mark.parametrize("key, value", [("gear_ratio", "1.0e+300"), ("pipe_length_m", "1.0e+12"),
                                        ("pipe_length_m", "1.0e+8")])
def test_the_reported_absurd_values_are_one_line_errors(tmp_path, key, value):
    """Issue 13: gear_ratio = 1e300 overflowed, pipe_length_m = 1e12 failed to allocate."""
    path = tmp_path / "bad.yaml"
    path.write_text(_set(key, value))
    for call in (lambda: load_case(path),
                 lambda: load_case("case2").with_changes(**{key: float(value)})):
        msg = _one_line_error(call)
        assert f"'{key}' must be in {range_text(next(k for k in case_keys() if k.name == key))}" \
            in msg, msg


@pytest.mark.parametrize("key", NUMBER_KEYS, ids=lambda k: k.name)
def test_above_the_upper_bound_names_key_range_and_reason(key):
    above = key.maximum * 10.0 + 1.0
    msg = _one_line_error(lambda: load_case("case2").with_changes(**{key.name: above}))
    assert f"'{key.name}' must be in [" in msg and key.why in msg
    assert "at most 0" not in msg and "None" not in msg
    if key.unit != "-":
        assert f"] {key.unit}" in msg


@pytest.mark.parametrize("key", NUMBER_KEYS, ids=lambda k: k.name)
def test_below_the_lower_bound_is_refused(key):
    below = key.minimum - max(1.0, abs(key.minimum))
    msg = _one_line_error(lambda: load_case("case2").with_changes(**{key.name: below}))
    assert f"'{key.name}' must be in [" in msg


def test_a_huge_python_integer_is_a_range_error_not_an_overflow():
    msg = _one_line_error(lambda: load_case("case2").with_changes(gear_ratio=10 ** 400))
    assert "'gear_ratio' must be in [0.1, 100]" in msg and "digits" in msg


def test_a_wall_thinner_than_the_minimum_is_refused():
    outer = load_case("case2").pipe_outer_diameter_m
    msg = _one_line_error(lambda: load_case("case2").with_changes(
        pipe_inner_diameter_m=outer - MIN_WALL_M))
    assert "'pipe_inner_diameter_m'" in msg and "walls" in msg


def _corner_case(values: dict) -> Case:
    params = load_case("case2").to_dict()
    params.update(values)
    for inner, outer in DIAMETER_PAIRS:     # keep the walls legal
        params[inner] = min(params[inner], params[outer] - 2 * MIN_WALL_M)
    params["coulomb_friction_coefficient"] = min(params["coulomb_friction_coefficient"],
                                                 params["static_friction_coefficient"])
    params["wall_coulomb_friction_coefficient"] = min(
        params["wall_coulomb_friction_coefficient"], params["wall_static_friction_coefficient"])
    params["mud_density_kg_m3"] = min(params["mud_density_kg_m3"],
                                      0.5 * params["density_kg_m3"])
    if params["axial_dynamics"] != 0.0:      # the axial side needs the cutting law
        params["bit_rock_law"] = "rgd"
    return load_case("case2").with_changes(**params)


def test_every_corner_of_the_box_has_finite_positive_derived_constants():
    """The bounds keep K_dp, the inertias, xi and tau finite and positive at the extremes, and
    max_dt_s a finite positive number for every model (no division by an underflowed zero)."""
    rng = random.Random(13)
    corners = [{k.name: rng.choice((k.minimum, k.maximum)) for k in NUMBER_KEYS}
               for _ in range(300)]
    corners += [{k.name: getattr(k, side) for k in NUMBER_KEYS}
                for side in ("minimum", "maximum")]
    for values in corners:
        case = _corner_case(values)
        for name, value in case.derived().items():
            assert math.isfinite(value) and value >= 0.0, (name, value, values)
        for name in ("pipe_stiffness_nm_rad", "drive_inertia_kg_m2", "bha_inertia_kg_m2",
                     "lumped_bit_inertia_kg_m2", "pipe_impedance_nm_s_rad",
                     "wave_travel_time_s"):
            assert getattr(case, name) > 0.0, (name, values)
        for model in ("lumped", "distributed", "multi_section"):
            limit = max_dt_s(case, model)
            if model == "multi_section" and case.bit_inertia_kg_m2 == 0.0 and limit == 0.0:
                # a massless bit under a law that falls faster than the line's impedance:
                # no step exists (its speed is not unique), and the error says so
                advice = model_named(model).dt_advice(case, 1e-3)
                assert "not unique" in advice and "bit_inertia_kg_m2" in advice, advice
                continue
            assert math.isfinite(limit) and limit > 0.0, (model, values)


def test_all_messages_read_well():
    """No 'None', no '[None, 2.0]', no '+07' exponents, no 'at most 0' in any range message."""
    for key, side in itertools.product(NUMBER_KEYS, ("low", "high")):
        value = key.minimum - 1.0 if side == "low" else key.maximum * 2.0 + 1.0
        msg = _one_line_error(lambda: load_case("case2").with_changes(**{key.name: value}))
        for bad in ("None", "e+0", "at most 0", "[m]]"):
            assert bad not in msg.split(", got ")[0], msg
