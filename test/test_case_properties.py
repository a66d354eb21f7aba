"""Property-based tests of the case layer (issue 13): whatever is thrown at ``load_case``,
``validate_parameters`` or ``Case.with_changes``, the answer is a valid Case or a one-line
CaseError, never another exception.

A valid Case is one whose every number lies in its schema range and whose derived constants
and time-step limits are finite and positive. Every counterexample hypothesis found is kept
as an ``@example``. ``HYPOTHESIS_PROFILE=search`` explores far more inputs (test/conftest.py).
"""

import math
import tempfile
from pathlib import Path

import numpy as np
import yaml
from hypothesis import example, given
from hypothesis import strategies as st

from drill_twin.case import Case, CaseError, case_keys, case_path, load_case
from drill_twin.case.derived import OVERRIDES, Derived
from drill_twin.case.loader import validate_parameters
from drill_twin.physics import max_dt_s
from drill_twin.physics.models import model_named

BASE_CASE = load_case("case2")
BASE_PARAMS = BASE_CASE.to_dict()
BASE_TEXT = case_path("case2").read_text()
NAMES = [k.name for k in case_keys()]
NUMBER_KEYS = [k for k in case_keys() if k.kind is float and not k.array]

# --- values: every type a YAML file or a Python caller can hand over ---
EXTREME_FLOATS = [0.0, -0.0, 1e-320, 5e-324, 1e-300, 1e300, 1.7976931348623157e308, -1e300,
                  math.nan, math.inf, -math.inf]
finite_floats = st.floats(allow_nan=False, allow_infinity=False)
numbers = st.one_of(
    st.floats(),                                              # everything, NaN and inf too
    st.sampled_from(EXTREME_FLOATS),
    st.sampled_from(NUMBER_KEYS).flatmap(                    # near a bound, on either side
        lambda k: st.sampled_from([k.minimum, k.maximum]).flatmap(
            lambda b: st.floats(b - abs(b) - 1.0, b + abs(b) + 1.0))),
    st.integers(), st.integers(min_value=10 ** 300, max_value=10 ** 400),
    st.floats(width=32).map(np.float32), st.builds(np.float64, st.floats()),
    st.builds(np.int64, st.integers(-2 ** 63, 2 ** 63 - 1)),
)
others = st.one_of(st.none(), st.booleans(), st.text(max_size=50), st.binary(max_size=20),
                   st.lists(finite_floats, max_size=3),
                   st.dictionaries(st.text(max_size=5), finite_floats, max_size=2),
                   st.text(min_size=200, max_size=400))
values = st.one_of(numbers, others)
wrong_keys = st.one_of(st.text(max_size=30), st.sampled_from(
    [n[:-1] for n in NAMES] + [n.upper() for n in NAMES] + [n + "_" for n in NAMES]))


def _contract(call):
    """The case layer's promise: a result, or a CaseError with a short one-line message."""
    try:
        return call()
    except CaseError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg and "\r" not in msg and len(msg) < 600, msg
        return None


def case_overrides(case):
    """The override keys ``case`` derives from geometry (not given)."""
    return [n for n in OVERRIDES if n not in case.overridden]


def _check_valid(case: Case) -> None:
    for key in NUMBER_KEYS:
        value = getattr(case, key.name)
        # a plain float; an override key not given reads as its geometry value, a Derived
        assert type(value) is (Derived if key.name in case_overrides(case) else float), \
            (key.name, value)
        assert key.minimum <= value <= key.maximum, (key.name, value)
    assert case.case_name.isprintable() and 1 <= len(case.case_name) <= 100
    for name, value in case.derived().items():
        assert math.isfinite(value) and value >= 0.0, (name, value)
    for model in ("lumped", "distributed", "multi_section"):
        limit = max_dt_s(case, model)
        if no_step_for_a_massless_bit(case, model, limit):
            continue
        assert math.isfinite(limit) and limit > 0.0, (model, limit)


def no_step_for_a_massless_bit(case: Case, model: str, limit: float) -> bool:
    """A massless multi_section bit under a law that falls faster than the line's impedance
    has no step (its speed is not unique); True when that is the case and dt_advice says so."""
    if not (model == "multi_section" and case.bit_inertia_kg_m2 == 0.0 and limit == 0.0):
        return False
    advice = model_named(model).dt_advice(case, 1e-3)
    assert "not unique" in advice and "bit_inertia_kg_m2" in advice, advice
    return True


