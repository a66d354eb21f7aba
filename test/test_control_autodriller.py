"""The autodriller law: its formula, its limits and anti-windup, its tuning rule against an
independent quasi-static plant written here, and its refusal of bad input."""

import math

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.control import Autodriller

CASE5 = load_case("case5_axial_torsional_2000m")
W_RT = 2 * math.pi                          # 60 rpm
# by hand from case 5: a = 0.108 m, zeta = 0.6, eps = sigma = 60 MPa, l = 11 mm
CUTTING_N_M = 0.108 * 0.6 * 60e6            # a zeta eps [N per m of depth per revolution]
CONTACT_N = 0.108 * 60e6 * 0.011            # a sigma l [N]
# E A / L of the 2000 m of 127/108 mm pipe (rigid hook)
K_A = 200e9 * math.pi / 4 * (0.127 ** 2 - 0.108 ** 2) / 2000.0
FREE = dict(max_block_speed_m_s=1.0, max_block_acceleration_m_s2=1e3, weight_filter_s=0.0)


def test_unlimited_it_is_the_pi_in_velocity_form():
    kp, ki, dt = 2e-7, 3e-8, 0.01
    ad = Autodriller(CASE5, "wob", 100e3, feedback="downhole", kp_m_s_n=kp, ki_m_s2_n=ki,
                     initial_block_speed_m_s=0.005, **FREE)
    rng = np.random.default_rng(1)
    wob = 100e3 + rng.normal(0.0, 5e3, 200)
    got = [ad.update(0.0, w, dt) for w in wob]
    e = 100e3 - wob
    # V_k = V_0 + Kp (e_k - e_0) + Ki dt sum_{i<=k} e_i: the first update primes e_{k-1}
    expected = 0.005 + kp * (e - e[0]) + ki * dt * np.cumsum(e)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)


def test_the_surface_weight_is_the_weight_indicator():
    """Surface feedback regulates the off-bottom hook load minus the hook load."""
    a = Autodriller(CASE5, "wob", 90e3, off_bottom_hook_load_n=500e3, **FREE)
    b = Autodriller(CASE5, "wob", 90e3, feedback="downhole", **FREE)
    for hook in (500e3, 430e3, 395e3, 410e3):
        assert a.update(hook, None, 0.01) == b.update(0.0, 500e3 - hook, 0.01)


def _quasi_static_run(ad, w0, duration_s, dt=0.01, sub=10):
    """The plant the tuning assumes, integrated here by RK4: dW/dt = K_a (V_0 - V(W)), with
    the rgd law's V(W) = Omega (W - a sigma l) / (2 pi a zeta eps) (no cutting below the
    contact force); the hook load is the buoyed weight less W."""
    hang = ad.gains()["off_bottom_hook_load_n"]

    def rate(w, v0):
        return K_A * (v0 - W_RT * max(w - CONTACT_N, 0.0) / (2 * math.pi * CUTTING_N_M))

    w, out = w0, []
    for _ in range(int(round(duration_s / dt))):
        v0 = ad.update(hang - w, None, dt)
        h = dt / sub
        for _ in range(sub):
            k1 = rate(w, v0)
            k2 = rate(w + h / 2 * k1, v0)
            k3 = rate(w + h / 2 * k2, v0)
            k4 = rate(w + h * k3, v0)
            w += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append((w, v0))
    return np.array(out)


@pytest.mark.parametrize("time_constant_s", [10.0, 20.0, 40.0])
def test_the_tuning_rule_gives_a_first_order_weight_step(time_constant_s):
    """Steady at 80 kN, the set-point stepped to 100 kN: with Kp = 1/(K_a T_c) and
    Ki = Kp / tau_d the weight follows 1 - exp(-t / T_c)."""
    w0 = 80e3
    v_start = W_RT * (w0 - CONTACT_N) / (2 * math.pi * CUTTING_N_M)
    ad = Autodriller(CASE5, "wob", w0, speed_setpoint_rpm=60.0,
                     time_constant_s=time_constant_s, initial_block_speed_m_s=v_start, **FREE)
    assert ad.update(ad.gains()["off_bottom_hook_load_n"] - w0, None, 0.01) == v_start
    ad.setpoint = 100e3
    run = _quasi_static_run(ad, w0, 4 * time_constant_s)
    t = 0.01 * np.arange(1, len(run) + 1)
    first_order = w0 + 20e3 * (1 - np.exp(-t / time_constant_s))
    assert np.max(np.abs(run[:, 0] - first_order)) < 0.005 * 20e3
    # it drills at the law's rate for 100 kN in the end
    assert run[-1, 1] == pytest.approx(W_RT * (100e3 - CONTACT_N) / (2 * math.pi * CUTTING_N_M),
                                       rel=0.03)


