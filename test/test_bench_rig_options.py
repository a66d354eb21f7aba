"""bench_rig's real-time plan from its options (the benchmark itself runs in make bench)."""

from benchmarks.bench_rig import realtime_runs


def test_side_s_0_skips_the_other_executor_not_the_floor():
    assert realtime_runs(60.0, 0.0, "events") == (60.0, [("events", 60.0)])


def test_the_default_plan_and_skipping_the_real_time_part():
    assert realtime_runs(60.0, 20.0, "events") == (20.0, [("events", 60.0), ("single", 20.0)])
    assert realtime_runs(0.0, 20.0, "events") == (0.0, [])
