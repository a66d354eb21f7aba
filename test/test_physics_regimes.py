"""Case 2 regimes (issue 2): stick-slip at about a 50 rpm mean, smooth at about 150 rpm.

The torques are what the friction law implies, not tuned: in smooth rotation at w the table
torque balances ``(C_ms + C_eb) w + T_cb(w)``, which for 150 rpm is about 13 700 N m; at
9 250 N m (below T_sb) the string sticks and slips around a 50 rpm mean. Also the paper's
qualitative claim at 2000 m and 50 rpm: the lumped model's bit-speed peaks repeat, the D-L
model's vary from cycle to cycle (docs/model.md, The paper's results).
"""

import math

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.physics import simulate

RPM = 60.0 / (2.0 * math.pi)
MODELS = ("lumped", "distributed")


@pytest.fixture(scope="module")
def case2():
    return load_case("case2")


def _steady_torque_nm(case, speed_rad_s):
    """Table torque for smooth rotation at ``speed_rad_s`` (Eqs 1-2 / 21-26 at steady state)."""
    cutting = case.coulomb_friction_torque_nm + (
        case.static_friction_torque_nm - case.coulomb_friction_torque_nm) * math.exp(
        -case.friction_decay_s_rad * speed_rad_s)
    return (case.drive_damping_nm_s_rad + case.bha_damping_nm_s_rad) * speed_rad_s + cutting


@pytest.mark.parametrize("model", MODELS)
def test_stick_slip_at_about_50_rpm(case2, model):
    s = simulate(case2, model=model, table_torque_nm=9250.0, duration_s=60.0).summary()
    assert s.regime == "stick_slip"
    assert 45.0 < s.mean_table_speed_rad_s * RPM < 55.0
    assert s.bit_speed_min_rad_s == 0.0 and s.stick_cycles >= 3
    assert 0.1 < s.stick_fraction < 0.6
    assert s.bit_speed_max_rad_s > 2.0 * s.mean_table_speed_rad_s   # "up to three times"
    assert s.severity > 1.0


@pytest.mark.parametrize("model", MODELS)
def test_smooth_at_about_150_rpm(case2, model):
    torque = _steady_torque_nm(case2, 150.0 / RPM)
    assert torque == pytest.approx(13700.0, abs=50.0)
    s = simulate(case2, model=model, table_torque_nm=13700.0, duration_s=60.0).summary()
    assert s.regime == "smooth"
    assert 145.0 < s.mean_table_speed_rad_s * RPM < 155.0
    assert s.stick_fraction == 0.0 and s.bit_speed_min_rad_s > 0.5 * s.mean_table_speed_rad_s
    assert s.severity < 0.2


@pytest.mark.parametrize("model", MODELS)
def test_below_breakaway_the_string_stops(case2, model):
    """Far below T_sb the bit never frees, and the table comes to rest."""
    s = simulate(case2, model=model, table_torque_nm=5000.0, duration_s=30.0).summary()
    assert s.regime == "stopped" and s.stick_fraction == 1.0


def _slip_peaks_rpm(res, after_s=30.0):
    w, t = res.bit_speed_rad_s, res.time_s
    stuck = w == 0.0
    edges = np.flatnonzero(np.diff(stuck.astype(np.int8))) + 1
    return np.array([w[s].max() * RPM for s in np.split(np.arange(w.size), edges)
                     if not stuck[s[0]] and t[s[0]] > after_s and w[s].max() * RPM > 20.0])


def test_lumped_peaks_repeat_while_distributed_peaks_vary(case2):
    lumped = _slip_peaks_rpm(simulate(case2, model="lumped", table_torque_nm=9250.0,
                                      duration_s=120.0))
    dl = _slip_peaks_rpm(simulate(case2, model="distributed", table_torque_nm=9250.0,
                                  duration_s=120.0))
    assert lumped.size >= 5 and dl.size >= 5
    assert np.ptp(lumped) / lumped.mean() < 0.005
    assert np.ptp(dl) / dl.mean() > 0.05
