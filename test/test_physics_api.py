"""simulate() and its result: arrays, metadata, CSV, summary, decimation, inputs and errors."""

import math

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.physics import DtError, SimResult, check_dt, max_dt_s, simulate
from drill_twin.physics.result import COLUMNS

CSV_HEADER = "time_s,table_speed_rad_s,bit_speed_rad_s,bit_torque_nm,surface_torque_nm"
MODELS = ("lumped", "distributed")


@pytest.fixture(scope="module")
def case2():
    return load_case("case2")


@pytest.fixture(scope="module", params=MODELS)
def run(request, case2):
    return simulate(case2, model=request.param, table_torque_nm=9250.0, duration_s=20.0,
                    dt_s=1e-3)


def test_the_issue_example_works():
    from drill_twin.physics import load_case as physics_load_case

    res = simulate(physics_load_case("case2"), model="distributed", table_torque_nm=9250.0,
                   duration_s=2.0, dt_s=1e-3)
    for name in ("time_s", "table_speed_rad_s", "bit_speed_rad_s", "bit_torque_nm"):
        assert isinstance(getattr(res, name), np.ndarray)


def test_result_arrays_and_metadata(run, case2):
    assert isinstance(run, SimResult)
    n = 20001
    for name in COLUMNS:
        values = getattr(run, name)
        assert isinstance(values, np.ndarray) and values.shape == (n,), name
        assert np.all(np.isfinite(values)), name
    assert np.array_equal(run.time_s, np.arange(n) * 1e-3)
    assert run.case is case2 and run.dt_s == 1e-3 and run.model in MODELS
    assert run.controller is None
    assert run.duration_s == pytest.approx(20.0)
    assert np.all(run.table_torque_nm == 9250.0)
    # starts from rest, untwisted, bit stuck
    assert run.table_speed_rad_s[0] == run.bit_speed_rad_s[0] == run.bit_torque_nm[0] == 0.0
    with pytest.raises(AttributeError):
        run.no_such_column


def test_angles_integrate_the_speeds(run):
    """theta(t) is the time integral of w (trapezoid, as the step integrates it)."""
    t, w = run.time_s, run.table_speed_rad_s
    theta = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(t) * (w[1:] + w[:-1]))])
    assert np.abs(run.table_angle_rad - theta).max() < 1e-9 * np.abs(theta).max()


def test_csv_header_and_values_round_trip(run, tmp_path):
    path = run.to_csv(tmp_path / "run.csv")
    lines = path.read_text().splitlines()
    assert lines[0] == CSV_HEADER
    assert len(lines) == run.time_s.size + 1
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    for i, name in enumerate(CSV_HEADER.split(",")):
        expected = getattr(run, name)
        assert np.allclose(data[:, i], expected, rtol=1e-8, atol=1e-8 * np.abs(expected).max())


def test_summary_fields(run):
    s = run.summary()
    assert s.regime == "stick_slip"
    assert s.window_start_s == pytest.approx(10.0) and s.window_end_s == pytest.approx(20.0)
    late = run.time_s >= 10.0
    assert s.mean_table_speed_rad_s == pytest.approx(run.table_speed_rad_s[late].mean())
    assert s.bit_speed_min_rad_s == 0.0
    assert s.bit_speed_max_rad_s == run.bit_speed_rad_s[late].max()
    assert 0.0 < s.stick_fraction < 1.0 and s.severity > 0 and s.stick_cycles >= 1
    assert set(s.to_dict()) >= {"mean_table_speed_rad_s", "bit_speed_min_rad_s",
                                "bit_speed_max_rad_s", "stick_fraction", "severity", "regime"}
    text = "\n".join(s.lines())
    assert "rpm" in text and "stick_slip" in text
    assert run.summary(start_s=15.0).window_start_s == pytest.approx(15.0)


