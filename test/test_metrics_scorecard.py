"""Scorecard metrics against values computed by hand on synthetic signals, and the ranking
rule (docs/scenarios.md, drill_twin/metrics/scorecard.py)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from drill_twin.metrics import RANKED, rank, score, score_result
from drill_twin.metrics.scorecard import severity, suppression_times, windowed_severity


def test_severity_ours_over_the_whole_window():
    assert severity([1.0, 2.0, 3.0]) == 0.5             # (3 - 1) / (2 * 2)
    assert severity([0.0, 0.0]) == math.inf


def test_windowed_severity_is_simulator4ndofs_sliding_index():
    t = np.arange(8.0)                                   # 1 s samples
    w = np.array([1.0, 3.0] * 4)
    s = windowed_severity(t, w, window_s=2.0)            # windows of 2 samples
    assert np.allclose(s, 0.5) and s.size == 7           # (3 - 1) / (2 * 2) each
    s = windowed_severity(np.arange(4.0), [2.0, 2.0, 2.0, 6.0], window_s=3.0)
    assert np.allclose(s, [0.0, 4.0 / (2 * 10.0 / 3)])  # [2,2,2] and [2,2,6]
    assert windowed_severity(np.arange(3.0), [1.0, 2.0, 3.0], window_s=20.0).size == 0


def test_suppression_time_per_event():
    t = np.arange(0.0, 100.5, 0.5)
    w = np.ones_like(t)
    w[(t <= 5.0)] = 0.0                    # stuck from the start until 5 s
    w[(t >= 60.0) & (t <= 62.0)] = 0.0     # and again after the event at 50 s
    assert suppression_times(t, w, (0.0, 50.0), hold_s=20.0) == (5.0, 12.0)
    w[t == 95.0] = 0.0                     # a stick 5 s before the end: not suppressed
    assert suppression_times(t, w, (0.0, 50.0), hold_s=20.0) == (5.0, math.inf)
    assert suppression_times(t, np.ones_like(t), (0.0, 50.0)) == (0.0, 0.0)
    # the first segment ends at the next event: a stick at 45 s leaves only 5 s of hold
    w = np.ones_like(t)
    w[t == 45.0] = 0.0
    assert suppression_times(t, w, (0.0, 50.0), hold_s=20.0) == (math.inf, 0.0)


def test_score_on_synthetic_signals():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    card = score(time_s=t,
                 bit_speed_rad_s=[0.0, 4.0, 0.0, 4.0],
                 setpoint_rad_s=[1.0, 1.0, 4.0, 8.0],
                 surface_torque_nm=[3.0, -4.0, 3.0, -4.0],
                 table_torque_nm=[10.0, -10.0, 9.99, 5.0],
                 table_angle_rad=[0.0, 1.0, 3.0, 6.0],
                 table_torque_limit_nm=10.0, event_times_s=(2.0,), window_s=2.0, hold_s=1.5)
    assert card.severity == (4.0 - 0.0) / (2 * 2.0)
    assert card.windowed_severity_mean == 1.0 and card.windowed_severity_max == 1.0
    assert card.stick_fraction == 0.5
    assert card.event_times_s == (0.0, 2.0)
    # stuck at 0 s (then free 2 s >= 1.5 s until the event) and at 2 s (free 1 s < 1.5 s)
    assert card.suppression_s == (0.0, math.inf) and card.worst_suppression_s == math.inf
    assert card.speed_error_rms_rad_s == math.sqrt((1 + 9 + 16 + 16) / 4)
    assert card.surface_torque_rms_nm == math.sqrt(12.5)
    assert card.surface_torque_peak_nm == 4.0
    assert card.drive_energy_j == 10.0 * 1.0 - 10.0 * 2.0 + 9.99 * 3.0
    assert card.torque_limit_fraction == 0.5
    later = score(t, [0.0, 4.0, 0.0, 4.0], 1.0, 0.0, 0.0, 0.0, 10.0, start_s=2.0, hold_s=1.0)
    assert later.window_start_s == 2.0 and later.stick_fraction == 0.5
    assert later.suppression_s == (2.0,)    # from the run's start, whatever the window
    with pytest.raises(ValueError, match="no samples at or after"):
        score(t, t, t, t, t, t, 1.0, start_s=9.0)


def test_score_result_reads_the_scenario_of_a_run():
    from drill_twin.physics import simulate
    from drill_twin.scenario import parse_scenario

    sc = parse_scenario("case: case2\nmodel: distributed\nduration_s: 40.0\n"
                        "speed_setpoint_rpm: 60.0\nscore_from_s: 10.0\n"
                        "controller: {law: pi}\nevents:\n"
                        "  - {at_s: 20.0, set: {speed_setpoint_rpm: 80.0}}\n")
    res = simulate(scenario=sc, output_dt_s=0.01)
    card = score_result(res)
    sel = res.time_s >= 10.0
    w_set = np.where(res.time_s[sel] < 20.0, 60.0, 80.0) * 2 * np.pi / 60
    assert card.speed_error_rms_rad_s == pytest.approx(
        np.sqrt(np.mean((res.bit_speed_rad_s[sel] - w_set) ** 2)), rel=1e-12)
    assert card.event_times_s == (0.0, 20.0) and card.window_start_s == 10.0
    limit = res.case.gear_ratio * res.case.max_motor_torque_nm
    assert card.torque_limit_fraction == np.mean(np.abs(res.table_torque_nm[sel]) >=
                                                 limit * (1 - 1e-9))


def _card(**values):
    base = score([0.0, 1.0], [1.0, 1.0], 1.0, 0.0, 0.0, 0.0, 1.0)
    return replace(base, **{**{m: 0.0 for m in RANKED}, **values})


def test_ranking_mean_rank_ties_and_failed_runs():
    scores = {
        "a": {"s1": _card(stick_fraction=0.1), "s2": _card(drive_energy_j=5.0)},
        "b": {"s1": _card(stick_fraction=0.2), "s2": None},                 # failed on s2
        "c": {"s1": _card(stick_fraction=0.1), "s2": _card(drive_energy_j=math.inf)},
    }
    ranking = rank(scores)
    # per metric ranks (1 best); ties share: s1 stick a,c = 1.5, b = 3; other s1 metrics all
    # 2; s2: b failed ranks 3 in every metric; energy a 1, c 2 (inf is a number, before a
    # failure); other s2 metrics a, c share 1.5
    m = len(RANKED)
    expected = {"a": (1.5 + 2 * (m - 1) + 1 + 1.5 * (m - 1)) / (2 * m),
                "b": (3 + 2 * (m - 1) + 3 * m) / (2 * m),
                "c": (1.5 + 2 * (m - 1) + 2 + 1.5 * (m - 1)) / (2 * m)}
    assert [(r.controller, r.position) for r in ranking] == [("a", 1), ("c", 2), ("b", 3)]
    for r in ranking:
        assert r.mean_rank == pytest.approx(expected[r.controller], rel=1e-15)
    assert [r.failed_runs for r in ranking] == [0, 0, 1]


def test_ranking_is_deterministic_and_breaks_exact_ties_by_name():
    scores = {"zeta": {"s": _card()}, "alpha": {"s": _card()}}
    assert [r.controller for r in rank(scores)] == ["alpha", "zeta"]
    assert rank(scores) == rank(dict(reversed(list(scores.items()))))
    nan = {"x": {"s": _card(windowed_severity_mean=math.nan)}, "y": {"s": _card()}}
    assert [r.controller for r in rank(nan)] == ["y", "x"]    # undefined ranks last