@given(st.dictionaries(st.sampled_from(NAMES), values, max_size=6),
       st.sets(st.sampled_from(NAMES), max_size=2),
       st.dictionaries(st.one_of(wrong_keys, st.integers(), st.none(), st.floats()), values,
                       max_size=2))
@example({}, {"pipe_length_m"}, {})                                      # missing key
@example({"gear_ratio": 1e300}, set(), {})                               # issue 13
@example({"pipe_length_m": 1e12}, set(), {})                             # issue 13
@example({}, set(), {1: 2.0, "pipe_lenght_m": 1.0})                      # mixed key types
@example({"pipe_outer_diameter_m": 0.01, "pipe_inner_diameter_m": 0.0099999999}, set(), {})
@example({"case_name": "a\nb"}, set(), {})
@example({"weight_on_bit_n": np.float64("nan")}, set(), {})
def test_validate_parameters(changes, dropped, extra):
    params = {k: v for k, v in {**BASE_PARAMS, **changes}.items() if k not in dropped}
    params.update(extra)
    clean = _contract(lambda: validate_parameters(params, source="hypothesis"))
    if clean is not None:
        assert set(clean) == set(NAMES)
        _check_valid(Case(**clean))


@given(st.dictionaries(st.one_of(st.sampled_from(NAMES), wrong_keys), values, max_size=5))
@example({"gear_ratio": 10 ** 400})                                       # was OverflowError
@example({"weight_on_bit_n": 60000})                                      # an int is a double
@example({"density_kg_m3": np.float32(7850.0)})
@example({"pipe_length_m": 5e-324})
@example({"pipe_length_m": np.float64(1.0)})                              # kept a numpy type
def test_with_changes(changes):
    new = _contract(lambda: BASE_CASE.with_changes(**changes))
    assert BASE_CASE == load_case("case2")                 # the original never changes
    if new is not None:
        _check_valid(new)


# --- files: YAML text as a user (or a fuzzer) could write it ---
YAML_SCALARS = ["1.0", "1", "-1.0", ".nan", ".inf", "-.inf", "1e999", "1.0e+300", "0x10",
                "0o17", "true", "null", "~", '"text"', "[1.0, 2.0]", "{a: 1.0}", "!!str 1.0",
                "!!python/object:os.system ls", "*undefined", "&a 1.0", "'", '"', "[", "{",
                "9" * 5000, "1_000.0", "2001-12-14", "<<: {a: 1}", "? [a]", ""]


def _value_lines():
    """(index of a ros__parameters line, new value text) pairs to splice into the base file."""
    lines = BASE_TEXT.splitlines()
    params = [i for i, line in enumerate(lines) if line.startswith("    ") and ":" in line
              and not line.lstrip().startswith("#")]
    return st.tuples(st.sampled_from(params),
                     st.one_of(st.sampled_from(YAML_SCALARS), st.text(max_size=20),
                               st.floats().map(repr)))


def _edit(text, edits, drop, duplicate, insert, cut, documents):
    lines = text.splitlines()
    for index, value in edits:
        key = lines[index].split(":", 1)[0]
        lines[index] = f"{key}: {value}"
    for index in sorted(set(drop), reverse=True):
        del lines[index % len(lines)]
    for index in duplicate:
        lines.insert(index % len(lines), lines[index % len(lines)])
    for index, line in insert:
        lines.insert(index % (len(lines) + 1), line)
    out = "\n".join(lines) + "\n"
    if cut is not None:
        out = out[:cut % (len(out) + 1)]
    return out + ("---\n" + out) * documents


edited_files = st.builds(
    _edit, st.just(BASE_TEXT), st.lists(_value_lines(), max_size=3),
    st.lists(st.integers(0, 200), max_size=2), st.lists(st.integers(0, 200), max_size=2),
    st.lists(st.tuples(st.integers(0, 200), st.text(max_size=40)), max_size=2),
    st.one_of(st.none(), st.integers(0, 10_000)), st.integers(0, 2))

yaml_data = st.recursive(
    st.one_of(st.none(), st.booleans(), st.floats(), st.integers(), st.text(max_size=10)),
    lambda inner: st.one_of(st.lists(inner, max_size=3),
                            st.dictionaries(st.text(max_size=10), inner, max_size=3)),
    max_leaves=12)
