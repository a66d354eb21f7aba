"""Scorecard metrics against values computed by hand on synthetic signals, the metric table,
and the ranking rule: verdicts, score weights, places, PI ratios (docs/scorecard.md,
drill_twin/metrics/)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from drill_twin.metrics import (Objective, Scorecard, Verdict, place, rank, ratios, run_score,
                                score, score_result, verdict)
from drill_twin.metrics.ranking import PRIMARY_WEIGHTS
from drill_twin.metrics.scorecard import suppression_times, windowed_severity
from drill_twin.metrics.stick_slip import severity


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
    """A scored run with every metric of a clean one (no stick, on the set-point) and the
    given ones: set-point RMS 10 rad/s, torque limit 1000 N m, 100 s scored."""
    base = score([0.0, 100.0], [10.0, 10.0], 10.0, 0.0, 0.0, 0.0, 1000.0)
    clean = {"windowed_severity_mean": 0.0, "windowed_severity_max": 0.0, "severity": 0.0,
             "stick_fraction": 0.0, "speed_error_rms_rad_s": 0.0, "drive_energy_j": 0.0,
             "surface_torque_rms_nm": 0.0, "torque_limit_fraction": 0.0,
             "longest_stick_s": 0.0, "longest_stick_from_s": math.nan}
    return replace(base, **{**clean, **values})


def test_one_severity_for_the_summary_and_the_scorecard():
    """The whole-window severity has one copy (metrics.stick_slip.severity)."""
    from drill_twin.metrics import summarize
    from drill_twin.metrics.stick_slip import severity as one

    t = np.arange(6.0)
    w = np.array([0.0, 2.0, 4.0, 0.0, 2.0, 4.0])
    assert severity is one
    assert summarize(t, w, w, start_s=0.0).severity == score(t, w, 2.0, 0, 0, 0, 1.0).severity \
        == (4.0 - 0.0) / (2 * 2.0)


def test_longest_stick_counts_consecutive_stuck_samples():
    from drill_twin.metrics.scorecard import longest_stick

    t = np.arange(0.0, 10.0, 0.5)
    w = np.ones_like(t)
    w[2:5] = 0.0             # 3 samples
    w[8:14] = 0.0            # 6 samples: 3 s
    assert longest_stick(t, w) == 3.0
    assert longest_stick(t, np.ones_like(t)) == 0.0
    from drill_twin.metrics.scorecard import stick_stretch

    assert stick_stretch(t, w) == (3.0, 4.0)         # samples 8 to 13 start at 4 s
    card = score(t, w, 1.0, 0.0, 0.0, 0.0, 1.0, start_s=5.0)
    assert card.longest_stick_s == 2.0      # samples 10 to 13 in the window from 5 s
    assert card.longest_stick_from_s == 5.0


def test_metric_table_is_the_scorecards_fields_and_the_csv_columns():
    from dataclasses import fields

    from drill_twin.evaluate.tables import AXIAL_CSV_COLUMNS, CSV_COLUMNS
    from drill_twin.metrics.table import CONTEXT, METRICS, TORSIONAL_METRICS

    names = [m.name for m in METRICS]
    assert {f.name for f in fields(Scorecard)} == set(names) | set(CONTEXT)
    first = AXIAL_CSV_COLUMNS.index(names[0])
    assert list(AXIAL_CSV_COLUMNS[first:first + len(names)]) == names
    # without an axial run: the same columns less the axial metrics'
    torsional = [m.name for m in TORSIONAL_METRICS]
    assert list(CSV_COLUMNS[first:first + len(torsional)]) == torsional
    assert [c for c in AXIAL_CSV_COLUMNS if c in CSV_COLUMNS] == list(CSV_COLUMNS)


def test_verdicts_from_the_objective():
    goal = Objective(max_stick_fraction=0.05, max_speed_error_rms_rad_s=1.0,
                     max_torque_limit_fraction=0.2)
    assert verdict(_card(), goal) == Verdict("drilled")
    v = verdict(_card(stick_fraction=0.1, speed_error_rms_rad_s=2.0), goal)
    assert v.state == "did_not_drill"
    assert v.reason == ("stuck 10.0 % of the time (> 5 %); bit-speed error 19.1 rpm RMS "
                        "(> 9.54930 rpm)".replace("9.54930", f"{60 / (2 * math.pi):g}"))
    assert verdict(_card(torque_limit_fraction=0.5), goal).reason == \
        "at the torque limit 50.0 % of the time (> 20 %)"
    stuck = verdict(_card(windowed_severity_mean=math.inf, windowed_severity_max=math.inf,
                          longest_stick_s=35.0, longest_stick_from_s=60.0,
                          stick_fraction=0.4), goal)
    assert stuck.state == "stuck"
    assert stuck.reason == ("the bit did not turn for 35.0 s from t = 60.0 s (a whole 20 s "
                            "window)")
    # a scored window shorter than one index window: ours decides
    short = _card(windowed_severity_mean=math.nan, windowed_severity_max=math.nan,
                  severity=math.inf)
    assert verdict(short, goal).state == "stuck"
    assert verdict(None, goal) == Verdict("failed")


def test_score_weights_and_normalisation():
    card = _card(windowed_severity_mean=0.5, stick_fraction=0.1, speed_error_rms_rad_s=2.0,
                 drive_energy_j=3.0e5, surface_torque_rms_nm=400.0)
    s = run_score(card)
    # severity 0.5, stick 0.1, error 2 / 10; power 3e5 / (1000 * 10 * 100); torque 400 / 1000
    assert s.primary == pytest.approx(0.4 * 0.5 + 0.3 * 0.1 + 0.3 * 0.2, rel=1e-12)
    assert s.secondary == pytest.approx(0.1 * 0.3 + 0.1 * 0.4, rel=1e-12)
    assert s.total == s.primary + s.secondary
    assert sum(PRIMARY_WEIGHTS.values()) == pytest.approx(1.0)
    # no full index window: ours stands in
    short = run_score(_card(windowed_severity_mean=math.nan, severity=0.25))
    assert short.primary == pytest.approx(0.4 * 0.25)


def test_runs_that_drill_rank_above_every_run_that_does_not():
    goal = Objective()
    cards = {
        "steady": _card(windowed_severity_mean=0.9),          # drills, poorly
        "best": _card(windowed_severity_mean=0.1),
        "idle": _card(stick_fraction=1.0, windowed_severity_mean=math.inf,
                      windowed_severity_max=math.inf, longest_stick_s=80.0,
                      drive_energy_j=0.0),                     # never turns, spends nothing
        "cheap": _card(stick_fraction=0.2),                    # misses the stick bound
        "crashed": None,
    }
    order = place(cards, goal)
    assert [(p.controller, p.position, p.verdict.state) for p in order] == [
        ("best", 1, "drilled"), ("steady", 2, "drilled"), ("cheap", 3, "did_not_drill"),
        ("idle", 4, "stuck"), ("crashed", 5, "failed")]
    assert order[3].score is None and order[4].score is None


def test_overall_ranking_counts_scenarios_drilled_first():
    goal = Objective()
    good, bad = _card(), _card(stick_fraction=0.5)
    placings = {
        "s1": place({"a": _card(windowed_severity_mean=0.2), "b": good}, goal),
        "s2": place({"a": good, "b": bad}, goal),
        "s3": place({"a": _card(windowed_severity_mean=0.3), "b": _card(
            windowed_severity_mean=0.2)}, goal),
    }
    ranking = rank(placings)
    # a drilled all three (places 2, 1, 2); b two (1, 2, 1): a first, though b's mean is lower
    assert [(r.controller, r.drilled, r.mean_position) for r in ranking] == [
        ("a", 3, 5 / 3), ("b", 2, 4 / 3)]
    assert rank(dict(reversed(list(placings.items())))) == ranking


def test_ratios_to_the_stiff_pi():
    pi = _card(windowed_severity_mean=1.2, drive_energy_j=4.0e6)
    soft = _card(windowed_severity_mean=0.06, drive_energy_j=3.0e6)
    sev, energy = ratios(soft, pi)
    assert sev == pytest.approx(0.05) and energy == pytest.approx(0.75)
    stuck_pi = _card(windowed_severity_mean=math.inf, drive_energy_j=4.0e6)
    assert math.isnan(ratios(soft, stuck_pi)[0])          # no infinities: undefined
    assert all(math.isnan(r) for r in ratios(None, pi))