@pytest.mark.parametrize("model", MODELS)
def test_decimated_output_is_the_full_run_at_those_times(case2, model):
    full = simulate(case2, model=model, table_torque_nm=9250.0, duration_s=10.05, dt_s=1e-3)
    thin = simulate(case2, model=model, table_torque_nm=9250.0, duration_s=10.05, dt_s=1e-3,
                    output_dt_s=0.1)
    assert thin.data.shape == (101, len(COLUMNS))
    assert np.array_equal(thin.data, full.data[::100])
    assert thin.time_s[-1] == pytest.approx(10.0)


@pytest.mark.parametrize("model", MODELS)
def test_torque_as_a_function_of_time(case2, model):
    """Vectorised and scalar-only functions give the same run; step k holds T(t_k + dt/2)."""
    def vectorised(t):
        return 9000.0 + 1500.0 * np.sin(0.7 * t)

    def scalar_only(t):
        return 9000.0 + 1500.0 * math.sin(0.7 * t)

    a = simulate(case2, model=model, table_torque_nm=vectorised, duration_s=5.0)
    b = simulate(case2, model=model, table_torque_nm=scalar_only, duration_s=5.0)
    assert np.array_equal(a.data, b.data)
    assert np.allclose(a.table_torque_nm, vectorised(a.time_s + 0.5e-3), rtol=1e-15, atol=0.0)
    c = simulate(case2, model=model, table_torque_nm=9000.0, duration_s=5.0)
    assert not np.array_equal(a.bit_speed_rad_s, c.bit_speed_rad_s)


def test_a_case_name_is_accepted(case2):
    a = simulate("case2", model="lumped", table_torque_nm=9250.0, duration_s=1.0)
    b = simulate(case2, model="lumped", table_torque_nm=9250.0, duration_s=1.0)
    assert np.array_equal(a.data, b.data)


def test_progress_is_reported_up_to_done(case2):
    seen = []
    simulate(case2, model="lumped", table_torque_nm=9250.0, duration_s=600.0,
             output_dt_s=1.0, progress=seen.append)
    assert len(seen) >= 2 and seen == sorted(seen) and seen[-1] == 1.0


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("name", ["case1", "case2", "case3"])
def test_the_largest_allowed_dt_runs_without_blowing_up(model, name):
    case = load_case(name)
    limit = max_dt_s(case, model)
    assert check_dt(case, model, limit) == limit
    res = simulate(case, model=model, table_torque_nm=9250.0, duration_s=200 * limit,
                   dt_s=limit)
    assert np.all(np.isfinite(res.data))
    # bounded: no faster than the free-spinning steady speed T_rt / C_ms
    assert np.abs(res.table_speed_rad_s).max() < 9250.0 / case.drive_damping_nm_s_rad
    assert np.abs(res.bit_speed_rad_s).max() < 5 * 9250.0 / case.drive_damping_nm_s_rad


@pytest.mark.parametrize("model", MODELS)
def test_too_large_dt_is_a_clear_error(case2, model):
    limit = max_dt_s(case2, model)
    with pytest.raises(DtError) as info:
        simulate(case2, model=model, table_torque_nm=9250.0, duration_s=10.0, dt_s=1.5 * limit)
    message = str(info.value)
    assert "too large" in message and "at most" in message and f"{limit:.4g}" in message
    assert "case2_2000m" in message and model in message


@pytest.mark.parametrize("dt", [0.0, -1e-3, float("nan"), float("inf"), "fast", None])
def test_bad_dt(case2, dt):
    with pytest.raises(DtError, match="dt_s"):
        simulate(case2, model="lumped", table_torque_nm=9250.0, duration_s=1.0, dt_s=dt)


@pytest.mark.parametrize("duration", [0.0, -5.0, float("nan"), float("inf"), "10", True, None])
def test_bad_duration(case2, duration):
    with pytest.raises(ValueError, match="duration_s"):
        simulate(case2, model="lumped", table_torque_nm=9250.0, duration_s=duration)


