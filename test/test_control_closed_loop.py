"""Closed loop: the Python update() equals simulate()'s compiled loop, and the laws on case 2."""

import math

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.control import make_controller
from drill_twin.physics import Plant, simulate

CASE = load_case("case2")
RPM = 2 * math.pi / 60


def _python_loop(case, model, ctl, duration_s, dt_s, every):
    """The lockstep rig's arithmetic in plain Python: update, hold n*T_m for ``every`` steps."""
    plant = Plant(case, model, dt_s)
    rows = []
    for _ in range(int(round(duration_s / (dt_s * every)))):
        surface, _bit = plant.torques_nm()
        motor = ctl.update(plant.table_speed_rad_s, surface, every * dt_s)
        rows.append((plant.table_speed_rad_s, plant.bit_speed_rad_s, surface))
        plant.step(case.gear_ratio * motor, every)
    return np.array(rows)


@pytest.mark.parametrize("model", ["distributed", "lumped"])
@pytest.mark.parametrize("law", ["open_loop", "pi", "soft_torque", "ztorque"])
def test_update_matches_simulate_closed_loop_bit_for_bit(law, model):
    every, dt = 10, 1e-3
    offline = simulate(CASE, model, controller=make_controller(law, CASE, setpoint_rpm=50.0),
                       duration_s=20.0, dt_s=dt, control_period_s=every * dt)
    live = _python_loop(CASE, model, make_controller(law, CASE, setpoint_rpm=50.0), 20.0, dt,
                        every)
    at_updates = slice(0, len(live) * every, every)
    assert np.array_equal(live[:, 0], offline.table_speed_rad_s[at_updates])
    assert np.array_equal(live[:, 1], offline.bit_speed_rad_s[at_updates])
    assert np.array_equal(live[:, 2], offline.surface_torque_nm[at_updates])


def _run(law, rpm, duration_s=100.0):
    res = simulate(CASE, "distributed", controller=make_controller(law, CASE, setpoint_rpm=rpm),
                   duration_s=duration_s, control_period_s=0.01)
    return res.summary(start_s=duration_s / 2)


def test_stiff_pi_holds_the_mean_speed_but_stick_slips_at_50_rpm():
    s = _run("pi", 50.0)
    assert s.regime == "stick_slip"
    assert s.mean_table_speed_rad_s == pytest.approx(50 * RPM, rel=0.03)
    assert s.severity > 1.0


@pytest.mark.parametrize("law", ["soft_torque", "ztorque"])
def test_every_feedback_law_tracks_the_mean_setpoint(law):
    assert _run(law, 50.0).mean_table_speed_rad_s == pytest.approx(50 * RPM, rel=0.03)


def test_ztorque_reduces_severity_against_stiff_pi_at_50_rpm():
    assert _run("ztorque", 50.0).severity < 0.5 * _run("pi", 50.0).severity


def test_soft_torque_reduces_severity_against_stiff_pi_at_60_rpm():
    """At 50 rpm the default soft_torque does not help on case 2 (see the README); at 60 it does."""
    pi, soft = _run("pi", 60.0), _run("soft_torque", 60.0)
    assert pi.regime == "stick_slip"
    assert soft.severity < 0.5 * pi.severity


def test_open_loop_default_torque_reaches_the_setpoint_when_smooth():
    s = _run("open_loop", 150.0)
    assert s.regime == "smooth"
    assert s.mean_table_speed_rad_s == pytest.approx(150 * RPM, rel=0.01)
