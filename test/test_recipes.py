"""The recipes "how to add a model" and "how to add a bit-rock law" (docs/model.md),
followed in one fresh interpreter: the kernels bind the registries when they first compile,
so a law or a model from outside the package registers before any run, and the registration
then compiles the whole core afresh in that process (about half a minute; one process for
both recipes, so once).

* A test-only Coulomb law and a test-only rigid model, registered by the documented route and
  run through ``simulate()``, against the analytic solution.
* A test-only law that brings a case key of its own (unit, range, default): registered by the
  documented route alone (its module and ``register_law``), the key is loaded from a case
  YAML file, refused out of range or misspelt with the loader's one-line messages, written
  and read back by the case writer, accepted in a node's ``--params-file``, declared as a ROS
  parameter with its unit and range, acts in ``simulate()`` as the analytic steady state
  says, and (the law names it live) a scenario's event changes it during a run. Before the
  registration the same file is refused: nothing else in the package knows the key.
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drill_twin.case import load_case

ROOT = Path(__file__).resolve().parents[1]
KEY = "viscous_test_damping_nm_s_rad"

COULOMB_LAW = '''
"""A test-only bit-rock law: Coulomb friction, T_c sliding, T_s static (no Stribeck drop)."""
import numpy as np

from drill_twin.compiled import njit
from drill_twin.physics.laws import karnopp

NAME = "coulomb_test"
CASE_KEYS = ()          # it reads the schema's keys only (the paper's friction coefficients)
N_STATE = 0
T_S, T_C = 2, 3
N_PARAMS = 2


def parameters(case, layout):
    return np.array([case.static_friction_torque_nm, case.coulomb_friction_torque_nm])


def steepest_slope_nm_s_rad(case):
    return 0.0


def steady_torque_nm(case, speed_rad_s):
    return case.coulomb_friction_torque_nm


@njit
def torque(p, o, x, w):
    return p[o + T_C]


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

RIGID_MODEL = '''
"""A test-only model: the whole string as one rigid body (drive, pipe and BHA inertia).

A second drive input ``u[1]`` adds a torque (as an axial model's hoist speed would be a
second input), and one extra output: the kinetic energy."""
import numpy as np

from drill_twin.compiled import njit
import drill_twin.physics.laws as laws
from drill_twin.physics.drive import TABLE_TORQUE
from drill_twin.physics.models.contract import Model, StateLayout

W, TH, STUCK = range(3)
LAYOUT = StateLayout(table_speed_rad_s=W, bit_speed_rad_s=W, table_angle_rad=TH,
                     bit_angle_rad=TH, bit_stuck=STUCK)
J, C, LAW = range(3)


def parameters(case, dt_s, drive):
    inertia = case.drive_inertia_kg_m2 + case.pipe_inertia_kg_m2 + case.bha_inertia_kg_m2
    return np.concatenate([[inertia, case.drive_damping_nm_s_rad + case.bha_damping_nm_s_rad],
                           laws.law_block(case, 3, LAYOUT), [drive]])


def initial(case, dt_s, p):
    x = np.zeros(3 + laws.state_size(case))
    x[STUCK] = 1.0
    return x, np.zeros((1, 1))


def steady(case, dt_s, p, speed, torque):
    x, hist = initial(case, dt_s, p)
    x[W], x[STUCK] = speed, 1.0 if speed == 0.0 else 0.0
    return x, hist


@njit
def _rate(p, x, u, d, w):
    if d == 0.0:
        return 0.0
    return (u - p[C] * w - d * laws.torque(int(p[LAW]), p, LAW, x, w)) / p[J]


@njit
def step(x, hist, p, u, dt_s):
    law, w, drive = int(p[LAW]), x[W], u[0] + u[1]
    d = laws.slip_direction(law, p, LAW, x, x[STUCK] != 0.0, w, drive - p[C] * w, 0.0)
    if d == 0.0:
        w = 0.0
    r1 = _rate(p, x, drive, d, w)
    r2 = _rate(p, x, drive, d, w + dt_s * r1)
    w_n = w + 0.5 * dt_s * (r1 + r2)
    stuck = d == 0.0
    if laws.sticks(law, p, LAW, x, d, w_n, drive, 0.0):
        w_n, stuck = 0.0, True
    x[TH] += 0.5 * dt_s * (w + w_n)
    x[W], x[STUCK] = w_n, 1.0 if stuck else 0.0


@njit
def outputs(x, hist, p):
    return 0.0, 0.0


@njit
def energy(x, hist, p, out):
    out[0] = 0.5 * p[J] * x[W] ** 2


MODEL = Model(name="rigid_test", layout=LAYOUT, step=step, outputs=outputs,
              parameters=parameters, initial=initial, steady=steady,
              history_bytes=lambda case, dt_s: 8.0, max_dt_s=lambda case: 1.0,
              remap=lambda old, new, dt_s, x, hist, old_p, new_p: (x, hist),
              n_inputs=2, extra_outputs=("kinetic_energy_j",), extra_outputs_fn=energy)
'''

VISCOUS_LAW = '''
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

import numpy as np

from drill_twin.case import CaseError, load_case
from drill_twin.case.writer import write_case

coulomb_path, rigid_path, law_path, case_path, bad_dir, written = (Path(a) for a in sys.argv[1:7])


def load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def keys_before():
    out = {}
    try:                                          # before the law is registered: an unknown key
        load_case(case_path)
    except CaseError as e:
        out["before"] = str(e)
    return out


def models():
    from drill_twin.physics import simulate
    case = load_case("case2").with_changes(bit_rock_law="coulomb_test")
    out = {}
    for model in ("rigid_test", "lumped", "multi_section"):
        res = simulate(case, model=model, table_torque_nm=12000.0, duration_s=60.0,
                       output_dt_s=0.05)
        out[model] = [res.time_s.tolist(), res.bit_speed_rad_s.tolist()]
    below = simulate(case, model="rigid_test", table_torque_nm=0.9 * case.static_friction_torque_nm,
                     duration_s=5.0)
    out["below"] = float(np.abs(below.bit_speed_rad_s).max())
    from drill_twin.physics import Plant
    plant = Plant(case, "rigid_test", 1e-3)
    plant.inputs[1] = 1000.0                      # the second drive input, held
    plant.step(12000.0, 20000)
    out["second"] = [plant.time_s, plant.bit_speed_rad_s, plant.extra_outputs()["kinetic_energy_j"]]
    from drill_twin.observer import line_for_case            # no inversion declared: refused
    from drill_twin.observer.start import models_with_start
    try:
        line_for_case(case, "rigid_test")
    except ValueError as e:
        out["observer"] = str(e)
    out["starts"] = list(models_with_start())
    return out


def keys():
    out = {}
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
    return out


before = keys_before()                        # before the law is registered: an unknown key
from drill_twin.physics.laws import register_law
from drill_twin.physics.models import register_model
register_law(load("coulomb_test", coulomb_path))   # the documented routes, and nothing else
register_law(load("viscous_test", law_path))
register_model(load("rigid_test", rigid_path).MODEL)
print(json.dumps({"models": models(), "keys": {**before, **keys()}}))
'''


def _case_text(**keys) -> str:
    """Case 2's file with the test law selected and ``keys`` added (YAML lines)."""
    text = (ROOT / "config" / "case2_2000m.yaml").read_text().rstrip("\n") + "\n"
    lines = [f'    bit_rock_law: "viscous_test"'] + [f"    {k}: {v}" for k, v in keys.items()]
    return text + "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def recipes(tmp_path_factory):
    """Both recipes in one fresh interpreter: {"models": ..., "keys": ...}."""
    tmp = tmp_path_factory.mktemp("recipes")
    coulomb, rigid, law = tmp / "coulomb_test.py", tmp / "rigid_test.py", tmp / "viscous_test.py"
    case, bad = tmp / "case.yaml", tmp / "bad"
    coulomb.write_text(COULOMB_LAW)
    rigid.write_text(RIGID_MODEL)
    law.write_text(VISCOUS_LAW)
    case.write_text(_case_text(**{KEY: "475.0"}))
    bad.mkdir()
    (bad / "above.yaml").write_text(_case_text(**{KEY: "2.0e+5"}))
    (bad / "below.yaml").write_text(_case_text(**{KEY: "-3.0"}))
    (bad / "misspelt.yaml").write_text(_case_text(viscous_test_dampng_nm_s_rad="475.0"))
    (bad / "integer.yaml").write_text(_case_text(**{KEY: "475"}))
    proc = subprocess.run([sys.executable, "-c", RUN, str(coulomb), str(rigid), str(law),
                           str(case), str(bad), str(tmp / "written.yaml")],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.splitlines()[-1])


