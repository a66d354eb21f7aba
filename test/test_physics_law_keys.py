"""A bit-rock law's own case keys live in the law's module, and only there.

The recipe "how to add a bit-rock law" (docs/model.md) is followed in a fresh interpreter
with a test-only law that brings a case key of its own (unit, range, default): registered
by the documented route alone (its module and ``register_law``), the key is loaded from a
case YAML file, refused out of range or misspelt with the loader's one-line messages,
written and read back by the case writer, accepted in a node's ``--params-file``, declared
as a ROS parameter with its unit and range, acts in ``simulate()`` as the analytic steady
state says, and (the law names it live) a scenario's event changes it during a run. Before
the registration the same file is refused: nothing else in the package knows the key. The
law contract's checks of the key rows are tested in-process.
"""

import json
import subprocess
import sys
import types
from pathlib import Path

import pytest

from drill_twin.case import CaseError, load_case
from drill_twin.case.key import Key, option
from drill_twin.case.schema import LIVE_KEYS, case_keys, law_keys, live_keys
import drill_twin.physics.laws as laws

ROOT = Path(__file__).resolve().parents[1]
KEY = "viscous_test_damping_nm_s_rad"

TEST_LAW = '''
"""A test-only bit-rock law with a case key of its own: Coulomb friction plus a viscous drag
of the bit in the rock, T(w) = T_c + c |w| sliding, T_s static (the Karnopp switch)."""
import numpy as np

from drill_twin.case.key import option
from drill_twin.compiled import njit
from drill_twin.physics.laws import karnopp

NAME = "viscous_test"
CASE_KEYS = (option("viscous_test_damping_nm_s_rad", "N m s/rad", "c, the viscous drag of "
                    "the bit in the rock (default 0)", 0.0, 1.0e5,
                    "a test law's bound: 1e5 N m s/rad", 0.0),)
LIVE_KEYS = ("viscous_test_damping_nm_s_rad",)      # a running simulation may change it
N_STATE = 0
T_S, T_C, C = 2, 3, 4
N_PARAMS = 3


def parameters(case, layout):
    return np.array([case.static_friction_torque_nm, case.coulomb_friction_torque_nm,
                     case.viscous_test_damping_nm_s_rad])


def steepest_slope_nm_s_rad(case):
    return 0.0


def steady_torque_nm(case, speed_rad_s):
    return case.coulomb_friction_torque_nm + case.viscous_test_damping_nm_s_rad * abs(speed_rad_s)


@njit
def torque(p, o, x, w):
    return p[o + T_C] + p[o + C] * abs(w)


@njit
def slip_direction(p, o, x, stuck, w, applied, held):
    return karnopp.slip_direction(stuck, w, applied, p[o + T_S] + held)


@njit
def sticks(p, o, x, d, w, applied, held):
    return karnopp.sticks_at_crossing(d, w, applied, p[o + T_S] + held)


@njit
def advance(p, o, x, w, dt_s):
    return None
'''

