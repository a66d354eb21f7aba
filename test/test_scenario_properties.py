"""Property-based tests of scenario files: random structures, types, huge and absurd values,
aliases, merge keys and raw YAML-ish text give either a scenario that runs or a one-line
ScenarioError (``drill-twin simulate --scenario``: exit 2), never another exception or a
hang.

A scenario that loads must also run: the runs here are two seconds of the lumped model, so
the CLI property checks every accepted file end to end. Every counterexample hypothesis
found is kept as an ``@example``. ``HYPOTHESIS_PROFILE=search`` explores far more inputs
(test/conftest.py).
"""

import math
import tempfile
from pathlib import Path

import yaml
from hypothesis import event, example, given, settings
from hypothesis import strategies as st

from drill_twin.cli.main import main
from drill_twin.scenario import ScenarioError, parse_scenario
from drill_twin.scenario.schema import CONTROLLER_FIELDS, EVENT_FIELDS, SCENARIO_FIELDS, \
    channel_fields, quantities

BASE = {
    "name": "p", "case": "case2", "model": "lumped", "duration_s": 2.0,
    "speed_setpoint_rpm": 60.0, "score_from_s": 0.5,
    "controller": {"law": "pi", "control_period_s": 0.01},
    "sensors": {"table_speed": {"latency_s": 0.02, "noise_std_rpm": 0.5,
                                "resolution_rpm": 0.1, "seed": 3},
                "surface_torque": {"sample_rate_hz": 50.0, "noise_std_nm": 100.0}},
    "events": [{"at_s": 0.5, "set": {"weight_on_bit_n": 90000.0}},
               {"at_s": 1.0, "ramp": {"speed_setpoint_rpm": 40.0}, "over_s": 0.5},
               {"at_s": 1.6, "bit": "off_bottom"}],
}
PATHS = [("duration_s",), ("speed_setpoint_rpm",), ("score_from_s",), ("model",), ("case",),
         ("name",), ("description",), ("controller",), ("controller", "law"),
         ("controller", "control_period_s"), ("controller", "gains"),
         ("controller", "gains", "kp"), ("controller", "feedback"), ("sensors",),
         ("sensors", "table_speed"), ("case_overrides",),
         ("case_overrides", "weight_on_bit_n"), ("case_overrides", "pipe_length_m"),
         ("events",), ("events", 0), ("events", 0, "at_s"), ("events", 0, "set"),
         ("events", 0, "set", "weight_on_bit_n"), ("events", 1, "over_s"),
         ("events", 1, "ramp", "speed_setpoint_rpm"), ("events", 2, "bit"),
         ("events", 2, "label")]
PATHS += [("sensors", ch, f.name) for ch in ("table_speed", "surface_torque")
          for f in channel_fields(ch)]
NAMES = sorted({f.name for f in SCENARIO_FIELDS + CONTROLLER_FIELDS + EVENT_FIELDS}
               | set(quantities()) | {"table_speed", "surface_torque", "kp", "ki"})

text = st.text(st.characters(blacklist_categories=("Cs",)), max_size=12)
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(), st.integers(10 ** 300, 10 ** 400),
    st.floats(), st.sampled_from([0.0, -0.0, 5e-324, 1e-320, 1e-300, 1e12, 1e300, 1e308,
                                  -1e308, math.inf, -math.inf, math.nan, 2.0, 0.01]),
    text, st.sampled_from(["1.0e12", "1e-3", "case1", "case9.yaml", "pi", "lumped",
                           "distributed", "multi_section", "off_bottom", "truth", "sensed",
                           "/etc/passwd", "../x.yaml", "a" * 300]))
keys = st.one_of(st.sampled_from(NAMES), text)
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4) |
                      st.dictionaries(keys, inner, max_size=4), max_leaves=10)


def mutate(doc, path, value):
    """``doc`` with ``value`` at ``path`` (containers created or replaced on the way)."""
    node = doc
    for i, part in enumerate(path[:-1]):
        nxt = node[part] if _has(node, part) else None
        if not isinstance(nxt, (dict, list)):
            nxt = {} if not isinstance(path[i + 1], int) else [{}] * (path[i + 1] + 1)
            _set(node, part, nxt)
        node = nxt
    _set(node, path[-1], value)
    return doc


def _has(node, part):
    return (isinstance(node, dict) and part in node) or \
        (isinstance(node, list) and isinstance(part, int) and part < len(node))


def _set(node, part, value):
    if isinstance(node, list):
        if not isinstance(part, int):
            return
        while len(node) <= part:
            node.append({})
        node[part] = value
    elif isinstance(node, dict):
        node[part] = value


def copy_base():
    return yaml.safe_load(yaml.safe_dump(BASE))


# values a run may well accept, so that many files load and run (and reach the run's checks)
plausible = st.one_of(st.floats(0.0, 3.0), st.floats(0.0, 2e5), st.integers(0, 5),
                      st.sampled_from([0.01, 0.02, 0.1, 1.0, 100.0, 1e-6]))
