"""The surface sensor model, measured from what it produces (issue 9): rate, latency, noise,
quantisation and reproducibility are read off the delivered samples and the held feedback,
not from the settings."""

import numpy as np
import pytest

from drill_twin.physics import simulate
from drill_twin.scenario import parse_scenario
from drill_twin.sensors import ChannelSpec, SensorError, SensorModel, quantise

T = 0.01


def feed(bank, truth_speed, truth_torque):
    """Run a bank over truth sequences; return (held feedback per tick, delivered list)."""
    held, delivered = [], []
    for k, (w, tq) in enumerate(zip(truth_speed, truth_torque)):
        delivered.extend(bank.observe(k, w, tq))
        held.append(bank.feedback)
    return np.array(held), delivered


def test_rate_and_latency_from_the_feedback_a_controller_sees():
    n = 4000
    truth = np.arange(n, dtype=float)            # a ramp: each value names its tick
    model = SensorModel(table_speed=ChannelSpec(sample_rate_hz=25.0, latency_s=0.07, seed=1),
                        surface_torque=ChannelSpec(latency_s=0.02, seed=2))
    held, delivered = feed(model.bind(T), truth, 10.0 * truth)
    speed, torque = held[:, 0], held[:, 1]
    # latency: at each tick the controller holds a value sampled this many ticks ago
    lag = np.arange(n) - speed
    first = np.flatnonzero(np.diff(speed) != 0) + 1           # ticks where a new sample lands
    assert np.all(lag[first] == 7)                            # 70 ms at 10 ms periods
    assert np.all(speed[:7] == 0.0)                           # rest state before the first
    # rate: new values arrive every 4 ticks = 40 ms = 25 Hz
    assert np.all(np.diff(first) == 4)
    assert np.all(np.arange(n)[2:] - torque[2:] / 10.0 == 2)  # every tick, 20 ms late
    stamps = sorted({m.sample_tick for m in delivered if m.table_speed_rad_s is not None})
    assert 1.0 / (np.median(np.diff(stamps)) * T) == pytest.approx(25.0)


def test_gaussian_noise_measured_from_the_samples():
    n, sigma = 40000, 0.3
    bank = SensorModel(table_speed=ChannelSpec(noise_std=sigma, seed=11)).bind(T)
    held, _ = feed(bank, np.full(n, 5.0), np.zeros(n))
    err = held[:, 0] - 5.0
    assert abs(err.mean()) < 4 * sigma / np.sqrt(n)
    assert np.std(err) == pytest.approx(sigma, rel=0.02)
    # Gaussian: about 68.3 % within one sigma, 95.4 % within two
    assert np.mean(np.abs(err) < sigma) == pytest.approx(0.683, abs=0.01)
    assert np.mean(np.abs(err) < 2 * sigma) == pytest.approx(0.954, abs=0.005)
    assert np.all(held[:, 1] == 0.0)                          # the ideal channel is the truth


def test_quantisation_measured_from_the_samples():
    r = 0.25
    truth = np.linspace(-3.0, 3.0, 2001)
    bank = SensorModel(surface_torque=ChannelSpec(resolution=r)).bind(T)
    held, _ = feed(bank, np.zeros_like(truth), truth)
    y = held[:, 1]
    assert np.allclose(y / r, np.round(y / r), rtol=0, atol=1e-12)   # on the grid
    assert np.max(np.abs(y - truth)) <= r / 2 + 1e-12                # nearest level
    assert np.all(np.isin(np.round(np.diff(np.unique(y)), 12), [r]))  # one level apart
    assert quantise(0.125, 0.25) == 0.25 and quantise(-0.125, 0.25) == 0.0  # halves round up


def test_reproducible_per_channel_and_independent_of_the_other_channel():
    n = 500
    truth = np.sin(np.arange(n) * 0.01)
    a = SensorModel(table_speed=ChannelSpec(noise_std=0.1, seed=5),
                    surface_torque=ChannelSpec(noise_std=10.0, seed=6))
    b = SensorModel(table_speed=ChannelSpec(noise_std=0.1, seed=5),
                    surface_torque=ChannelSpec(noise_std=99.0, latency_s=0.05, seed=9))
    ha, _ = feed(a.bind(T), truth, truth)
    ha2, _ = feed(a.bind(T), truth, truth)
    hb, _ = feed(b.bind(T), truth, truth)
    assert np.array_equal(ha, ha2)                 # the same seed: the same run
    assert np.array_equal(ha[:, 0], hb[:, 0])      # the torque settings leave speed alone
    c = SensorModel(table_speed=ChannelSpec(noise_std=0.1, seed=4))
    hc, _ = feed(c.bind(T), truth, truth)
    assert not np.array_equal(ha[:, 0], hc[:, 0])


def test_settings_off_the_control_grid_are_refused():
    with pytest.raises(SensorError, match="sensor table_speed: latency_s = 0.015 s must be a "
                                          "whole number"):
        SensorModel(table_speed=ChannelSpec(latency_s=0.015)).bind(T)
    with pytest.raises(SensorError, match="sensor surface_torque: sample period"):
        SensorModel(surface_torque=ChannelSpec(sample_rate_hz=30.0)).bind(T)
    bank = SensorModel().bind(T)
    bank.observe(0, 0.0, 0.0)
    with pytest.raises(ValueError, match="observe tick 1 next, got 3"):
        bank.observe(3, 0.0, 0.0)


def test_a_simulated_run_measured_against_its_own_truth():
    """Noise and latency of the samples a scenario run produced, measured against the run's
    true trajectory at the sample times (as the rig test will do on the published topic)."""
    sc = parse_scenario("""\
case: case2
model: distributed
duration_s: 60.0
speed_setpoint_rpm: 60.0
controller: {law: soft_torque, feedback: truth}
sensors:
  table_speed: {sample_rate_hz: 20.0, latency_s: 0.03, noise_std_rpm: 0.5, seed: 3}
  surface_torque: {sample_rate_hz: 100.0, latency_s: 0.0, noise_std_nm: 200.0,
                   resolution_nm: 5.0, seed: 4}
""")
    res = simulate(scenario=sc)
    rows = lambda times: np.rint(np.asarray(times) / res.dt_s).astype(int)  # noqa: E731
    speed, torque = res.sensed.table_speed_rad_s, res.sensed.surface_torque_nm
    assert 1.0 / np.median(np.diff(speed.sample_time_s)) == pytest.approx(20.0)
    assert 1.0 / np.median(np.diff(torque.sample_time_s)) == pytest.approx(100.0)
    assert np.allclose(speed.delivery_time_s - speed.sample_time_s, 0.03)
    err = speed.value - res.table_speed_rad_s[rows(speed.sample_time_s)]
    assert np.std(err) == pytest.approx(0.5 * 2 * np.pi / 60, rel=0.1)
    err = torque.value - res.surface_torque_nm[rows(torque.sample_time_s)]
    assert np.std(err) == pytest.approx(np.sqrt(200.0 ** 2 + 5.0 ** 2 / 12), rel=0.05)
    assert np.allclose(torque.value / 5.0, np.round(torque.value / 5.0), atol=1e-9)
    # truth feedback: the sensors watched, the controller did not read them
    truth = simulate(scenario=parse_scenario("""\
case: case2
model: distributed
duration_s: 60.0
speed_setpoint_rpm: 60.0
controller: {law: soft_torque}
"""))
    assert np.array_equal(res.data, truth.data)