def test_a_law_and_a_model_added_by_the_recipes_run_through_simulate(recipes):
    """The test-only Coulomb law on the test-only rigid model: above the static limit the
    body breaks free at once and approaches ``w = (T_rt - T_c) / C`` with the time constant
    ``J / C`` (analytic); below it, it never moves. The same law runs in the built-in
    lumped and multi_section kernels, whose torsional swings centre on the same speed. The
    model's second drive input and its extra output are read as the contract says; the
    observer refuses it (it declares no wave inversion) in one line."""
    out = recipes["models"]
    case = load_case("case2")
    inertia = case.drive_inertia_kg_m2 + case.pipe_inertia_kg_m2 + case.bha_inertia_kg_m2
    damping = case.drive_damping_nm_s_rad + case.bha_damping_nm_s_rad
    w_inf = (12000.0 - case.coulomb_friction_torque_nm) / damping
    t, w = (np.array(v) for v in out["rigid_test"])
    exact = w_inf * (1.0 - np.exp(-t * damping / inertia))
    assert np.abs(w - exact).max() < 1e-6 * w_inf
    assert out["below"] == 0.0
    t, w, energy = out["second"]                 # 12 kN m plus 1 kN m on the second input
    w_2 = (13000.0 - case.coulomb_friction_torque_nm) / damping
    assert w == pytest.approx(w_2 * (1.0 - np.exp(-t * damping / inertia)), rel=1e-6)
    assert energy == pytest.approx(0.5 * inertia * w ** 2, rel=1e-12)
    for name in ("lumped", "multi_section"):          # torsional swings about w_inf decay
        t, w = (np.array(v) for v in out[name])
        assert w[t >= 30.0].mean() == pytest.approx(w_inf, rel=5e-3), name
    # the observer and the reconstructed start ask the contract, not the name: a model that
    # declares no inversion is refused in one line naming what it lacks
    assert "\n" not in out["observer"] and "rigid_test" in out["observer"] and \
        "inversion" in out["observer"]
    assert "rigid_test" not in out["starts"] and "distributed" in out["starts"]


def test_a_law_registered_by_the_recipe_brings_its_own_case_key(recipes):
    out = recipes["keys"]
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
