"""The hoist as the second drive input: ``Plant.step(..., hoist_speed_m_s=)``, the axial
outputs as properties, ``simulate(hoist_speed_m_s=)`` and the offline loop's hoist series.

Held at the case's block speed, the hoist changes nothing, bit for bit; a hoist command is the
same arithmetic as the live block-speed change it replaces; the live plant and the offline
loop run one step with the same hoist program; a run without axial dynamics says so."""

import math

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.physics import Plant, simulate
import drill_twin.physics.dispatch as dispatch
from drill_twin.physics.models import lumped_axial
from drill_twin.physics.models.contract import AXIAL_OUTPUTS

CASE5 = "case5_axial_torsional_2000m"
TORQUE_NM = 10520.0
SIGNALS = ("table_speed_rad_s", "bit_speed_rad_s", "bit_torque_nm", "surface_torque_nm",
           "bit_angle_rad")


def _same(a, b):
    for col in SIGNALS:
        assert np.array_equal(getattr(a, col), getattr(b, col)), col
    assert a.extras.keys() == b.extras.keys()
    for name in a.extras:
        assert np.array_equal(a.extras[name], b.extras[name]), name


def test_the_hoist_held_at_the_case_s_block_speed_changes_nothing_bit_for_bit():
    """None, the case's number and a function returning it give one run; and a step that
    reads only u[0] (the block speed from the case, as before the hoist was an input) is the
    plant's step with the hoist at the block speed."""
    case = load_case(CASE5)
    v0 = case.block_speed_m_s
    runs = [simulate(case, model="lumped_axial", table_torque_nm=TORQUE_NM, duration_s=6.0,
                     output_dt_s=0.01, hoist_speed_m_s=h)
            for h in (None, v0, lambda t: np.full_like(t, v0))]
    assert runs[0].extras["weight_on_bit_n"].max() > 0.0          # it drills
    for other in runs[1:]:
        _same(runs[0], other)
    plant = Plant(case, "lumped_axial", 1e-3)
    assert plant.axial and plant.hoist_speed_m_s == v0 and plant.inputs.size == 2
    x, hist = plant.state.copy(), plant.history.copy()
    dispatch.plant_steps(plant.model_id, x, hist, plant.params, np.array([TORQUE_NM]), 1e-3,
                         4000)
    plant.step(TORQUE_NM, 4000)
    assert np.array_equal(x, plant.state) and np.array_equal(hist, plant.history)


def test_a_hoist_command_is_the_live_block_speed_change_bit_for_bit():
    """Picking up at 0.2 m/s by a hoist command and by a live case change of
    block_speed_m_s (which sets the hoist) run the same arithmetic; the command is held."""
    case = load_case(CASE5)
    a = Plant(case, "lumped_axial", 1e-3, drive="table_speed")
    b = Plant(case, "lumped_axial", 1e-3, drive="table_speed")
    for p in (a, b):
        p.step_table_speed(2.0 * math.pi, 3000)
    a.set_case(case.with_changes(block_speed_m_s=-0.2))
    b.step_table_speed(2.0 * math.pi, 1, hoist_speed_m_s=-0.2)
    a.step_table_speed(2.0 * math.pi, 1)
    a.step_table_speed(2.0 * math.pi, 2999)
    b.step_table_speed(2.0 * math.pi, 2999)         # None: held
    assert a.hoist_speed_m_s == b.hoist_speed_m_s == -0.2
    assert np.array_equal(a.state, b.state) and np.array_equal(a.history, b.history)
    assert b.weight_on_bit_n == 0.0 and b.depth_of_cut_m < 0.0      # off bottom
    assert b.bit_axial_velocity_m_s < 0.0