dumped_files = st.one_of(
    yaml_data.map(yaml.safe_dump),
    yaml_data.map(lambda d: yaml.safe_dump({"/**": {"ros__parameters": d}})),
    st.dictionaries(st.sampled_from(NAMES), yaml_data, max_size=len(NAMES)).map(
        lambda d: yaml.safe_dump({"/**": {"ros__parameters": {**BASE_PARAMS, **d}}})))


def _load_text(data) -> Case | None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "case.yaml"
        if isinstance(data, bytes):
            path.write_bytes(data)
        else:
            path.write_text(data, encoding="utf-8", errors="surrogatepass")
        return _contract(lambda: load_case(path))


@given(st.one_of(edited_files, dumped_files, st.text(max_size=300), st.binary(max_size=300)))
@example("[" * 5000)                                               # was a RecursionError
@example(BASE_TEXT.replace("2000.0 ", "9" * 5000 + " "))            # was a ValueError
@example(BASE_TEXT + "---\n" + BASE_TEXT)                           # two documents
@example("")                                                       # empty
@example("---\n")
@example(BASE_TEXT.replace("    gear_ratio: 7.2", "    gear_ratio: 1.0e+300"))   # issue 13
@example(BASE_TEXT.replace("    pipe_length_m: 2000.0", "    pipe_length_m: 1.0e+12"))
@example(BASE_TEXT.replace("    bit_radius_m:", "    1: 2.0\n    bit_radius_m:"))
@example(b"\xff\xfe/**:\n")                                         # not UTF-8
@example(BASE_TEXT.replace('"case2_2000m"', '"two\\nlines"'))
def test_load_case(text):
    case = _load_text(text)
    if case is not None:
        _check_valid(case)


def _inside(key):
    return st.one_of(st.floats(key.minimum, key.maximum),
                     st.sampled_from([key.minimum, key.maximum]))


def _legal(values, fractions):
    """Inner diameters and mu_cb as fractions of what the cross-key rules allow."""
    from drill_twin.case.schema import DIAMETER_PAIRS, MIN_WALL_M

    out = dict(values)
    for (inner, outer), f in zip(DIAMETER_PAIRS, fractions):
        out[inner] = f * max(0.0, out[outer] - 2 * MIN_WALL_M)
    out["coulomb_friction_coefficient"] = fractions[3] * out["static_friction_coefficient"]
    out["wall_coulomb_friction_coefficient"] = fractions[3] * out[
        "wall_static_friction_coefficient"]
    out["mud_density_kg_m3"] = fractions[3] * min(out["mud_density_kg_m3"],
                                                  0.99 * out["density_kg_m3"])
    return out


inside_box = st.fixed_dictionaries({k.name: _inside(k) for k in NUMBER_KEYS})
legal_cases = st.builds(_legal, inside_box, st.lists(st.floats(0.0, 1.0), min_size=4,
                                                     max_size=4))


@given(st.one_of(inside_box, legal_cases, legal_cases),
       st.sampled_from(["lumped", "distributed", "multi_section"]))
@example({**{k.name: k.minimum for k in NUMBER_KEYS}, "pipe_inner_diameter_m": 0.0,
          "hwdp_inner_diameter_m": 0.0, "collar_inner_diameter_m": 0.0}, "distributed")
@example({**{k.name: k.maximum for k in NUMBER_KEYS}, "pipe_inner_diameter_m": 0.0,
          "hwdp_inner_diameter_m": 0.0, "collar_inner_diameter_m": 0.0}, "lumped")
def test_every_case_inside_the_bounds_is_valid_and_runs(values, model):
    """Inside the box only the cross-key rules (walls, mu_cb <= mu_sb) may refuse; what is
    accepted has finite derived constants, and a plant at its largest dt steps to finite
    numbers, or is refused by the memory budget, a ValueError with its reason."""
    from drill_twin.physics import Plant
    from drill_twin.physics.budget import MemoryBudgetError

    case = _contract(lambda: BASE_CASE.with_changes(**values))
    if case is None:
        return
    _check_valid(case)
    if no_step_for_a_massless_bit(case, model, max_dt_s(case, model)):
        return
    try:
        plant = Plant(case, model, min(1e-3, max_dt_s(case, model)))
    except MemoryBudgetError:
        return
    plant.step(case.gear_ratio * case.max_motor_torque_nm, 20)
    assert all(math.isfinite(v) for v in (plant.table_speed_rad_s, plant.bit_speed_rad_s,
                                           *plant.torques_nm()))
