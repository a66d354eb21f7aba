"""The model and bit-rock-law contracts, checked over their registries.

Every registered model and law is held to what its contract promises (docs/model.md, Code
layout): a steady state the step keeps, a live remap that keeps the motion, the law's slope
and steady torque against its own compiled torque. The recipes "how to add a model" and "how
to add a bit-rock law" are followed in a fresh interpreter: a test-only law and a test-only
model, registered by the documented route and run through ``simulate()``, against the
analytic solution.
"""

import ast
import dataclasses
import json
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.physics import Plant, simulate
import drill_twin.physics.laws as laws
from drill_twin.physics.models import MODELS, Model, model_named, register_model
from drill_twin.physics.models.contract import StateLayout

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "drill_twin"
PHYSICS = PACKAGE / "physics"


@pytest.mark.parametrize("name", list(MODELS))
def test_every_model_provides_the_contract(name):
    model = model_named(name)
    assert isinstance(model, Model) and model.name == name
    assert isinstance(model.layout, StateLayout) and model.n_inputs >= 1
    case = load_case("case2")
    plant = Plant(case, name, 1e-3)
    assert max(model.layout[:5]) < plant.state.size and plant.inputs.size == model.n_inputs
    assert plant.params[-1] == 0.0                        # the drive code, last
    assert plant.bit_stuck and plant.table_speed_rad_s == plant.bit_speed_rad_s == 0.0


def test_the_registry_holds_every_model_module():
    """A module of physics/models that exports a MODEL is in the registry."""
    exported = set()
    for path in (PHYSICS / "models").glob("*.py"):
        tree = ast.parse(path.read_text())
        if any(isinstance(n, ast.Assign) and any(getattr(t, "id", "") == "MODEL"
                                                 for t in n.targets) for n in tree.body):
            exported.add(path.stem)
    assert exported == {"lumped", "distributed", "multi_section", "lumped_axial"}
    assert set(MODELS) == exported


def _outside_models():
    for path in PACKAGE.rglob("*.py"):
        if path.parent != PHYSICS / "models":
            yield path, ast.parse(path.read_text())


def _strings(nodes):
    """The string constants in ``nodes`` (and in the tuples, lists and sets among them)."""
    for node in nodes:
        for sub in ast.walk(node):
            if isinstance(sub, ast.Constant) and isinstance(sub.value, str):
                yield sub.value


def test_nothing_outside_models_branches_on_a_model_name():
    """``model == "lumped"``, ``model in ("distributed", ...)`` and the like, anywhere in the
    package: only physics/models knows the names (the rest asks the model's contract)."""
    names = set(MODELS)
    found = []
    for path, tree in _outside_models():
        for node in ast.walk(tree):
            if isinstance(node, ast.Compare) and \
                    names & set(_strings([node.left, *node.comparators])):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not found, found


def test_nothing_outside_models_imports_one_model():
    """No module outside physics/models imports a model's own module (its constants, its
    kernel): a model is reached through the registry and its contract. The sub-lines layout
    (multi_section_lines), which the ``sub_lines`` inversion reads, is a structure module,
    not a model."""
    models = {f"drill_twin.physics.models.{name}" for name in MODELS}
    found = []
    for path, tree in _outside_models():
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module:
                targets = {node.module} | {f"{node.module}.{a.name}" for a in node.names}
            elif isinstance(node, ast.Import):
                targets = {a.name for a in node.names}
            else:
                continue
            if targets & models:
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not found, found


@pytest.mark.parametrize("name", list(MODELS))
@pytest.mark.parametrize("speed_rad_s", [5.0, 0.0])
def test_the_steady_state_is_one_the_step_keeps(name, speed_rad_s):
    """``steady(speed, T)`` with T the surface pipe torque of smooth rotation under the table
    torque ``T_rt = (C_ms + C_eb) w + T_cb(w)``: the step under T_rt keeps it (at rest: a
    held torque below the static limit keeps the bit stuck)."""
    case = load_case("case2")
    if speed_rad_s:
        table = (case.drive_damping_nm_s_rad + case.bha_damping_nm_s_rad) * speed_rad_s \
            + laws.steady_torque_nm(case, speed_rad_s)
    else:
        table = 0.5 * case.static_friction_torque_nm
    plant = Plant(case, name, 1e-3)
    plant.start_steady(speed_rad_s, table - case.drive_damping_nm_s_rad * speed_rad_s)
    plant.step(table, 3000)
    assert plant.table_speed_rad_s == pytest.approx(speed_rad_s, abs=1e-9)
    assert plant.bit_speed_rad_s == pytest.approx(speed_rad_s, abs=1e-9)
    assert plant.bit_stuck == (speed_rad_s == 0.0)
    surface, _ = plant.torques_nm()
    assert surface == pytest.approx(table - case.drive_damping_nm_s_rad * speed_rad_s,
                                    rel=1e-9)


