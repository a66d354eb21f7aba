"""Offline scenario runs are the sequence the lockstep rig performs, bit for bit.

The reference in each test is a hand-driven loop over the public Plant and control-law API,
with the changes written here from the documented rules (docs/scenarios.md): before period k
apply the case change (Plant.set_case) and the set-point, read the state, let the law answer,
step the plant one control period with the torque held. That is what the simulator and
controller nodes do, so equality here is what makes the rig half a thin shell.
"""

import numpy as np
import pytest

from drill_twin.control import make_controller
from drill_twin.units import RAD_S_PER_RPM
from drill_twin.physics import Plant, simulate
from drill_twin.scenario import parse_scenario
from drill_twin.sensors import SensorLog

DT, T, EVERY = 1e-3, 0.01, 10
RATE = 30.0 / 3600.0

EVENTS = """\
case: case2
model: {model}
duration_s: 30.0
speed_setpoint_rpm: 60.0
controller: {{law: {law}}}
events:
  - {{at_s: 4.0, set: {{weight_on_bit_n: 110000.0}}}}
  - {{at_s: 8.0, ramp: {{speed_setpoint_rpm: 45.0}}, over_s: 3.0}}
  - {{at_s: 12.0, bit: off_bottom}}
  - {{at_s: 15.0, bit: on_bottom}}
  - {{at_s: 18.0, set: {{rate_of_penetration_m_h: 30.0, static_friction_coefficient: 0.9}}}}
"""


def hand_changes(case0):
    """The scenario above as plain code: (case, set-point [rad/s]) in force during period k."""
    v0, v1 = 60.0 * RAD_S_PER_RPM, 45.0 * RAD_S_PER_RPM

    def at(k):
        t_mid = (k + 0.5) * T
        wob = 80000.0 if k < 400 else 110000.0
        if 1200 <= k < 1500:
            wob = 0.0
        changes = {"weight_on_bit_n": wob}
        if k >= 1800:
            changes["static_friction_coefficient"] = 0.9
            changes["pipe_length_m"] = 2000.0 + RATE * (t_mid - 18.0)
        if k < 800:
            sp = v0
        elif k < 1100:
            sp = v0 + (v1 - v0) * ((t_mid - 8.0) / 3.0)
        else:
            sp = v1
        return case0.with_changes(**changes), sp

    return at


def hand_driven(case0, model, law_name, n_periods, feedback=None):
    """Rows (t, w_rt, w_b, T_ab, T_surf, T_rt, th_rt, th_b) at each period start."""
    at = hand_changes(case0)
    plant = Plant(case0, model, DT)
    # as the controller node: every gain fixed at start (a set-point change re-derives nothing)
    gains = make_controller(law_name, case0, setpoint_rpm=60.0).gains()
    law = make_controller(law_name, case0, setpoint_rpm=60.0, **gains)
    case, rows = case0, []
    for k in range(n_periods):
        new_case, law.setpoint_rad_s = at(k)
        if new_case != case:
            plant.set_case(new_case)
            case = new_case
        surface, bit = plant.torques_nm()
        w_rt = plant.table_speed_rad_s
        inputs = (w_rt, surface) if feedback is None else feedback(k, w_rt, surface)
        u = case0.gear_ratio * law.update(*inputs, EVERY * DT)
        rows.append((plant.time_s, w_rt, plant.bit_speed_rad_s, bit, surface, u,
                     plant.table_angle_rad, plant.bit_angle_rad))
        plant.step(u, EVERY)
    return np.array(rows), plant


