"""Every bad scenario file gets one clear ScenarioError, before anything runs, that names the
file's line and the key (issue 9: unknown key, events out of order, an event after the end, a
value out of range, a key that cannot change live, and the rest of the format's rules).

Each test edits a valid scenario text as a user would and finds the expected line by
searching the edited text, so the line numbers are not hard-coded.
"""

import pytest

from drill_twin.scenario import ScenarioError, load_scenario, parse_scenario

BASE = """\
name: base
case: case2
model: distributed
duration_s: 60.0
speed_setpoint_rpm: 60.0
controller:
  law: pi
  control_period_s: 0.01
events:
  - at_s: 10.0
    set: {weight_on_bit_n: 100000.0}
  - at_s: 20.0
    ramp: {speed_setpoint_rpm: 40.0}
    over_s: 10.0
  - at_s: 40.0
    bit: off_bottom
  - at_s: 50.0
    bit: on_bottom
"""


def line_of(text, needle, nth=0):
    hits = [i + 1 for i, line in enumerate(text.splitlines()) if needle in line]
    assert len(hits) > nth, needle
    return hits[nth]


def error(text, source="bad.yaml"):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(text, source=source)
    msg = str(info.value)
    assert "\n" not in msg, "the error must fit on one line"
    return msg


def test_the_base_text_loads():
    sc = parse_scenario(BASE)
    assert sc.name == "base" and len(sc.events) == 4


def test_unknown_top_level_key_with_suggestion():
    text = BASE.replace("duration_s:", "duraton_s:")
    msg = error(text)
    assert msg.startswith(f"bad.yaml:{line_of(text, 'duraton_s')}: duraton_s: ")
    assert "unknown key 'duraton_s' (did you mean 'duration_s'?)" in msg


def test_unknown_event_quantity_with_suggestion():
    text = BASE.replace("{weight_on_bit_n:", "{wieght_on_bit_n:")
    msg = error(text)
    assert f":{line_of(text, 'wieght_on_bit_n')}: events[0].set.wieght_on_bit_n:" in msg
    assert "did you mean 'weight_on_bit_n'" in msg


def test_unknown_key_without_close_match_lists_the_allowed_ones():
    text = BASE.replace("    bit: off_bottom", "    bit: off_bottom\n    colour: red")
    msg = error(text)
    assert f":{line_of(text, 'colour')}: events[2].colour: unknown key 'colour'" in msg
    assert "allowed: at_s, set, ramp" in msg


def test_events_out_of_order():
    text = BASE.replace("at_s: 20.0", "at_s: 5.0")
    msg = error(text)
    assert f":{line_of(text, 'at_s: 5.0')}: events[1].at_s: " in msg
    assert "time order" in msg and f"line {line_of(text, 'at_s: 10.0')}" in msg


def test_event_at_or_after_the_end():
    text = BASE.replace("at_s: 50.0", "at_s: 60.0")
    msg = error(text)
    assert f":{line_of(text, 'at_s: 60.0')}: events[3].at_s: " in msg
    assert "after the end of the run" in msg


def test_ramp_ending_after_the_end():
    text = BASE.replace("over_s: 10.0", "over_s: 45.0")
    msg = error(text)
    assert f":{line_of(text, 'over_s: 45.0')}: events[1].over_s: " in msg
    assert "ramp ends at 65 s" in msg


def test_value_out_of_the_case_schemas_range():
    text = BASE.replace("{weight_on_bit_n: 100000.0}", "{static_friction_coefficient: 2.5}")
    msg = error(text)
    assert f":{line_of(text, 'static_friction_coefficient')}: " \
           "events[0].set.static_friction_coefficient: must be in [0, 2]" in msg


def test_weight_on_bit_outside_the_case_schemas_bounds():
    from drill_twin.case.schema import KEYS_BY_NAME

    top = KEYS_BY_NAME["weight_on_bit_n"].maximum
    for value in (-5.0, 2 * top):
        msg = error(BASE.replace("{weight_on_bit_n: 100000.0}", f"{{weight_on_bit_n: {value}}}"))
        assert f"events[0].set.weight_on_bit_n: must be in [0, {top:g}] [N], got {value:g}" \
            in msg


def test_cross_key_rule_of_the_case_schema_at_the_event_that_breaks_it():
    text = BASE.replace("{weight_on_bit_n: 100000.0}", "{static_friction_coefficient: 0.4}")
    msg = error(text)
    assert f":{line_of(text, '- at_s: 10.0')}: events[0]: at t = 10 s:" in msg
    assert "'coulomb_friction_coefficient' (0.5) must not exceed " \
           "'static_friction_coefficient' (0.4)" in msg


def test_a_case_key_that_cannot_change_live():
    text = BASE.replace("{weight_on_bit_n: 100000.0}", "{pipe_outer_diameter_m: 0.14}")
    msg = error(text)
    assert f":{line_of(text, 'pipe_outer')}: events[0].set.pipe_outer_diameter_m: " in msg
    assert "cannot change live" in msg and "weight_on_bit_n" in msg