def test_the_live_plant_and_simulate_run_one_hoist_program():
    """A lowering-and-picking-up program of the block speed: simulate() samples it at the
    middle of each step like the table torque, Plant.step given the same samples lands on
    the same numbers; the bit's travel is the hoist's plus the change of stretch, to
    round-off (de/dt = V - V_0 with the samples given)."""
    case = load_case(CASE5)

    def hoist(t):
        return -0.3 * np.sin(0.7 * np.asarray(t, dtype=float)) + case.block_speed_m_s

    n, every = 8000, 10
    res = simulate(case, model="lumped_axial", table_torque_nm=TORQUE_NM, duration_s=n * 1e-3,
                   output_dt_s=every * 1e-3, hoist_speed_m_s=hoist)
    plant = Plant(case, "lumped_axial", 1e-3)
    u0, el0 = plant.state[lumped_axial.U], plant.state[lumped_axial.EL]
    travel = 0.0
    for k in range(n):
        if k % every == 0:
            row = k // every
            assert res.bit_speed_rad_s[row] == plant.bit_speed_rad_s
            for name in AXIAL_OUTPUTS:
                assert res.extras[name][row] == getattr(plant, name), (k, name)
        v = float(hoist((k + 0.5) * 1e-3))
        plant.step(TORQUE_NM, hoist_speed_m_s=v)
        travel += v * 1e-3
    assert res.extras["hook_load_n"][-1] == plant.hook_load_n
    moved = plant.state[lumped_axial.U] - u0 - (plant.state[lumped_axial.EL] - el0)
    assert moved == pytest.approx(travel, rel=1e-12, abs=1e-15)
    assert np.ptp(res.extras["bit_axial_velocity_m_s"]) > 0.0


def test_the_axial_properties_are_the_model_s_extra_outputs():
    plant = Plant(load_case(CASE5), "lumped_axial", 1e-3)
    plant.step(TORQUE_NM, 5000)
    extra = plant.extra_outputs()
    assert [getattr(plant, name) for name in AXIAL_OUTPUTS] == [extra[n] for n in AXIAL_OUTPUTS]
    assert plant.weight_on_bit_n > 0.0 and plant.hook_load_n > 0.0
    twin = plant.copy()
    twin.step(TORQUE_NM, 10, hoist_speed_m_s=0.0)
    assert plant.hoist_speed_m_s == load_case(CASE5).block_speed_m_s    # copies own inputs


@pytest.mark.parametrize("case,model", [("case2", "lumped"), ("case2", "lumped_axial"),
                                        ("case4", "multi_section")])
def test_without_axial_dynamics_the_hoist_and_the_axial_outputs_are_a_clear_error(case,
                                                                                   model):
    plant = Plant(load_case(case), model, 1e-3)
    assert not plant.axial
    for name in ("hoist_speed_m_s", *AXIAL_OUTPUTS):
        with pytest.raises(ValueError, match=f"{name} needs axial dynamics: the {model} model"):
            getattr(plant, name)
    with pytest.raises(ValueError, match="a hoist speed needs axial dynamics"):
        plant.step(1000.0, hoist_speed_m_s=0.01)
    assert plant.steps == 0
    with pytest.raises(ValueError, match="hoist_speed_m_s needs axial dynamics"):
        simulate(load_case(case), model=model, table_torque_nm=1000.0, duration_s=0.01,
                 hoist_speed_m_s=0.01)


def test_a_bad_hoist_speed_is_refused_before_anything_moves():
    case = load_case(CASE5)
    plant = Plant(case, "lumped_axial", 1e-3)
    for bad in (math.nan, math.inf, "fast"):
        with pytest.raises(ValueError, match="hoist_speed_m_s must be a finite number of m/s"):
            plant.step(TORQUE_NM, hoist_speed_m_s=bad)
    assert plant.steps == 0 and plant.hoist_speed_m_s == case.block_speed_m_s
    with pytest.raises(ValueError, match="hoist_speed_m_s produced a non-finite value"):
        simulate(case, model="lumped_axial", table_torque_nm=TORQUE_NM, duration_s=0.01,
                 hoist_speed_m_s=lambda t: np.full_like(t, np.nan))
    with pytest.raises(ValueError, match="hoist_speed_m_s must be a number of m/s"):
        simulate(case, model="lumped_axial", table_torque_nm=TORQUE_NM, duration_s=0.01,
                 hoist_speed_m_s="fast")
