"""LiveObserver, the observer on a live stream (what drill_observer does per message, no
DDS): the period learned from the stamps, estimates equal to the batch estimate bit for bit
and stamped t - tau in whole nanoseconds, every bad sample refused, counted and followed by a
fresh history, and sensor channels that arrive apart paired by stamp."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.observer import estimate_bit, line_for_case
from drill_twin.observer.live import LiveObserver
from drill_twin.physics import simulate

CASE = load_case("case2")
LINE = line_for_case(CASE)
PERIOD_NS = 1_000_000


@pytest.fixture(scope="module")
def run():
    """8 s of case 2 in stick-slip at 1 kHz, as stamped samples."""
    res = simulate(CASE, "distributed", table_torque_nm=9250.0, duration_s=8.0, dt_s=1e-3)
    stamps = np.arange(len(res.time_s), dtype=np.int64) * PERIOD_NS
    return stamps, res.table_speed_rad_s, res.surface_torque_nm


def _feed_all(live, stamps, w, torque):
    out = []
    for s, a, b in zip(stamps.tolist(), w.tolist(), torque.tolist()):
        e = live.feed(s, a, b)
        if e is not None:
            out.append(e)
    return np.array(out, dtype=float).reshape(-1, 3)


def _batch(stamps, w, torque):
    return estimate_bit(LINE, stamps / 1e9, w, torque, PERIOD_NS / 1e9)


def test_equals_the_batch_estimate_bit_for_bit_stamped_t_minus_tau(run):
    stamps, w, torque = run
    warned = []
    live = LiveObserver(LINE, lambda kind, text: warned.append(kind))
    got = _feed_all(live, stamps, w, torque)
    batch = _batch(stamps, w, torque)
    assert live.sample_period_s == 1e-3                    # learned from the stamps
    assert len(got) == len(batch) == len(stamps) - live.observer.warmup_samples
    assert np.array_equal(got[:, 1], batch.bit_speed_rad_s)
    assert np.array_equal(got[:, 2], batch.bit_torque_nm)
    delay_ns = round(CASE.wave_travel_time_s * 1e9)
    first = live.observer.warmup_samples
    assert got[:, 0].astype(np.int64).tolist() == (stamps[first:] - delay_ns).tolist()
    assert live.counts["samples"] == len(stamps) and live.counts["estimates"] == len(got)
    assert live.counts["resets"] == 0 and not warned


@pytest.mark.parametrize("kind, bad", [
    ("non_finite", lambda s, w, t: (s, math.nan, t)),
    ("non_finite", lambda s, w, t: (s, w, math.inf)),
    ("not_advancing", lambda s, w, t: (s - 5 * PERIOD_NS, w, t)),
    ("not_advancing", lambda s, w, t: (s - PERIOD_NS, w, t)),      # a repeated stamp
    ("gap", None),                      # samples n to n + 2 lost
    ("irregular", lambda s, w, t: (s - PERIOD_NS // 2, w, t)),
])
def test_a_bad_sample_resets_and_the_stream_goes_on(run, kind, bad):
    """After the bad sample the observer starts afresh, as a new observer would: a
    non-finite sample is dropped, any other starts the new history (its period is learned
    again from the next interval). Nothing of the old history leaks into the new one."""
    stamps, w, torque = run
    warned = []
    live = LiveObserver(LINE, lambda k, text: warned.append((k, text)))
    n = 3000
    _feed_all(live, stamps[:n], w[:n], torque[:n])
    if bad is None:
        n += 3
        bad = lambda s, w, t: (s, w, t)      # noqa: E731 -- the first sample after the gap
    s, a, b = bad(int(stamps[n]), float(w[n]), float(torque[n]))
    assert live.feed(s, a, b) is None
    assert live.counts[kind] == 1 and live.counts["resets"] == 1
    assert warned[-1][0] == kind and "history reset" in warned[-1][1]
    got = _feed_all(live, stamps[n + 1:], w[n + 1:], torque[n + 1:])
    fresh = LiveObserver(LINE)
    if kind != "non_finite":
        fresh.feed(s, a, b)
    assert len(got) > 1000
    assert np.array_equal(got, _feed_all(fresh, stamps[n + 1:], w[n + 1:], torque[n + 1:]))
    if kind == "gap":                         # one reset; then the history is whole again
        assert live.counts["resets"] == 1 and len(got) == len(stamps) - n - \
            live.observer.warmup_samples
    if kind == "non_finite":                  # and that is the batch estimate of the rest
        want = _batch(stamps[n + 1:], w[n + 1:], torque[n + 1:])
        assert np.array_equal(got[:, 1], want.bit_speed_rad_s)
        assert np.array_equal(got[:, 2], want.bit_torque_nm)


def test_time_that_jumps_back_is_followed(run):
    """A stream that restarts from t = 0 (a replay looping): one reset, then estimates of the
    new timeline, equal to a fresh observer's."""
    stamps, w, torque = run
    live = LiveObserver(LINE)
    first = _feed_all(live, stamps, w, torque)
    again = _feed_all(live, stamps, w, torque)
    assert live.counts["not_advancing"] == 1 and live.counts["resets"] == 1
    assert np.array_equal(again, first)


def test_a_rate_too_low_for_the_string_is_refused_and_counted(run):
    stamps, w, torque = run
    live = LiveObserver(LINE)
    step = 100                                         # 10 Hz: below tau/10 = 63 ms
    got = _feed_all(live, stamps[::step], w[::step], torque[::step])
    assert len(got) == 0 and live.observer is None
    assert live.counts["rate_too_low"] == len(stamps[::step]) - 1


def test_channels_that_arrive_apart_are_paired_by_stamp(run):
    """Speed and torque of each sample in separate messages, the torque 7 samples late (as
    sensors with different latencies deliver them), with tick markers that carry neither:
    the estimates equal those of the paired samples."""
    stamps, w, torque = run
    n = len(stamps)
    live = LiveObserver(LINE)
    out = []
    lag = 7
    for k in range(n + lag):
        if k < n:
            out += live.feed_fields(int(stamps[k]), float(w[k]), None)
        if k >= lag:
            j = k - lag
            out += live.feed_fields(int(stamps[j]), None, float(torque[j]))
        out += live.feed_fields(int(stamps[min(k, n - 1)]), None, None)
    want = _feed_all(LiveObserver(LINE), stamps, w, torque)
    assert np.array_equal(np.array(out, dtype=float), want)
    assert live.counts["unpaired"] == 0


def test_a_sample_missing_a_channel_is_dropped_and_counted(run):
    stamps, w, torque = run
    live = LiveObserver(LINE)
    n = 2000
    for k in range(n):
        if k == 1500:                     # the torque of this sample never comes
            live.feed_fields(int(stamps[k]), float(w[k]), None)
            continue
        live.feed_fields(int(stamps[k]), float(w[k]), float(torque[k]))
    assert live.counts["unpaired"] == 1
    assert live.counts["gap"] == 1 and live.counts["resets"] == 1


def test_a_changed_string_restarts_the_history(run):
    stamps, w, torque = run
    live = LiveObserver(LINE)
    _feed_all(live, stamps[:2000], w[:2000], torque[:2000])
    live.set_line(line_for_case(CASE.with_changes(weight_on_bit_n=90000.0)))   # same string
    assert live.counts["resets"] == 0 and live.observer is not None
    other = line_for_case(CASE.with_changes(bha_damping_nm_s_rad=60.0))
    live.set_line(other)
    assert live.counts["resets"] == 1 and live.observer is None and live.line == other