@pytest.mark.parametrize("model", ["distributed", "lumped"])
@pytest.mark.parametrize("law", ["pi", "soft_torque", "ztorque", "open_loop"])
def test_offline_scenario_equals_the_hand_driven_sequence_bit_for_bit(model, law):
    sc = parse_scenario(EVENTS.format(model=model, law=law))
    res = simulate(scenario=sc)
    ref, plant = hand_driven(sc.case, model, law, 3000)
    period_rows = res.data[::EVERY][:3000]
    assert np.array_equal(period_rows[:, 1:], ref[:, 1:])
    assert np.allclose(period_rows[:, 0], ref[:, 0], rtol=0, atol=1e-12)
    assert res.data[-1, 1] == plant.table_speed_rad_s and res.data[-1, 2] == plant.bit_speed_rad_s
    assert res.case == sc.case and res.controller["law"] == law


def test_a_scenario_without_events_is_plain_simulate():
    sc = parse_scenario("case: case2\nmodel: distributed\nduration_s: 20.0\n"
                        "speed_setpoint_rpm: 50.0\ncontroller: {law: soft_torque}\n")
    a = simulate(scenario=sc)
    b = simulate("case2", controller=make_controller("soft_torque", sc.case, setpoint_rpm=50.0),
                 duration_s=20.0)
    assert np.array_equal(a.data, b.data)


def test_open_loop_torque_function_under_a_scenario():
    """A table torque (function of time) instead of a controller: the events still apply,
    the torque is sampled at step midpoints as simulate() does."""
    sc = parse_scenario(EVENTS.format(model="distributed", law="pi"))
    torque = lambda t: 9000.0 + 400.0 * np.sin(t)  # noqa: E731
    res = simulate(scenario=sc, table_torque_nm=torque, output_dt_s=T)
    at = hand_changes(sc.case)
    plant, case = Plant(sc.case, "distributed", DT), sc.case
    for k in range(3000):
        new_case, _ = at(k)
        if new_case != case:
            plant.set_case(new_case)
            case = new_case
        assert res.data[k, 2] == plant.bit_speed_rad_s
        for j in range(EVERY):
            plant.step(torque((k * EVERY + j + 0.5) * DT))


def test_ideal_sensed_feedback_is_the_truth_and_noisy_feedback_is_the_sensors():
    base = EVENTS.format(model="distributed", law="ztorque")
    truth = simulate(scenario=parse_scenario(base))
    ideal = simulate(scenario=parse_scenario(base.replace("{law: ztorque}",
                                                          "{law: ztorque, feedback: sensed}")))
    assert np.array_equal(truth.data, ideal.data)
    noisy = base + ("sensors:\n  table_speed: {sample_rate_hz: 50.0, latency_s: 0.03, "
                    "noise_std_rpm: 0.5, resolution_rpm: 0.1, seed: 7}\n"
                    "  surface_torque: {latency_s: 0.01, noise_std_nm: 100.0, seed: 8}\n")
    sc = parse_scenario(noisy)
    res = simulate(scenario=sc)
    bank = sc.sensors.bind(T)
    log = SensorLog(T)

    def sensed(k, w_rt, surface):
        log.add(bank.observe(k, w_rt, surface))
        return bank.feedback

    ref, _ = hand_driven(sc.case, "distributed", "ztorque", 3000, feedback=sensed)
    assert np.array_equal(res.data[::EVERY][:3000, 1:], ref[:, 1:])
    assert not np.array_equal(res.data, truth.data)
    record = log.record()
    for name in ("table_speed_rad_s", "surface_torque_nm"):
        a, b = getattr(res.sensed, name), getattr(record, name)
        assert np.array_equal(a.value, b.value) and np.array_equal(a.sample_time_s,
                                                                   b.sample_time_s)


