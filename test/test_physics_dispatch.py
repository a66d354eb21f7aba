"""The model dispatch's per-law copies of a step give the step's own results, bit for bit.

A model that declares its ``law_offset`` steps through one copy of its step per bit-rock
law (:func:`drill_twin.physics.registry_dispatch.specialised`), compiled against a view of
the law package whose dispatch has that law alone. The copies must be the same code: here
every registered model under every registered law runs a stick-slip start through the
dispatch (``Plant.step``) and through the model's own step called directly (the general law
dispatch), and the states must be equal to the bit.
"""

import types

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.compiled import HAVE_NUMBA
from drill_twin.physics import Plant
import drill_twin.physics.laws as laws
from drill_twin.physics.models import MODELS, lumped
from drill_twin.physics.registry_dispatch import specialised

STEPS = 3000          # 3 s at 1 ms, from sliding at 60 rpm under a torque that slows it


def _case(law):
    return load_case("case2").with_changes(bit_rock_law=law)


@pytest.mark.parametrize("law", list(laws.LAWS))
@pytest.mark.parametrize("name", list(MODELS))
def test_the_dispatch_steps_as_the_models_own_step(name, law):
    case = _case(law)
    speed = 60.0 / 60.0 * 2.0 * np.pi
    torque = laws.steady_torque_nm(case, speed)
    through_dispatch, direct = Plant(case, name, 1e-3), Plant(case, name, 1e-3)
    for plant in (through_dispatch, direct):
        plant.start_steady(speed, torque)
    torque *= 0.8
    through_dispatch.step(torque, STEPS)
    step = MODELS[name].step
    direct.inputs[0] = torque
    speeds = []
    for _ in range(STEPS):
        step(direct.state, direct.history, direct.params, direct.inputs, 1e-3)
        speeds.append(direct.state[MODELS[name].layout.bit_speed_rad_s])
    assert np.array_equal(through_dispatch.state, direct.state, equal_nan=True)
    assert np.array_equal(through_dispatch.history, direct.history, equal_nan=True)
    assert min(speeds) < 0.9 * speed < max(speeds)     # the bit slid, and slowed


@pytest.mark.skipif(not HAVE_NUMBA, reason="the copies are Numba's")
def test_specialised_copies_only_what_reaches_the_replaced_global():
    view = laws.single_law(0)
    memo = {}
    copy = specialised(lumped.lumped_step, {id(laws): view}, memo)
    assert copy is not lumped.lumped_step
    assert copy.py_func.__globals__["laws"] is view
    # a helper that calls the law is copied, one that does not is shared
    rates = copy.py_func.__globals__["torsional_rates"]
    assert rates is not lumped.torsional_rates and rates.py_func.__globals__["laws"] is view
    assert copy.py_func.__globals__["pipe_torque"] is lumped.pipe_torque
    assert specialised(lumped.pipe_torque, {id(laws): view}, {}) is lumped.pipe_torque
    # the original is untouched
    assert lumped.lumped_step.py_func.__globals__["laws"] is laws
    assert isinstance(view, types.ModuleType) and view.LAWS is laws.LAWS
