"""The model and bit-rock-law contracts, checked over their registries.

Every registered model and law is held to what its contract promises (docs/model.md, Code
layout): a steady state the step keeps, a live remap that keeps the motion, the law's slope
and steady torque against its own compiled torque. The recipes "how to add a model" and "how
to add a bit-rock law" are followed in a fresh interpreter in ``test_recipes.py``.
"""

import ast
import dataclasses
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