RUN = '''
import importlib.util, json, sys
from pathlib import Path

from drill_twin.case import CaseError, load_case
from drill_twin.case.writer import write_case

law_path, case_path, bad_dir, written = (Path(a) for a in sys.argv[1:5])
out = {}
try:                                          # before the law is registered: an unknown key
    load_case(case_path)
except CaseError as e:
    out["before"] = str(e)

spec = importlib.util.spec_from_file_location("viscous_test", law_path)
module = importlib.util.module_from_spec(spec)
spec.loader.exec_module(module)
from drill_twin.physics.laws import register_law
register_law(module)                          # the documented route, and nothing else

case = load_case(case_path)
out["loaded"] = [case.bit_rock_law, case.viscous_test_damping_nm_s_rad,
                 case.to_dict()["viscous_test_damping_nm_s_rad"]]
out["default"] = load_case("case2").viscous_test_damping_nm_s_rad
out["errors"] = {}
for bad in sorted(bad_dir.glob("*.yaml")):
    try:
        load_case(bad)
        out["errors"][bad.stem] = None
    except CaseError as e:
        out["errors"][bad.stem] = str(e)
try:
    case.with_changes(viscous_test_damping_nm_s_rad=-1.0)
except CaseError as e:
    out["errors"]["with_changes"] = str(e)
back = write_case(case.with_changes(viscous_test_damping_nm_s_rad=300.0), written)
out["written"] = [back.viscous_test_damping_nm_s_rad,
                  [l for l in written.read_text().splitlines()
                   if "viscous_test_damping_nm_s_rad" in l]]

from drill_twin.live.params_file import check_params_file
out["params_file"] = check_params_file(str(case_path), "simulator",
                                       "/drill_simulator").viscous_test_damping_nm_s_rad

import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from drill_twin.ros.params import changed_case, declare_case_parameters
context = Context()
rclpy.init(context=context)
node = rclpy.create_node("law_key_probe", context=context)
try:
    declared = declare_case_parameters(node, case)
    desc = node.describe_parameter("viscous_test_damping_nm_s_rad")
    bound = desc.floating_point_range[0]
    refused = node.set_parameters([Parameter("viscous_test_damping_nm_s_rad",
                                             value=2.0e5)])[0]
    live = changed_case(declared, [Parameter("viscous_test_damping_nm_s_rad", value=100.0)])
    out["ros"] = [declared.viscous_test_damping_nm_s_rad, desc.description,
                  bound.from_value, bound.to_value, refused.successful,
                  live.viscous_test_damping_nm_s_rad]
finally:
    node.destroy_node()
    rclpy.shutdown(context=context)

from drill_twin.physics import simulate
for name, run in (("drag", case), ("none", case.with_changes(viscous_test_damping_nm_s_rad=0.0))):
    res = simulate(run, model="lumped", table_torque_nm=12000.0, duration_s=60.0,
                   output_dt_s=0.05)
    out[name] = [res.time_s.tolist(), res.bit_speed_rad_s.tolist()]

from drill_twin.scenario import parse_scenario       # a live key: a scenario's event sets it
scenario = parse_scenario(f"""
name: drag_step
case: {case_path}
model: lumped
duration_s: 120.0
speed_setpoint_rpm: 0.0
controller:
  law: open_loop
  gains: {{table_torque_nm: 12000.0}}
events:
  - at_s: 60.0
    set: {{viscous_test_damping_nm_s_rad: 950.0}}
""")
res = simulate(scenario=scenario, output_dt_s=0.05)
out["scenario"] = [res.time_s.tolist(), res.bit_speed_rad_s.tolist()]
print(json.dumps(out))
'''


def _case_text(**keys) -> str:
    """Case 2's file with the test law selected and ``keys`` added (YAML lines)."""
    text = (ROOT / "config" / "case2_2000m.yaml").read_text().rstrip("\n") + "\n"
    lines = [f'    bit_rock_law: "viscous_test"'] + [f"    {k}: {v}" for k, v in keys.items()]
    return text + "\n".join(lines) + "\n"


def test_a_law_registered_by_the_recipe_brings_its_own_case_key(tmp_path):
    law, case, bad = tmp_path / "viscous_test.py", tmp_path / "case.yaml", tmp_path / "bad"
    law.write_text(TEST_LAW)
    case.write_text(_case_text(**{KEY: "475.0"}))
    bad.mkdir()
    (bad / "above.yaml").write_text(_case_text(**{KEY: "2.0e+5"}))
    (bad / "below.yaml").write_text(_case_text(**{KEY: "-3.0"}))
    (bad / "misspelt.yaml").write_text(_case_text(viscous_test_dampng_nm_s_rad="475.0"))
    (bad / "integer.yaml").write_text(_case_text(**{KEY: "475"}))
    proc = subprocess.run([sys.executable, "-c", RUN, str(law), str(case), str(bad),
                           str(tmp_path / "written.yaml")],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.splitlines()[-1])
    # unknown before its law is registered (no row anywhere else), known after
    assert "unknown key(s) 'viscous_test_damping_nm_s_rad'" in out["before"]
    assert out["loaded"] == ["viscous_test", 475.0, 475.0]
    assert out["default"] == 0.0                  # a case without the key: its default
    errors = out["errors"]
    assert all(e is not None and "\n" not in e for e in errors.values()), errors
    rule = "must be in [0, 100000] N m s/rad (a test law's bound: 1e5 N m s/rad)"
    assert f"'{KEY}' {rule}, got 200000.0" in errors["above"]
    assert f"'{KEY}' {rule}, got -3.0" in errors["below"]
    assert f"'{KEY}' {rule}, got -1.0" in errors["with_changes"]
    assert (f"unknown key(s) 'viscous_test_dampng_nm_s_rad' (did you mean '{KEY}'?)"
            in errors["misspelt"])
    assert f"'{KEY}' must be a double [N m s/rad]" in errors["integer"]
    value, lines = out["written"]                 # written from the schema, read back
    assert value == 300.0 and len(lines) == 1 and lines[0].strip().startswith(f"{KEY}: 300.0")
    assert "[N m s/rad]" in lines[0]
    assert out["params_file"] == 475.0
    declared, description, lo, hi, refused, live = out["ros"]
    assert declared == 475.0 and "[N m s/rad]" in description
    assert (lo, hi) == (0.0, 1.0e5) and refused is False and live == 100.0
    # the key acts: the lumped string settles where the table torque balances the drive and
    # BHA dampers, the Coulomb torque and the law's drag, w = (T_rt - T_c) / (C_ms + C_eb + c)
    base = load_case("case2")
    dampers = base.drive_damping_nm_s_rad + base.bha_damping_nm_s_rad
    for name, drag in (("drag", 475.0), ("none", 0.0)):
        t, w = out[name]
        tail = [v for ti, v in zip(t, w) if ti >= 30.0]
        expected = (12000.0 - base.coulomb_friction_torque_nm) / (dampers + drag)
        assert sum(tail) / len(tail) == pytest.approx(expected, rel=5e-3), name
    # the law names its key live: a scenario's event at 60 s doubles the drag, and the string
    # settles at the new balance (the torsional swings are damped out long before each end)
    t, w = out["scenario"]
    for start, end, drag in ((40.0, 60.0, 475.0), (100.0, 120.1, 950.0)):
        window = [v for ti, v in zip(t, w) if start <= ti < end]
        expected = (12000.0 - base.coulomb_friction_torque_nm) / (dampers + drag)
        assert min(window) == pytest.approx(expected, rel=1e-6)
        assert max(window) == pytest.approx(expected, rel=1e-6)