def test_the_acceleration_limit_keeps_the_integral_action():
    """A noisy weight (5 kN RMS a sample) under the acceleration limit: the command still
    follows the PI's mean (the limit clips the command, not the PI's own value)."""
    kw = dict(feedback="downhole", weight_filter_s=0.0, max_block_speed_m_s=1.0,
              max_pickup_speed_m_s=1.0, initial_block_speed_m_s=0.01)
    limited = Autodriller(CASE5, "wob", 100e3, **kw)
    free = Autodriller(CASE5, "wob", 100e3, **{**kw, "max_block_acceleration_m_s2": 1e3})
    rng = np.random.default_rng(3)
    wob = 90e3 + rng.normal(0.0, 5e3, 6000)
    got = np.array([limited.update(0.0, w, 0.01) for w in wob])
    pi = np.array([free.update(0.0, w, 0.01) for w in wob])
    drift = free.gains()["ki_m_s2_n"] * 10e3 * 60.0          # 60 s of a 10 kN error
    assert drift > 3 * np.std(pi[-300:])
    assert np.mean(got[-300:]) == pytest.approx(np.mean(pi[-300:]), abs=0.1 * drift)
    assert np.max(np.abs(np.diff(got))) < np.max(np.abs(np.diff(pi)))      # it did clip


def test_commands_stay_within_the_range_and_the_acceleration_limit():
    ad = Autodriller(CASE5, "wob", 100e3, feedback="downhole", max_pickup_speed_m_s=0.01,
                     max_hook_load_n=math.inf)
    g = ad.gains()
    rng = np.random.default_rng(2)
    dt = 0.01
    # 60 s stretches far too light and far too heavy, with noise
    wob = np.repeat([0.0, 250e3] * 4, 6000) + rng.normal(0.0, 20e3, 48000)
    cmds = np.array([ad.update(0.0, w, dt) for w in wob])
    assert cmds.max() <= g["max_block_speed_m_s"] and cmds.min() >= -0.01
    steps = np.abs(np.diff(np.concatenate(([0.0], cmds))))
    assert steps.max() <= g["max_block_acceleration_m_s2"] * dt * (1 + 1e-12)
    # the limits do bind in this run (else the test tests nothing)
    assert cmds.max() == g["max_block_speed_m_s"] and cmds.min() == -0.01
    assert steps.max() == pytest.approx(g["max_block_acceleration_m_s2"] * dt, rel=1e-12)


def test_by_default_it_never_picks_up():
    ad = Autodriller(CASE5, "wob", 50e3, feedback="downhole")
    cmds = [ad.update(0.0, 300e3, 0.01) for _ in range(5000)]     # far too heavy
    assert min(cmds) == 0.0


def test_no_pull_above_the_hook_load_limit():
    """Allowed to pick up, the block lifts while the weight is too high; once the hook load
    reaches the limit the lift only slows down (at the acceleration limit) and never
    starts again while it stays there."""
    limit = 560e3
    ad = Autodriller(CASE5, "wob", 50e3, feedback="downhole", max_pickup_speed_m_s=0.02,
                     max_hook_load_n=limit)
    lift = [ad.update(500e3, 300e3, 0.01) for _ in range(1000)]
    assert min(lift) == -0.02
    accel = ad.gains()["max_block_acceleration_m_s2"]
    at_limit = np.array([ad.update(limit, 300e3, 0.01) for _ in range(2000)])
    steps = np.diff(np.concatenate(([lift[-1]], at_limit)))
    moving = at_limit < 0
    assert np.allclose(steps[moving], accel * 0.01, rtol=1e-9)
    assert at_limit[-1] == 0.0 and np.all(np.diff(at_limit) >= 0.0)


