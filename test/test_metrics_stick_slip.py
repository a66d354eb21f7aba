"""Stick-slip metrics on synthetic signals whose answers are known in closed form."""

import math

import numpy as np
import pytest

from drill_twin.metrics import REGIMES, summarize

DT, PERIOD, STUCK_S, PEAK = 1e-3, 4.0, 1.5, 12.0
SLIP_S = PERIOD - STUCK_S
TABLE = 5.0


def _stick_slip(duration_s=100.0):
    """Per 4 s: stuck (exactly 0) for 1.5 s, then a half-sine slip of peak 12 rad/s."""
    t = np.arange(int(round(duration_s / DT)) + 1) * DT
    phase = np.mod(t, PERIOD)
    w_b = np.where(phase < STUCK_S, 0.0,
                   PEAK * np.sin(np.pi * np.clip(phase - STUCK_S, 0.0, SLIP_S) / SLIP_S))
    return t, np.full_like(t, TABLE), w_b


def test_stick_slip_signal():
    t, w_rt, w_b = _stick_slip()
    s = summarize(t, w_rt, w_b, start_s=52.0)   # 12 whole periods, each starting stuck
    assert s.regime == "stick_slip"
    assert s.stick_fraction == pytest.approx(STUCK_S / PERIOD, rel=1e-3)
    # stick onsets inside the window at 56, 60, ..., 100 s
    assert s.stick_cycles == 12 and s.stick_period_s == pytest.approx(PERIOD, rel=1e-6)
    mean_b = PEAK * (2.0 / math.pi) * SLIP_S / PERIOD
    assert s.mean_bit_speed_rad_s == pytest.approx(mean_b, rel=1e-3)
    assert s.mean_table_speed_rad_s == pytest.approx(TABLE)
    assert s.bit_speed_min_rad_s == 0.0 and s.bit_speed_max_rad_s == pytest.approx(PEAK, rel=1e-6)
    assert s.severity == pytest.approx(PEAK / (2.0 * mean_b), rel=1e-3)
    assert s.peak_ratio == pytest.approx(PEAK / TABLE, rel=1e-6)


def test_default_window_is_the_second_half():
    t, w_rt, w_b = _stick_slip()
    s = summarize(t, w_rt, w_b)
    assert s.window_start_s == pytest.approx(50.0) and s.window_end_s == pytest.approx(100.0)
    # stuck 52-53.5, ..., 96-97.5 (12 x 1.5 s) and the last sample, of 50 s
    assert s.stick_fraction == pytest.approx(18.0 / 50.0, rel=1e-3)
    assert s.stick_cycles == 13   # onsets at 52, 56, ..., 100 s


def test_window_start():
    t, w_rt, w_b = _stick_slip()
    s = summarize(t, w_rt, w_b, start_s=0.0)
    assert s.window_start_s == 0.0 and s.stick_cycles == 25   # onsets at 4, 8, ..., 100 s
    with pytest.raises(ValueError, match="start_s"):
        summarize(t, w_rt, w_b, start_s=200.0)


def test_smooth_signal():
    t = np.arange(0, 60.0, DT)
    s = summarize(t, np.full_like(t, 10.0), 10.0 + 2.0 * np.sin(2.0 * t))
    assert s.regime == "smooth" and s.stick_fraction == 0.0 and s.stick_cycles == 0
    assert math.isnan(s.stick_period_s)
    assert s.severity == pytest.approx(2.0 * 2.0 / (2.0 * 10.0), rel=1e-2)


def test_stopped():
    t = np.arange(0, 10.0, DT)
    zero = np.zeros_like(t)
    assert summarize(t, np.full_like(t, 3.0), zero).regime == "stopped"   # bit never frees
    assert summarize(t, zero, zero).regime == "stopped"
    # a table that only rocks back and forth about zero is stopped too
    assert summarize(t, 1e-3 * np.sin(t), zero + 1e-3 * np.sin(3 * t)).regime == "stopped"
    assert set(REGIMES) == {"smooth", "stick_slip", "stopped"}


def test_stick_band():
    """A slow dip to 5e-4 rad/s is "stuck" with the default 1e-3 band, not with 1e-4."""
    t = np.arange(0, 20.0, DT)
    w_b = 3.0 + 3.0 * np.cos(2 * np.pi * t / 5.0) + 5e-4
    assert summarize(t, np.full_like(t, 3.0), w_b).regime == "stick_slip"
    s = summarize(t, np.full_like(t, 3.0), w_b, stick_band_rad_s=1e-4)
    assert s.regime == "smooth" and s.stick_fraction == 0.0


def test_lines_are_in_rpm():
    t, w_rt, w_b = _stick_slip()
    text = "\n".join(summarize(t, w_rt, w_b).lines())
    assert f"{TABLE * 60 / (2 * math.pi):.2f} rpm" in text        # 47.75 rpm
    assert f"{PEAK * 60 / (2 * math.pi):.2f} rpm" in text
    assert "stick_slip" in text and "4.00 s" in text


def test_bad_series():
    t = np.arange(10) * 0.1
    with pytest.raises(ValueError):
        summarize(t, t, t[:-1])
    with pytest.raises(ValueError):
        summarize([], [], [])