def test_pipe_length_changes_only_by_drilling_ahead():
    msg = error(BASE.replace("{weight_on_bit_n: 100000.0}", "{pipe_length_m: 2100.0}"))
    assert "events[0].set.pipe_length_m: 'pipe_length_m' changes only by drilling ahead: " \
           "set rate_of_penetration_m_h" in msg


def test_rate_of_penetration_cannot_be_ramped():
    text = BASE.replace("ramp: {speed_setpoint_rpm: 40.0}", "ramp: {rate_of_penetration_m_h: 30.0}")
    msg = error(text)
    assert "events[1].ramp.rate_of_penetration_m_h: 'rate_of_penetration_m_h' can be set, " \
           "not ramped" in msg


def test_a_key_written_twice():
    text = BASE.replace("model: distributed", "model: distributed\nmodel: lumped")
    msg = error(text)
    assert msg == f"bad.yaml:{line_of(text, 'model: lumped')}: model: key given twice"


def test_missing_required_key_names_it_and_what_it_is():
    text = BASE.replace("duration_s: 60.0\n", "")
    msg = error(text)
    assert msg.startswith("bad.yaml:1: missing key 'duration_s' (simulated time)")


def test_wrong_type():
    text = BASE.replace("duration_s: 60.0", "duration_s: long")
    assert f":{line_of(text, 'duration_s')}: duration_s: must be a number [s], got 'long'" \
        in error(text)


def test_bad_model_with_suggestion():
    msg = error(BASE.replace("model: distributed", "model: distribted"))
    from drill_twin.physics.plant import MODELS

    assert f"model: must be one of {', '.join(MODELS)}" in msg
    assert "(did you mean 'distributed'?)" in msg


def test_an_event_with_two_actions_or_none():
    text = BASE.replace("    bit: off_bottom", "    bit: off_bottom\n    set: {weight_on_bit_n: 1.0}")
    assert "events[2]: an event needs exactly one of set, ramp, bit or hoist, got set, bit" in error(text)
    text = BASE.replace("    bit: off_bottom\n", "    label: nothing\n")
    assert "events[2]: an event needs exactly one of set, ramp, bit or hoist, got none" in error(text)


def test_ramp_needs_over_s_and_set_refuses_it():
    assert "events[1]: missing key 'over_s'" in error(BASE.replace("    over_s: 10.0\n", ""))
    text = BASE.replace("    set: {weight_on_bit_n: 100000.0}",
                        "    set: {weight_on_bit_n: 100000.0}\n    over_s: 3.0")
    msg = error(text)
    assert f":{line_of(text, 'over_s: 3.0')}: events[0].over_s: over_s applies to ramp " \
           "events only" in msg


def test_overlapping_changes_of_one_quantity():
    text = BASE.replace("  - at_s: 40.0\n    bit: off_bottom\n",
                        "  - at_s: 25.0\n    set: {speed_setpoint_rpm: 70.0}\n"
                        "  - at_s: 40.0\n    bit: off_bottom\n")
    msg = error(text)
    assert f":{line_of(text, 'at_s: 25.0')}: events[2]: speed_setpoint_rpm is still ramping " \
           f"(the ramp on line {line_of(text, 'at_s: 20.0')} ends at 30 s)" in msg


def test_the_same_quantity_set_twice_at_one_time():
    text = BASE.replace("  - at_s: 20.0\n", "  - at_s: 10.0\n    set: {weight_on_bit_n: 90000.0}\n"
                                           "  - at_s: 20.0\n")
    msg = error(text)
    assert "events[1]: weight_on_bit_n is changed twice at t = 10 s" in msg


def test_weight_on_bit_while_off_bottom_and_bottom_twice():
    text = BASE.replace("  - at_s: 50.0\n    bit: on_bottom\n",
                        "  - at_s: 45.0\n    set: {weight_on_bit_n: 90000.0}\n"
                        "  - at_s: 50.0\n    bit: on_bottom\n")
    assert "events[3]: weight_on_bit_n cannot change while the bit is off bottom" in error(text)
    text = BASE.replace("    bit: on_bottom", "    bit: off_bottom")
    assert "events[3]: the bit is already off bottom" in error(text)


def test_sensor_latency_off_the_control_grid():
    text = BASE + "sensors:\n  table_speed:\n    latency_s: 0.015\n"
    msg = error(text)
    assert f":{line_of(text, 'latency_s')}: sensors.table_speed.latency_s: " in msg
    assert "whole number (>= 0) of control periods (0.01 s)" in msg


def test_sensor_rate_faster_than_the_control_period():
    msg = error(BASE + "sensors:\n  surface_torque:\n    sample_rate_hz: 1000.0\n")
    assert "sensors.surface_torque.sample_rate_hz: sensor surface_torque: sample period" in msg