def test_no_windup_after_a_long_stretch_at_the_speed_limit():
    """Lowered off bottom for 300 s at the speed limit (weight 0), the command leaves the
    limit at the first update whose weight is above the set-point; a positional PI with
    only a clamp would still sit at the limit after its integral of 300 s of error."""
    ad = Autodriller(CASE5, "wob", 100e3, feedback="downhole", weight_filter_s=0.0)
    v_max = ad.gains()["max_block_speed_m_s"]
    off = [ad.update(0.0, 0.0, 0.01) for _ in range(30000)]
    assert off[-1] == v_max
    step = ad.gains()["max_block_acceleration_m_s2"] * 0.01
    # the bit tags bottom: 120 kN, 20 kN over the set-point
    assert ad.update(0.0, 120e3, 0.01) == pytest.approx(v_max - step, rel=1e-12)
    g = ad.gains()
    naive = g["kp_m_s_n"] * -20e3 + g["ki_m_s2_n"] * 300.0 * 100e3
    assert naive > v_max          # what the positional form would ask for


def test_rop_mode_holds_the_rate_until_the_weight_limit_takes_over():
    rop = 30.0 / 3600
    ad = Autodriller(CASE5, "rop", rop, speed_setpoint_rpm=60.0, feedback="downhole")
    g = ad.gains()
    # the default WOB limit: the law's weight at twice the ROP set-point, by hand
    assert g["max_weight_on_bit_n"] == pytest.approx(
        CUTTING_N_M * 2 * math.pi * 2 * rop / W_RT + CONTACT_N, rel=1e-12)
    light = [ad.update(0.0, 100e3, 0.01) for _ in range(1000)]
    assert light[-1] == rop and max(light) == rop
    heavy = np.array([ad.update(0.0, g["max_weight_on_bit_n"] + 20e3, 0.01)
                      for _ in range(1000)])
    assert heavy[-1] < 0.5 * rop
    steps = np.abs(np.diff(np.concatenate(([rop], heavy))))
    assert steps.max() <= g["max_block_acceleration_m_s2"] * 0.01 * (1 + 1e-12)
    back = [ad.update(0.0, 100e3, 0.01) for _ in range(3000)]
    assert back[-1] == rop


def test_the_weight_is_low_passed_with_its_time_constant():
    """Proportional only, unlimited: the command follows the weight through the filter, a
    first-order lag of weight_filter_s (to O(dt / T) of the exact exponential)."""
    ad = Autodriller(CASE5, "wob", 100e3, feedback="downhole", kp_m_s_n=1e-6, ki_m_s2_n=0.0,
                     max_block_speed_m_s=1.0, max_block_acceleration_m_s2=1e3,
                     max_pickup_speed_m_s=1.0, weight_filter_s=2.0)
    assert ad.update(0.0, 100e3, 0.01) == 0.0
    cmds = np.array([ad.update(0.0, 110e3, 0.01) for _ in range(1000)])
    t = 0.01 * np.arange(1, 1001)
    np.testing.assert_allclose(cmds, -1e-6 * 10e3 * (1 - np.exp(-t / 2.0)), atol=0.005 * 1e-2)
    assert cmds[199] == pytest.approx(-1e-2 * (1 - math.exp(-1.0)), rel=0.01)


def test_the_first_update_has_no_proportional_kick():
    ad = Autodriller(CASE5, "wob", 100e3, feedback="downhole", **FREE)
    g = ad.gains()
    assert ad.update(0.0, 40e3, 0.01) == pytest.approx(g["ki_m_s2_n"] * 0.01 * 60e3,
                                                      rel=1e-14)


@pytest.mark.parametrize("kwargs, match", [
    (dict(mode="torque"), "mode must be one of wob, rop"),
    (dict(feedback="sonic"), "feedback must be one of surface, downhole"),
    (dict(setpoint=-1.0), "set-point must be >= 0"),
    (dict(setpoint=math.nan), "set-point must be finite"),
    (dict(mode="rop", setpoint=0.0), "set-point must be > 0"),
    (dict(kp_m_s_n=-1.0), "kp_m_s_n must be >= 0"),
    (dict(max_block_speed_m_s=0.0), "max_block_speed_m_s must be > 0"),
    (dict(max_pickup_speed_m_s=math.inf), "max_pickup_speed_m_s must be >= 0 and finite"),
    (dict(wob_gain=1.0), "has no gain 'wob_gain'"),
    (dict(time_constant_s=0.0), "time_constant_s must be a positive"),
])
def test_bad_input_is_one_clear_error(kwargs, match):
    args = dict(mode="wob", setpoint=100e3)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        Autodriller(CASE5, **args)


def test_a_case_without_axial_dynamics_is_refused():
    with pytest.raises(ValueError, match="drives the hoist, which needs axial dynamics"):
        Autodriller(load_case("case2"), "wob", 100e3)
