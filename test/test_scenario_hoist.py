"""Scenario hoist events: set/ramp the block speed, pick up off bottom, tag bottom.

Offline: each hoist action ends at the first period whose starting state meets its
condition (read back from the run's own axial outputs), the block stops after a pick-up and
drills on after a tag; the lockstep rig repeats the run bit for bit; the YAML's mistakes are
one-line errors naming the event."""

import numpy as np
import pytest

from drill_twin.rig import RigConfig, run_rig
from drill_twin.scenario import ScenarioError, load_scenario
from drill_twin.scenario.offline import run_scenario

HOIST = """\
case: case5_axial_torsional_2000m
case_overrides: {{string_axial_damping_n_s_m2: 40.0}}   # a string that settles in ~1 s
model: lumped_axial
duration_s: {duration}
speed_setpoint_rpm: 60.0
controller: {{law: pi}}
events:
  - {{at_s: 1.0, ramp: {{block_speed_m_s: 0.012}}, over_s: 1.0}}
  - {{at_s: 3.0, hoist: pick_up, distance_m: 0.05, speed_m_s: 0.1}}
  - {{at_s: 6.0, hoist: tag_bottom, speed_m_s: 0.02}}
"""
PERIOD_S = 0.01


def _write(tmp_path, text, name="hoist"):
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


def test_pick_up_and_tag_bottom_end_on_the_state_a_driller_watches(tmp_path):
    res = run_scenario(_write(tmp_path, HOIST.format(duration=15.0)), output_dt_s=PERIOD_S)
    case = res.case
    log = dict((what, k) for k, what in res.scenario.hoist_log)
    assert list(log) == ["pick_up", "off bottom", "tag_bottom", "on bottom"]
    assert log["pick_up"] == 300 and log["tag_bottom"] == 600
    wob = res.extras["weight_on_bit_n"]
    clearance = -res.extras["depth_of_cut_m"] / case.bit_blade_count
    # the first period start after the pick-up began with the bit 5 cm clear
    off = log["pick_up"] + 1 + int(np.argmax(clearance[log["pick_up"] + 1:] >= 0.05))
    assert log["off bottom"] == off and np.all(wob[off:log["tag_bottom"]] == 0.0)
    assert clearance[off] < 0.05 + 0.1 * PERIOD_S * 1.5      # stopped within a period
    # the block held: the bit comes to rest off bottom (the string's axial ringing damped)
    v = res.extras["bit_axial_velocity_m_s"]
    assert v[log["pick_up"] + 80] < -0.05           # going up
    assert np.abs(v[log["tag_bottom"] - 50:log["tag_bottom"]]).max() < 0.05 * 0.1   # settling
    on = log["tag_bottom"] + 1 + int(np.argmax(wob[log["tag_bottom"] + 1:] > 0.0))
    assert log["on bottom"] == on and wob[on - 1] == 0.0
    assert np.all(wob[-100:] > 0.0)                         # drilling on
    header = res.to_csv(tmp_path / "run.csv").read_text().splitlines()[0].split(",")
    assert header[-4:] == ["bit_axial_velocity_m_s", "weight_on_bit_n", "hook_load_n",
                           "depth_of_cut_m"]
    # the ramp to 0.012 m/s over 1 to 2 s, read at each period's midpoint (1.505 s)
    v0 = case.block_speed_m_s
    assert res.scenario.series("block_speed_m_s", [0.5, 1.5, 2.5]).tolist() == \
        pytest.approx([v0, v0 + (0.012 - v0) * 0.505, 0.012], rel=1e-12)