def _law(name: str, keys) -> types.ModuleType:
    module = types.ModuleType(name)
    for attr in laws.PROVIDES:
        setattr(module, attr, getattr(laws.LAWS["stribeck"], attr))
    module.NAME, module.CASE_KEYS = name, tuple(keys)
    return module


def test_a_law_key_without_a_default_or_not_a_key_row_is_refused_at_registration():
    """Checked before anything else, so the registry is left as it was."""
    required = Key("required_test_key", float, "-", "a key every file would need")
    for keys, match in (([required], "needs a default"), (["plain_name"], "not a .*Key row")):
        with pytest.raises(ValueError, match=match):
            laws.register_law(_law("bad_test", keys))
        assert "bad_test" not in laws.LAWS
    rgd_row = laws.LAWS["rgd"].CASE_KEYS[0]
    changed = option(rgd_row.name, "Pa", "another meaning", 0.0, 1.0, "", 0.5)
    with pytest.raises(ValueError, match="another law's"):
        laws.register_law(_law("clash_test", [changed]))
    assert "clash_test" not in laws.LAWS


def test_a_law_key_that_is_a_key_of_the_schema_is_refused_where_the_keys_are_asked(
        monkeypatch):
    """The schema's own names stay its own: a law cannot redefine ``bit_radius_m``."""
    row = option("bit_radius_m", "m", "a second bit radius", 0.0, 1.0, "", 0.1)
    monkeypatch.setitem(laws.LAWS, "schema_clash_test", _law("schema_clash_test", [row]))
    with pytest.raises(ValueError, match="bit_radius_m are keys of the case schema already"):
        case_keys()


def test_the_built_in_laws_keys_are_case_keys_and_read_as_attributes():
    """The rgd law's rows are its module's: in the schema's keys after the schema's own, read
    from a case as ``case.<key>``, and no field of Case."""
    import dataclasses

    from drill_twin.case import Case

    rgd = laws.LAWS["rgd"]
    assert law_keys() == rgd.CASE_KEYS and case_keys()[-len(rgd.CASE_KEYS):] == rgd.CASE_KEYS
    assert live_keys() == LIVE_KEYS      # rgd's live key, the weight on bit, is the schema's
    assert not {k.name for k in rgd.CASE_KEYS} & {f.name for f in dataclasses.fields(Case)}
    case = load_case("case5_axial_torsional_2000m")
    assert case.rgd_force_ratio == 0.6 and case.bit_blade_count == 4.0
    changed = dataclasses.replace(case, rgd_force_ratio=0.7)
    assert changed.rgd_force_ratio == 0.7 and changed != case and hash(changed) != hash(case)
    assert changed.to_dict()["rgd_force_ratio"] == 0.7
    assert case.with_changes(rgd_force_ratio=0.7) == changed
    with pytest.raises(TypeError, match="unexpected key 'rgd_force_ratoi'"):
        dataclasses.replace(case, rgd_force_ratoi=0.7)
    with pytest.raises(CaseError, match="did you mean 'rgd_force_ratio'"):
        case.with_changes(rgd_force_ratoi=0.7)
    with pytest.raises(AttributeError, match="no attribute 'rgd_force_ratoi'"):
        case.rgd_force_ratoi