def test_drilling_ahead_grows_the_pipe_at_the_rate_and_keeps_the_torque():
    for model in ("distributed", "lumped"):
        sc = parse_scenario(f"case: case2\nmodel: {model}\nduration_s: 30.0\n"
                            "speed_setpoint_rpm: 60.0\ncontroller: {law: pi}\nevents:\n"
                            "  - {at_s: 5.0, set: {rate_of_penetration_m_h: 30.0}}\n")
        res = simulate(scenario=sc, output_dt_s=T)
        length = res.scenario.series("pipe_length_m", res.time_s)
        depth = res.scenario.series("bit_depth_m", res.time_s)
        drilling = (res.time_s >= 5.0 + T) & (res.time_s < 30.0)   # the last row is the end
        rate = np.diff(length[drilling]) / np.diff(res.time_s[drilling])
        assert np.allclose(rate, RATE, rtol=1e-6)
        assert length[-1] - 2000.0 == pytest.approx(RATE * 25.0, rel=1e-3)
        assert np.allclose(np.diff(depth), np.diff(length), rtol=0, atol=1e-9)
        # every set_case keeps the pipe torque: its jump is below a thousandth of what one
        # time step of the dynamics moves it
        tl = sc.timeline()
        plant, law = Plant(tl.initial_case, model, DT), sc.make_controller()
        jumps, steps = [], []
        for k in range(tl.n_periods):
            ch = tl.change(k)
            if ch is not None and ch.case is not None:
                before = plant.torques_nm()
                plant.set_case(ch.case)
                jumps.append(np.abs(np.subtract(plant.torques_nm(), before)))
            surface, _ = plant.torques_nm()
            u = sc.case.gear_ratio * law.update(plant.table_speed_rad_s, surface, T)
            before = plant.torques_nm()
            plant.step(u)
            steps.append(np.abs(np.subtract(plant.torques_nm(), before)))
            plant.step(u, EVERY - 1)
        assert len(jumps) == 2500
        assert np.max(jumps) < 1e-3 * np.median(steps), model
        assert plant.case.pipe_length_m == tl.case(tl.n_periods - 1).pipe_length_m


def test_trace_gives_the_set_point_and_events_at_the_samples():
    sc = parse_scenario(EVENTS.format(model="distributed", law="pi"))
    res = simulate(scenario=sc, output_dt_s=0.005)
    sp = res.scenario.setpoint_rad_s(res.time_s)
    assert sp[0] == 60.0 * RAD_S_PER_RPM and sp[-1] == 45.0 * RAD_S_PER_RPM
    assert res.scenario.event_times_s == pytest.approx((4.0, 8.0, 12.0, 15.0, 18.0))
    assert res.scenario.event_labels[12.0] == "bit off bottom"


def test_output_decimation_and_progress():
    sc = parse_scenario(EVENTS.format(model="distributed", law="pi"))
    seen = []
    full = simulate(scenario=sc)
    coarse = simulate(scenario=sc, output_dt_s=0.05, progress=seen.append)
    assert np.array_equal(coarse.data, full.data[::50])
    assert seen and seen[-1] == 1.0 and seen == sorted(seen)


def test_bad_combinations_are_refused():
    sc = parse_scenario(EVENTS.format(model="distributed", law="pi"))
    with pytest.raises(ValueError, match="at most one of"):
        simulate(scenario=sc, table_torque_nm=9000.0, controller=sc.make_controller())
    with pytest.raises(ValueError, match="control_period_s=0.0105 s must be a whole number"):
        simulate(scenario=sc, control_period_s=0.0105, duration_s=21.0)
    no_law = parse_scenario("case: case2\nmodel: lumped\nduration_s: 1.0\n"
                            "speed_setpoint_rpm: 50.0\n")
    with pytest.raises(ValueError, match="no controller: name controller.law"):
        simulate(scenario=no_law)


def test_arguments_given_replace_the_scenarios_and_bad_ones_are_refused():
    sc = parse_scenario(EVENTS.format(model="distributed", law="pi"))
    res = simulate(scenario=sc, model="lumped", duration_s=20.0, control_period_s=0.02)
    assert res.model == "lumped" and res.time_s[-1] == pytest.approx(20.0)
    assert res.scenario.timeline.control_period_s == 0.02
    for bad in (0.0, -1.0, float("nan"), float("inf"), "10", True):
        with pytest.raises(ValueError, match="duration_s must be a positive number"):
            simulate(scenario=sc, duration_s=bad)
