"""Drilling ahead in a scenario with axial dynamics (docs/scenarios.md): the rate of
penetration is the cutting law's output, so a rate_of_penetration_m_h event is refused with
the reason, and the multi_section string grows by the bit's own deepest advance before each
period (PeriodDriver, the offline run's and the simulator node's), a pick-up keeping it."""

import math

import numpy as np
import pytest

from drill_twin.physics import Plant
from drill_twin.scenario import ScenarioError, load_scenario
from drill_twin.scenario.driver import GROWTH_STEP_M, PeriodDriver
from drill_twin.scenario.offline import run_scenario

SCENARIO = """\
case: case5_axial_torsional_2000m
case_overrides: {{string_axial_damping_n_s_m2: 20.0, string_damping_nm_s_rad_m: 0.05}}
model: {model}
duration_s: 8.0
speed_setpoint_rpm: 60.0
controller: {{law: pi, control_period_s: 0.01}}
events:
  - {{at_s: 0.0, set: {{block_speed_m_s: 0.08}}}}
  - {{at_s: 3.0, set: {{block_speed_m_s: 0.02}}}}
  - {{at_s: 5.0, hoist: pick_up, distance_m: 0.01, speed_m_s: 0.4}}
  - {{at_s: 6.5, hoist: tag_bottom, speed_m_s: 0.2}}
{extra}"""
DT_S = 1e-3


def _write(tmp_path, model="multi_section", extra=""):
    path = tmp_path / "grow.yaml"
    path.write_text(SCENARIO.format(model=model, extra=extra))
    return path


@pytest.mark.parametrize("model", ["multi_section", "lumped_axial"])
def test_a_rate_of_penetration_event_with_axial_dynamics_is_refused(tmp_path, model):
    path = _write(tmp_path, model, "  - {at_s: 7.0, set: {rate_of_penetration_m_h: 30.0}}\n")
    with pytest.raises(ScenarioError, match="rate_of_penetration_m_h is an output with axial "
                                            "dynamics.*cutting law"):
        load_scenario(path).timeline(model=model, dt_s=DT_S)


def test_the_string_grows_by_the_bit_s_deepest_advance(tmp_path):
    """Before each period the pipe length (and the top section) is the initial one plus the
    deepest bit depth of the period starts so far, read independently here; it grows while
    drilling, holds through the pick-up, and the plant's string has it."""
    sc = load_scenario(_write(tmp_path))
    tl = sc.timeline(model="multi_section", dt_s=DT_S)
    plant = Plant(tl.initial_case, "multi_section", DT_S, drive="table_speed")
    driver = PeriodDriver(tl, plant)
    assert driver.grows
    every = int(round(tl.control_period_s / DT_S))
    l0, deepest, lengths, depths = tl.initial_case.pipe_length_m, 0.0, [], []
    length = l0
    for k in range(tl.n_periods):
        depth = plant.bit_travel_m
        deepest = max(deepest, depth)
        if l0 + deepest >= length + GROWTH_STEP_M:
            length = l0 + deepest
        driver.apply(k)
        assert plant.case.pipe_length_m == length == driver.pipe_length_m
        assert plant.case.sections[0].length_m == pytest.approx(length, abs=1e-9)
        assert 0.0 <= l0 + deepest - length < GROWTH_STEP_M
        lengths.append(plant.case.pipe_length_m)
        depths.append(depth)
        plant.step_table_speed(min(2.0 * math.pi, 2.0 * math.pi * (k + 1) * 0.01 / 2.0),
                               every)
    lengths, depths = np.array(lengths), np.array(depths)
    picked = [k for k, what in driver.hoist_log if what == "off bottom"][0]
    assert lengths[picked] - l0 > 2 * GROWTH_STEP_M     # drilled ahead by the law
    assert len(set(lengths)) >= 3                       # in steps
    assert depths[picked + 20] < depths[:picked].max()  # the bit lifted ...
    assert lengths[picked + 20] == lengths[picked]      # ... the string kept its length
    assert np.all(np.diff(lengths) >= 0.0)
    assert plant.weight_on_bit_n > 0.0                  # drilling again after the tag


def test_the_offline_run_grows_the_string_and_stays_deterministic(tmp_path):
    """The offline run (period by period while the string grows) drills ahead, repeats
    itself bit for bit, and its trace gives the pipe length and bit depth as run."""
    path = _write(tmp_path)
    a = run_scenario(path, output_dt_s=0.01)
    b = run_scenario(path, output_dt_s=0.01)
    np.testing.assert_array_equal(a.bit_speed_rad_s, b.bit_speed_rad_s)
    np.testing.assert_array_equal(a.extras["weight_on_bit_n"], b.extras["weight_on_bit_n"])
    assert a.extras["weight_on_bit_n"][-50:].mean() > 1e4          # on bottom again
    l0, depth0 = a.case.pipe_length_m, a.scenario.timeline.initial_bit_depth_m
    length = a.scenario.series("pipe_length_m", a.time_s)
    assert length[0] == l0 and length[-1] > l0 + 2 * GROWTH_STEP_M
    assert np.all(np.diff(length) >= 0.0)
    np.testing.assert_array_equal(a.scenario.series("bit_depth_m", a.time_s),
                                  depth0 + (length - l0))


def test_lumped_axial_keeps_its_string(tmp_path):
    sc = load_scenario(_write(tmp_path, "lumped_axial"))
    tl = sc.timeline(model="lumped_axial", dt_s=DT_S)
    plant = Plant(tl.initial_case, "lumped_axial", DT_S)
    assert not PeriodDriver(tl, plant).grows


def test_the_lockstep_rig_grows_the_string_as_offline_bit_for_bit(tmp_path):
    """The simulator node's driver is the offline run's: the rig repeats the growing run."""
    from drill_twin.rig import RigConfig, run_rig

    cfg = RigConfig.from_scenario(_write(tmp_path), controller="pi", command_timeout_s=10.0)
    rig = run_rig(cfg)
    off = run_scenario(cfg.scenario, controller=cfg.offline_controller(cfg.check()),
                       dt_s=cfg.dt_s, output_dt_s=1.0 / cfg.publish_rate_hz)
    assert len(rig.time_s) == len(off.time_s)
    for name in ("bit_angle_rad", "bit_speed_rad_s", "surface_torque_nm"):
        np.testing.assert_array_equal(getattr(rig, name), getattr(off, name), err_msg=name)
    for name in ("bit_axial_velocity_m_s", "hook_load_n", "weight_on_bit_n"):
        np.testing.assert_array_equal(rig.extras[name], off.extras[name], err_msg=name)