def test_unknown_sensor_channel_and_key():
    assert "sensors.table_sped: unknown key 'table_sped' (did you mean 'table_speed'?)" in \
        error(BASE + "sensors:\n  table_sped: {}\n")
    assert "sensors.surface_torque.noise_std_rpm: unknown key 'noise_std_rpm' " \
           "(did you mean 'noise_std_nm'?)" in \
        error(BASE + "sensors:\n  surface_torque: {noise_std_rpm: 1.0}\n")


def test_controller_law_and_gains():
    msg = error(BASE.replace("law: pi", "law: pid"))
    assert "controller.law: must be one of open_loop, pi, soft_torque, ztorque" in msg
    text = BASE.replace("  law: pi\n", "  law: pi\n  gains: {kp_nm_s_rads: 1.0}\n")
    assert "controller.gains.kp_nm_s_rads: unknown key 'kp_nm_s_rads' (did you mean " \
           "'kp_nm_s_rad'?)" in error(text)
    text = BASE.replace("  law: pi\n", "  law: pi\n  gains: {kp_nm_s_rad: -1.0}\n")
    msg = error(text)
    assert f":{line_of(text, 'gains')}: controller.gains.kp_nm_s_rad: gain kp_nm_s_rad " \
           "must be finite and >= 0" in msg


def test_case_errors_point_at_the_case_lines():
    msg = error(BASE.replace("case: case2", "case: case9"))
    assert msg.startswith("bad.yaml:2: case: unknown case 'case9'")
    text = BASE.replace("case: case2", "case: case2\ncase_overrides:\n  weight_on_bit_n: -1.0")
    msg = error(text)
    assert f":{line_of(text, 'weight_on_bit_n: -1.0')}: case_overrides.weight_on_bit_n: " in msg
    text = BASE.replace("case: case2", "case: case2\ncase_overrides:\n  wob_n: 1.0")
    assert "case_overrides.wob_n: unknown key 'wob_n'" in error(text)


def test_duration_off_the_control_grid():
    text = BASE.replace("duration_s: 60.0", "duration_s: 60.005")
    msg = error(text)
    assert f":{line_of(text, 'duration_s')}: duration_s: 60.005 s must be a whole number of " \
           "control periods (0.01 s)" in msg


def test_bad_yaml_and_an_empty_file():
    assert "not valid YAML: line 2" in error("case: case2\n  model: [\n")
    assert error("") == "bad.yaml: the file is empty"


def test_file_errors_name_the_file(tmp_path):
    path = tmp_path / "wob.yaml"
    path.write_text(BASE.replace("duration_s:", "duraton_s:"))
    with pytest.raises(ScenarioError, match=rf"^{path}:4: duraton_s: unknown key"):
        load_scenario(path)
    with pytest.raises(ScenarioError, match="scenario file not found"):
        load_scenario(tmp_path / "missing.yaml")


def test_a_dt_too_large_for_a_case_the_scenario_reaches():
    """The time-step limit falls with the BHA damping; a run whose dt the raised damping
    forbids is refused before it starts, at the event."""
    from drill_twin.physics import max_dt_s

    sc = parse_scenario(BASE.replace("{weight_on_bit_n: 100000.0}",
                                     "{bha_damping_nm_s_rad: 300000.0}"), source="d.yaml")
    limit = max_dt_s(sc.case.with_changes(bha_damping_nm_s_rad=300000.0), "distributed")
    assert limit < 1e-3 < max_dt_s(sc.case, "distributed")
    with pytest.raises(ScenarioError, match=r"^d.yaml:10: events\[0\]: at t = 10 s: dt_s=0.001"):
        sc.timeline(model="distributed", dt_s=1e-3)


def test_the_objective_is_checked_and_read_in_si():
    from drill_twin.metrics import Objective

    assert parse_scenario(BASE).objective == Objective()          # the documented defaults
    text = BASE + ("objective:\n  max_stick_fraction: 0.1\n  max_speed_error_rms_rpm: 6.0\n"
                   "  max_torque_limit_fraction: 0.3\n")
    goal = parse_scenario(text).objective
    assert goal.max_stick_fraction == 0.1 and goal.max_torque_limit_fraction == 0.3
    assert goal.max_speed_error_rms_rad_s == pytest.approx(6.0 * 2 * 3.141592653589793 / 60)
    bad = text.replace("max_stick_fraction: 0.1", "max_stick_fraction: 1.5")
    msg = error(bad)
    assert f":{line_of(bad, 'max_stick_fraction')}: objective.max_stick_fraction: " in msg
    assert "must be in [0, 1]" in msg
    typo = text.replace("max_speed_error_rms_rpm", "max_speed_err_rpm")
    assert "did you mean 'max_speed_error_rms_rpm'" in error(typo)


def test_every_standard_scenario_states_its_objective():
    from drill_twin.scenario import shipped_scenarios

    for path in shipped_scenarios():
        assert "\nobjective:\n" in path.read_text(), path.name
        goal = load_scenario(path).objective
        assert goal.max_stick_fraction == 0.05 and goal.max_torque_limit_fraction == 0.2
