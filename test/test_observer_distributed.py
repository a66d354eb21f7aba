"""The observer against the D-L simulation's truth: exact on a whole-sample delay, the exact
cost of interpolating a fractional one, streaming = batch bit for bit, noise propagation."""

import math

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.observer import (BitObserver, SampleError, estimate_bit, estimate_noise,
                                 line_for_case)
from drill_twin.physics import simulate
from drill_twin.units import RPM_PER_RAD_S as RPM

CASE = load_case("case2")


@pytest.fixture(scope="module")
def stick_slip():
    """20 s of case 2 in stick-slip (9250 N m open loop), dt = 1 ms: tau/dt = 628.07."""
    return simulate(CASE, "distributed", table_torque_nm=9250.0, duration_s=20.0, dt_s=1e-3)


def _truth_at(res, times):
    """The simulation's bit, linearly interpolated at the times the estimates refer to."""
    return (np.interp(times, res.time_s, res.bit_speed_rad_s),
            np.interp(times, res.time_s, res.bit_torque_nm))


def test_whole_sample_delay_is_exact_to_round_off():
    """With tau a whole number of steps the simulation's delay lines do not interpolate
    and neither does the observer: the inversion is exact, up to round-off."""
    dt = CASE.wave_travel_time_s / 628          # tau = 628 dt
    res = simulate(CASE, "distributed", table_torque_nm=9250.0, duration_s=12000 * dt, dt_s=dt)
    assert res.summary(0.0).stick_fraction > 0.2          # it really sticks and slips
    est = estimate_bit(line_for_case(CASE), res.time_s, res.table_speed_rad_s,
                       res.surface_torque_nm, dt)
    k = np.rint(est.time_s / dt).astype(int)               # estimates fall on the grid
    assert np.abs(est.time_s - k * dt).max() < 1e-9
    e_w = est.bit_speed_rad_s - res.bit_speed_rad_s[k]
    e_t = est.bit_torque_nm - res.bit_torque_nm[k]
    assert np.abs(e_w).max() < 1e-9 * np.abs(res.bit_speed_rad_s).max()
    assert np.abs(e_t).max() < 1e-9 * np.abs(res.bit_torque_nm).max()


def test_fractional_delay_costs_exactly_one_interpolation_against_two(stick_slip):
    """tau/dt = i + f (f = 0.07). The simulation interpolates the down-wave once in its delay
    line and the truth is interpolated again at t - tau; the observer interpolates once
    over 2 tau. Two linear interpolations differ from one by min(f, 1 - f)^2 times the
    down-wave's second difference, so the speed error must be exactly
    -min(f, 1-f)^2 D2(d) / (2 xi), and the torque error (1 - C_eb/xi) xi times that."""
    res, xi = stick_slip, CASE.pipe_impedance_nm_s_rad
    steps = CASE.wave_travel_time_s / 1e-3
    i, f = math.floor(steps), steps - math.floor(steps)
    assert 0.05 < f < 0.5
    est = estimate_bit(line_for_case(CASE), res.time_s, res.table_speed_rad_s,
                       res.surface_torque_nm, 1e-3)
    w, t_ab = _truth_at(res, est.time_s)
    d = res.surface_torque_nm + xi * res.table_speed_rad_s
    k = np.rint((est.time_s + CASE.wave_travel_time_s) / 1e-3).astype(int)   # sample index
    d2 = d[k - 2 * i] - 2 * d[k - 2 * i - 1] + d[k - 2 * i - 2]
    predicted_w = -f ** 2 * d2 / (2 * xi)
    predicted_t = (1 - CASE.bha_damping_nm_s_rad / xi) * xi * predicted_w
    e_w, e_t = est.bit_speed_rad_s - w, est.bit_torque_nm - t_ab
    ok = k - 2 * i - 2 >= 0                    # the first estimate's partner precedes the run
    assert ok[1:].all() and not ok[0]
    assert np.abs(e_w - predicted_w)[ok].max() < 1e-9 * 20.0
    assert np.abs(e_t - predicted_t)[ok].max() < 1e-9 * 2e4
    # and what it costs here, in numbers: far below a rpm and a N m
    assert np.sqrt(np.mean(e_w ** 2)) * RPM < 1e-4
    assert np.sqrt(np.mean(e_t ** 2)) < 2e-3


def test_streaming_equals_batch_bit_for_bit(stick_slip):
    res = stick_slip
    line = line_for_case(CASE)
    obs = BitObserver(line, 1e-3)
    out = []
    for t, w, torque in zip(res.time_s.tolist(), res.table_speed_rad_s.tolist(),
                            res.surface_torque_nm.tolist()):
        e = obs.push(t, w, torque)
        if e is not None:
            out.append(e)
    batch = estimate_bit(line, res.time_s, res.table_speed_rad_s, res.surface_torque_nm, 1e-3)
    got = np.array(out)
    assert len(out) == len(batch) == len(res.time_s) - obs.warmup_samples
    assert np.array_equal(got[:, 0], batch.time_s)
    assert np.array_equal(got[:, 1], batch.bit_speed_rad_s)
    assert np.array_equal(got[:, 2], batch.bit_torque_nm)
    # the estimate of the bit at t is out when the sample at t + tau comes in
    assert obs.delay_s == pytest.approx(CASE.wave_travel_time_s)
    assert batch.time_s[0] == pytest.approx(res.time_s[obs.warmup_samples] - obs.delay_s)