def test_duration_and_output_interval_must_be_whole_steps(case2):
    with pytest.raises(ValueError, match="whole number of steps"):
        simulate(case2, model="lumped", table_torque_nm=9250.0, duration_s=1.0005, dt_s=1e-3)
    with pytest.raises(ValueError, match="output_dt_s"):
        simulate(case2, model="lumped", table_torque_nm=9250.0, duration_s=1.0, dt_s=1e-3,
                 output_dt_s=0.0015)
    with pytest.raises(ValueError, match="output_dt_s"):
        simulate(case2, model="lumped", table_torque_nm=9250.0, duration_s=1.0,
                 output_dt_s=-1.0)


def test_numpy_scalars_are_numbers(case2):
    res = simulate(case2, model="lumped", table_torque_nm=np.float32(9250.0),
                   duration_s=np.int64(2), dt_s=np.float64(1e-3))
    assert res.time_s[-1] == pytest.approx(2.0)


@pytest.mark.parametrize("torque", [float("nan"), float("inf"), "9250", True, [9250.0]])
def test_bad_constant_torque(case2, torque):
    with pytest.raises(ValueError, match="table_torque_nm"):
        simulate(case2, model="lumped", table_torque_nm=torque, duration_s=1.0)


@pytest.mark.parametrize("fn", [lambda t: float("nan"), lambda t: "much", lambda t: None])
def test_bad_torque_function(case2, fn):
    with pytest.raises(ValueError, match="table_torque_nm"):
        simulate(case2, model="lumped", table_torque_nm=fn, duration_s=1.0)


def test_exactly_one_input(case2):
    with pytest.raises(ValueError, match="exactly one"):
        simulate(case2, model="lumped", duration_s=1.0)


def test_unknown_model(case2):
    from drill_twin.physics import MODELS as ALL_MODELS

    with pytest.raises(ValueError, match=f"model must be one of {', '.join(ALL_MODELS)}"):
        simulate(case2, model="hybrid", table_torque_nm=9250.0, duration_s=1.0)


@pytest.mark.parametrize("model", MODELS)
def test_reversed_torque_gives_the_mirror_run(case2, model):
    """Sign conventions: friction opposes motion either way, so -T_rt mirrors every signal."""
    ahead = simulate(case2, model=model, table_torque_nm=9250.0, duration_s=30.0)
    back = simulate(case2, model=model, table_torque_nm=-9250.0, duration_s=30.0)
    assert np.array_equal(ahead.time_s, back.time_s)
    assert np.array_equal(ahead.data[:, 1:], -back.data[:, 1:])
    assert ahead.summary().regime == "stick_slip"


# the models with explicit (Heun) ends; the wave models integrate their ends against the
# line impedance, which no damper makes unstable (test_physics_wave_ends.py)
EXPLICIT_ENDS = [m for m in MODELS if m not in ("distributed", "multi_section")]


@pytest.mark.parametrize("model", EXPLICIT_ENDS)
def test_dt_limit_guards_a_real_instability(model, monkeypatch):
    """With a stiff drive damper, Heun diverges beyond 2/rate; the guard (0.5/rate) refuses it."""
    import drill_twin.physics.plant as plant_module

    stiff = load_case("case2").with_changes(drive_damping_nm_s_rad=2.0e5)
    limit = max_dt_s(stiff, model)
    with pytest.raises(DtError):
        simulate(stiff, model=model, table_torque_nm=9250.0, duration_s=400 * 5 * limit,
                 dt_s=5 * limit)
    monkeypatch.setattr(plant_module, "check_dt", lambda case, model, dt: float(dt))
    unguarded = plant_module.Plant(stiff, model, 5 * limit)
    unguarded.step(9250.0, 400)
    assert not abs(unguarded.table_speed_rad_s) < 1.0      # blown up (huge or nan)
    guarded = plant_module.Plant(stiff, model, limit)
    guarded.step(9250.0, 400 * 5)
    assert abs(guarded.table_speed_rad_s) < 9250.0 / 2.0e5 * 1.01