known = st.sampled_from(PATHS)
paths = st.one_of(known, known, known, st.lists(keys, min_size=1, max_size=3).map(tuple))
changes = st.lists(st.tuples(paths, st.one_of(plausible, plausible, values)), min_size=1,
                   max_size=3)
removals = st.lists(st.sampled_from([p[0] for p in PATHS]), max_size=2)


def scenario_text(edits, removed) -> str:
    doc = copy_base()
    for path, value in edits:
        mutate(doc, path, value)
    for key in removed:
        doc.pop(key, None)
    return yaml.safe_dump(doc, allow_unicode=True)


def contract(text: str):
    """The scenario layer's promise: a Scenario or a short one-line ScenarioError."""
    try:
        sc = parse_scenario(text, source="p.yaml")
    except ScenarioError as exc:
        msg = str(exc)
        assert msg and "\n" not in msg and "\r" not in msg and len(msg) < 700, msg
        event("refused")
        return None
    event("loaded")
    return sc


@given(changes, removals)
@example([(("sensors", "table_speed", "resolution_rpm"), 1e-320)], [])   # OverflowError
@example([(("duration_s",), 10 ** 400)], [])                            # OverflowError
@example([(("sensors", "table_speed", "latency_s"), 2.0)], [])          # never delivered
@example([(("sensors", "table_speed", "seed"), 10 ** 30)], [])          # beyond int64
@example([(("case_overrides", "at_s"), 0.0)], [])                       # 852 characters
@example([(("controller", "control_period_s"), 5e-324)], [])           # OverflowError
@example([(("sensors", "table_speed", "sample_rate_hz"), 5e-324)], [])
@example([(("controller", "control_period_s"), 1e-4),
          (("sensors", "table_speed", "latency_s"), 1e308)], [])
def test_a_mutated_scenario_loads_or_is_one_line(edits, removed):
    contract(scenario_text(edits, removed))


ALIASED = st.sampled_from([
    "controller: &c {law: pi, control_period_s: 0.01}\nx: *c\n",
    "events:\n  - &e {at_s: 0.5, set: {weight_on_bit_n: 90000.0}}\n  - *e\n",
    "events:\n  - &e {at_s: 0.5, set: {weight_on_bit_n: 90000.0}}\n  - {<<: *e, at_s: 1.0}\n",
    "events:\n  - {<<: [*undefined]}\n",
    "controller: {<<: 5}\n",
    "controller: &a {law: pi, gains: *a}\n",
    "sensors: &s {table_speed: *s}\n",
])


@given(ALIASED, st.integers(1, 12), st.integers(1, 12), st.booleans())
@example("controller: &a {law: pi, gains: *a}\n", 1, 1, False)      # a recursive alias
def test_aliases_merges_and_bombs_load_or_are_one_line(snippet, levels, width, bomb):
    head = "case: case2\nmodel: lumped\nduration_s: 2.0\nspeed_setpoint_rpm: 60.0\n"
    if bomb:
        lines = ['b0: &b0 ["lol"]'] + [f"b{i}: &b{i} [" + ",".join([f"*b{i - 1}"] * width) +
                                       "]" for i in range(1, levels + 1)]
        snippet = "\n".join(lines) + "\n"
    contract(head + snippet)


yamlish = st.text(st.sampled_from(list("[]{}:,-&*!|>'\"#?%@ \n\tab1.e+<_~")), max_size=300)


@given(yamlish)
@example("[" * 5000)                                                   # RecursionError
@example("a: &x [*x]")
def test_raw_text_is_a_scenario_or_one_line(raw):
    contract(raw)


@settings(max_examples=40)
@given(changes, removals)
@example([(("sensors", "table_speed", "resolution_rpm"), 1e-320)], [])
@example([(("sensors", "surface_torque", "noise_std_nm"), 1e308)], [])
@example([(("controller", "law"), "ztorque"),                          # NaN results, exit 0
          (("sensors", "surface_torque", "noise_std_nm"), 1e308)], [])
def test_simulate_runs_an_accepted_file_or_exits_2_on_one_line(edits, removed):
    """End to end: ``drill-twin simulate --scenario`` exits 0 with finite results, or 2 with
    one line (a file that loads can still lack what a run needs, say a control law); never a
    traceback. Files of runs longer than 5 s are skipped to keep the runs short."""
    import contextlib
    import io

    doc_text = scenario_text(edits, removed)
    sc = contract(doc_text)
    if sc is not None and sc.duration_s > 5.0:
        return
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "p.yaml"
        path.write_text(doc_text, encoding="utf-8")
        err, out = io.StringIO(), io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            code = main(["simulate", "--scenario", str(path), "--quiet", "--out",
                         str(Path(tmp) / "run.csv")])
        assert code in (0, 2), (code, err.getvalue()[-2000:])
        event(f"exit {code}")
        lines = err.getvalue().strip().splitlines()
        if code == 2:
            assert len(lines) == 1 and lines[0].startswith("drill-twin simulate: error: "), \
                lines
        else:
            assert sc is not None and not lines, lines
            import numpy as np

            data = np.loadtxt(Path(tmp) / "run.csv", delimiter=",", skiprows=1)
            assert np.isfinite(data).all(), "a run that exits 0 writes finite numbers"