def test_stream_rejects_bad_samples_and_keeps_its_state(stick_slip):
    res = stick_slip
    obs = BitObserver(line_for_case(CASE), 1e-3)
    n = obs.warmup_samples + 5
    for k in range(n):
        obs.push(res.time_s[k], res.table_speed_rad_s[k], res.surface_torque_nm[k])
    t = res.time_s[n]
    for bad, needle in [((t, math.nan, 1.0), "non-finite"), ((t, 1.0, math.inf), "non-finite"),
                        ((res.time_s[n - 1], 1.0, 1.0), "not after"),
                        ((t + 0.004, 1.0, 1.0), "gap"), ((t - 0.0005, 1.0, 1.0), "irregular")]:
        with pytest.raises(SampleError, match=needle):
            obs.push(*bad)
    # nothing of the rejected samples stuck: the next good sample gives the batch number
    e = obs.push(t, res.table_speed_rad_s[n], res.surface_torque_nm[n])
    batch = estimate_bit(line_for_case(CASE), res.time_s[:n + 1], res.table_speed_rad_s[:n + 1],
                         res.surface_torque_nm[:n + 1], 1e-3)
    assert (e.time_s, e.bit_speed_rad_s, e.bit_torque_nm) == (
        batch.time_s[-1], batch.bit_speed_rad_s[-1], batch.bit_torque_nm[-1])
    obs.reset()
    assert obs.push(t + 1.0, 0.0, 0.0) is None          # after a reset it warms up again


def test_sample_rate_must_resolve_the_travel_time():
    line = line_for_case(CASE)
    assert line.max_sample_period_s() == pytest.approx(CASE.wave_travel_time_s / 10)
    BitObserver(line, line.max_sample_period_s())
    with pytest.raises(ValueError, match=r"too low.*travel time"):
        BitObserver(line, 1.1 * line.max_sample_period_s())


def test_lumped_model_has_no_observer():
    with pytest.raises(ValueError, match="distributed"):
        line_for_case(CASE, "lumped")


def test_noise_closed_form_matches_the_estimators_impulse_response():
    """One section: std(w_b) = s sqrt(1 + r) / (2 xi), s^2 = s_T^2 + xi^2 s_w^2,
    r = (1 - g)^2 + g^2 with g the fractional part of 2 tau/dt."""
    line, xi = line_for_case(CASE), CASE.pipe_impedance_nm_s_rad
    for dt in (1e-3, CASE.wave_travel_time_s / 600):
        g = 2 * CASE.wave_travel_time_s / dt
        g -= math.floor(g)
        r = (1 - g) ** 2 + g ** 2
        s = math.hypot(50.0, xi * 0.05)
        n = estimate_noise(line, dt, speed_noise_rad_s=0.05, torque_noise_nm=50.0)
        assert n.bit_speed_rad_s == pytest.approx(s * math.sqrt(1 + r) / (2 * xi), rel=1e-9)
        c = CASE.bha_damping_nm_s_rad / xi
        expect_t = s * math.sqrt((1 - c) ** 2 * r + (1 + c) ** 2) / 2
        assert n.bit_torque_nm == pytest.approx(expect_t, rel=1e-9)


@pytest.mark.parametrize("speed_noise_rpm, torque_noise_nm", [(0.5, 50.0), (2.0, 10.0)])
def test_with_sensor_noise_the_error_is_the_propagated_noise(stick_slip, speed_noise_rpm,
                                                              torque_noise_nm):
    """Seeded Gaussian noise on both surface channels. The inversion is linear, so the
    estimate's error is the noise-free error plus the propagated noise, whose standard
    deviation estimate_noise gives; over ~19 000 estimates the measured RMS must be within
    5 % of sqrt(clean^2 + predicted^2) (the sampling error of an RMS of that many values is
    below 1 %)."""
    res = stick_slip
    rng = np.random.default_rng(20261215)
    sigma_w = speed_noise_rpm / RPM
    w = res.table_speed_rad_s + rng.normal(0.0, sigma_w, res.time_s.size)
    torque = res.surface_torque_nm + rng.normal(0.0, torque_noise_nm, res.time_s.size)
    line = line_for_case(CASE)
    est = estimate_bit(line, res.time_s, w, torque, 1e-3)
    clean = estimate_bit(line, res.time_s, res.table_speed_rad_s, res.surface_torque_nm, 1e-3)
    w_true, t_true = _truth_at(res, est.time_s)
    predicted = estimate_noise(line, 1e-3, sigma_w, torque_noise_nm)
    for got, base, true, sigma in ((est.bit_speed_rad_s, clean.bit_speed_rad_s, w_true,
                                    predicted.bit_speed_rad_s),
                                   (est.bit_torque_nm, clean.bit_torque_nm, t_true,
                                    predicted.bit_torque_nm)):
        rms = np.sqrt(np.mean((got - true) ** 2))
        expect = math.hypot(np.sqrt(np.mean((base - true) ** 2)), sigma)
        assert rms == pytest.approx(expect, rel=0.05)
    # the numbers a user sees: about 1.2 rpm and 37 N m for 0.5 rpm and 50 N m sensors
    if speed_noise_rpm == 0.5:
        assert 1.0 < predicted.bit_speed_rad_s * RPM < 1.4
        assert 30.0 < predicted.bit_torque_nm < 45.0