@pytest.mark.parametrize("processes", [False, True], ids=["one_process", "processes"])
def test_the_lockstep_rig_repeats_the_hoist_scenario_bit_for_bit(tmp_path, processes):
    cfg = RigConfig.from_scenario(_write(tmp_path, HOIST.format(duration=12.0)),
                                  controller="pi", processes=processes,
                                  command_timeout_s=10.0)
    rig = run_rig(cfg)
    off = run_scenario(cfg.scenario, controller=cfg.offline_controller(cfg.check()),
                       dt_s=cfg.dt_s, output_dt_s=1.0 / cfg.publish_rate_hz)
    assert len(rig.time_s) == len(off.time_s) == 1201
    for name in ("table_angle_rad", "bit_angle_rad", "table_speed_rad_s", "bit_speed_rad_s",
                 "surface_torque_nm", "bit_torque_nm"):
        np.testing.assert_array_equal(getattr(rig, name), getattr(off, name), err_msg=name)
    assert [w for _, w in off.scenario.hoist_log] == ["pick_up", "off bottom", "tag_bottom",
                                                      "on bottom"]
    for name in ("bit_axial_velocity_m_s", "hook_load_n", "weight_on_bit_n"):
        np.testing.assert_array_equal(rig.extras[name], off.extras[name], err_msg=name)


BASE = """\
case: {case}
model: {model}
duration_s: 10.0
speed_setpoint_rpm: 60.0
controller: {{law: pi}}
events:
{events}
"""
AXIAL = dict(case="case5_axial_torsional_2000m", model="lumped_axial")


@pytest.mark.parametrize("run,events,message", [
    (AXIAL, "  - {at_s: 1.0, hoist: pick_up}",
     "hoist.yaml:7: events[0]: missing key 'distance_m'"),
    (AXIAL, "  - {at_s: 1.0, hoist: lift, distance_m: 1.0}",
     "events[0].hoist: must be one of pick_up, tag_bottom, got 'lift'"),
    (AXIAL, "  - {at_s: 1.0, hoist: tag_bottom, distance_m: 1.0}",
     "tag_bottom lowers until the bit touches: it takes no distance_m"),
    (AXIAL, "  - {at_s: 1.0, hoist: tag_bottom}", "tag_bottom follows a pick_up"),
    (AXIAL, "  - {at_s: 1.0, hoist: pick_up, distance_m: 0.1}\n"
            "  - {at_s: 2.0, hoist: pick_up, distance_m: 0.1}", "already picked up"),
    (AXIAL, "  - {at_s: 1.0, hoist: pick_up, distance_m: 0.1}\n"
            "  - {at_s: 2.0, set: {block_speed_m_s: 0.01}}",
     "events[1]: block_speed_m_s cannot change while the string is picked up"),
    (AXIAL, "  - {at_s: 1.0, ramp: {block_speed_m_s: 0.01}, over_s: 2.0}\n"
            "  - {at_s: 2.0, hoist: pick_up, distance_m: 0.1}",
     "block_speed_m_s is still ramping"),
    (AXIAL, "  - {at_s: 1.0, hoist: pick_up, distance_m: 0.1, speed_m_s: -0.1}",
     "speed_m_s: must be in (0, 1] [m/s], got -0.1"),
    (AXIAL, "  - {at_s: 1.0, set: {block_speed_m_s: 2.0}}",
     "block_speed_m_s: must be in [-1, 1] [m/s], got 2"),
    (AXIAL, "  - {at_s: 1.0, set: {block_speed_m_s: 0.01}, speed_m_s: 0.1}",
     "speed_m_s applies to hoist events only"),
    (AXIAL, "  - {at_s: 1.0, bit: off_bottom}", "use hoist: pick_up"),
    (dict(case="case2", model="lumped"), "  - {at_s: 1.0, hoist: pick_up, distance_m: 0.1}",
     "hoist: pick_up needs axial dynamics"),
    (dict(case="case2", model="lumped_axial"), "  - {at_s: 1.0, set: {block_speed_m_s: 0.01}}",
     "block_speed_m_s needs axial dynamics"),
])
def test_hoist_events_that_make_no_sense_are_one_line_errors(tmp_path, run, events, message):
    path = _write(tmp_path, BASE.format(events=events, **run))
    with pytest.raises(ScenarioError) as err:
        load_scenario(path).timeline()
    text = str(err.value)
    assert message in text and "\n" not in text and path.name in text