@pytest.mark.parametrize("name", list(MODELS))
def test_a_live_remap_keeps_the_motion(name):
    """The same case changes nothing; a new WOB keeps the speeds and the surface torque."""
    case = load_case("case2")
    plant = Plant(case, name, 1e-3)
    plant.step(11000.0, 4000)
    before = plant.state.copy(), plant.torques_nm()
    plant.set_case(case)
    assert np.array_equal(plant.state, before[0])
    plant.set_case(case.with_changes(weight_on_bit_n=90000.0))
    assert plant.table_speed_rad_s == before[0][plant.layout.table_speed_rad_s]
    assert plant.bit_speed_rad_s == before[0][plant.layout.bit_speed_rad_s]
    assert plant.torques_nm()[0] == pytest.approx(before[1][0], rel=1e-12)


@pytest.mark.parametrize("law", list(laws.LAWS))
def test_every_law_provides_the_contract(law):
    from drill_twin.case.schema import LIVE_KEYS, keys_by_name

    module = laws.LAWS[law]
    assert all(hasattr(module, name) for name in laws.PROVIDES)
    own = {key.name for key in module.CASE_KEYS}        # its own keys are case keys
    assert module.NAME == law and all(keys_by_name()[k.name] == k for k in module.CASE_KEYS)
    assert set(getattr(module, "LIVE_KEYS", ())) <= set(LIVE_KEYS) | own
    case = load_case("case2").with_changes(bit_rock_law=law)
    block = laws.law_block(case, 6, model_named("lumped").layout)
    assert block.size == laws.LAW_SLOTS + module.N_PARAMS and block[1] == 6.0
    speeds = np.linspace(0.0, 20.0, 20001)
    x = np.zeros(6)
    compiled = np.array([module.torque(block, 0, x, w) for w in speeds])
    steady = np.array([laws.steady_torque_nm(case, w) for w in speeds])
    assert np.array_equal(compiled, steady)
    # the declared steepest slope bounds the torque's fall and is reached (within the grid)
    fall = -np.diff(compiled) / np.diff(speeds)
    assert fall.max() <= laws.steepest_slope_nm_s_rad(case) * (1 + 1e-9)
    assert fall.max() >= 0.99 * laws.steepest_slope_nm_s_rad(case)


def test_an_unknown_law_is_a_one_line_case_error():
    from drill_twin.case import CaseError

    case = load_case("case2").with_changes(bit_rock_law="nope")
    with pytest.raises(CaseError, match="bit_rock_law must be one of stribeck, rgd, got .nope."):
        simulate(case, model="lumped", table_torque_nm=9000.0, duration_s=1.0)


# --- the recipes, followed in a fresh interpreter (the kernels bind the registries when they
# --- first compile, so a law or model from outside the package registers before any run)
TEST_LAW = '''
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

TEST_MODEL = '''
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

RUN = '''
import importlib.util, json, sys
import numpy as np

def load(name, path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module

from drill_twin.physics.laws import register_law
from drill_twin.physics.models import register_model
register_law(load("coulomb_test", sys.argv[1]))
register_model(load("rigid_test", sys.argv[2]).MODEL)

from drill_twin.physics import load_case, simulate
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
print(json.dumps(out))
'''


def test_a_law_and_a_model_added_by_the_recipes_run_through_simulate(tmp_path):
    """The test-only Coulomb law on the test-only rigid model: above the static limit the
    body breaks free at once and approaches ``w = (T_rt - T_c) / C`` with the time constant
    ``J / C`` (analytic); below it, it never moves. The same law runs in the built-in
    lumped and multi_section kernels, whose torsional swings centre on the same speed. The
    model's second drive input and its extra output are read as the contract says; the
    observer refuses it (it declares no wave inversion) in one line."""
    law, model = tmp_path / "coulomb_test.py", tmp_path / "rigid_test.py"
    law.write_text(TEST_LAW)
    model.write_text(TEST_MODEL)
    proc = subprocess.run([sys.executable, "-c", RUN, str(law), str(model)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.splitlines()[-1])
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


def test_a_law_or_model_registered_after_the_first_run_is_refused():
    """The compiled loops bound the registries when they compiled (or loaded from disk): a
    late entry would be missing from them, so it is refused, not silently ignored."""
    simulate(load_case("case2"), model="lumped", table_torque_nm=9000.0, duration_s=0.1)
    late = types.ModuleType("late_law")
    for name in laws.PROVIDES:
        setattr(late, name, getattr(laws.LAWS["stribeck"], name))
    late.NAME = "late_law"
    with pytest.raises(RuntimeError, match="before the first run"):
        laws.register_law(late)
    assert "late_law" not in laws.LAWS
    with pytest.raises(RuntimeError, match="before the first run"):
        register_model(dataclasses.replace(model_named("lumped"), name="late_model"))
    assert "late_model" not in MODELS
