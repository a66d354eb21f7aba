"""The observer on the multi_section model: one section per sub-line, one junction per node
(string damping, wall friction), the damping the model lumps on the drive and the bit. Laid
out for the simulation's own step, it inverts the model's very nodes: exact to round-off
when every delay is a whole number of steps (damping along the string, and wall friction
while every node slides); streaming equals batch bit for bit; a node standing still in wall
friction hides its torque (docs/observer.md)."""

from __future__ import annotations

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.control import make_controller
from drill_twin.observer import BitObserver, estimate_bit, line_for_case
from drill_twin.physics import simulate
from drill_twin.physics.string_layout import string_layout
from drill_twin.units import RPM_PER_RAD_S as RPM

C2 = load_case("case2")
# case 2's pipe, HWDP and collars as sections of 1800, 150 and 50 m: multiples of 50 m, so
# with c dt = 50/16 m every sub-line (100 m nodes: 32 steps) is a whole number of steps
WHOLE = C2.with_changes(
    section_lengths_m=(1800.0, 150.0, 50.0),
    section_outer_diameters_m=(C2.pipe_outer_diameter_m, C2.hwdp_outer_diameter_m,
                               C2.collar_outer_diameter_m),
    section_inner_diameters_m=(C2.pipe_inner_diameter_m, C2.hwdp_inner_diameter_m,
                               C2.collar_inner_diameter_m),
    string_damping_nm_s_rad_m=0.05)
DT = 50.0 / (16 * WHOLE.wave_speed_m_s)


def _on_grid(res, est, dt):
    k = np.rint(est.time_s / dt).astype(int)
    assert np.abs(est.time_s - k * dt).max() < 1e-9 * dt
    return (est.bit_speed_rad_s - res.bit_speed_rad_s[k],
            est.bit_torque_nm - res.bit_torque_nm[k], res.time_s[k])


def test_the_line_is_the_models_layout():
    line = line_for_case(WHOLE, "multi_section", DT)
    lay = string_layout(WHOLE, DT)
    assert len(line.sections) == lay.n_lines == 21 and len(line.junctions) == 20
    steps = [s.travel_time_s / DT for s in line.sections]
    assert np.allclose(steps, np.round(steps), atol=1e-9)          # every delay whole
    assert line.travel_time_s == pytest.approx(2000.0 / WHOLE.wave_speed_m_s, rel=1e-12)
    assert line.top_damping_nm_s_rad == pytest.approx(lay.top_damping) and lay.top_damping > 0
    assert line.bit_damping_nm_s_rad == pytest.approx(WHOLE.bha_damping_nm_s_rad
                                                      + lay.bit_damping)
    assert [j.damping_nm_s_rad for j in line.junctions] == pytest.approx(lay.node_damping[1:])
    assert all(j.wall is None for j in line.junctions)              # a vertical well


def test_string_damping_is_inverted_exactly_on_whole_delays():
    res = simulate(WHOLE, "multi_section", table_torque_nm=9250.0, duration_s=20000 * DT,
                   dt_s=DT)
    assert res.summary(0.0).stick_fraction > 0.2                  # it sticks and slips
    est = estimate_bit(line_for_case(WHOLE, "multi_section", DT), res.time_s,
                       res.table_speed_rad_s, res.surface_torque_nm, DT)
    e_w, e_t, _ = _on_grid(res, est, DT)
    assert np.abs(e_w).max() < 1e-9 * np.abs(res.bit_speed_rad_s).max()
    assert np.abs(e_t).max() < 1e-9 * np.abs(res.bit_torque_nm).max()


def test_sliding_wall_friction_is_inverted_exactly_and_a_standing_node_is_not():
    """A deviated well with wall friction, the PI loop at 150 rpm, 50 kN on the bit (at 80 kN
    it sticks and slips: a stick-slip string has standing nodes): while the string starts
    from rest its nodes stand still in the wall friction and the estimate is off by
    thousands of N m; once every node slides (steady rotation, the last 8 s) it is exact."""
    case = WHOLE.with_changes(survey_measured_depths_m=(0.0, 500.0, 1500.0),
                              survey_inclinations_deg=(0.0, 30.0, 60.0),
                              wall_static_friction_coefficient=0.3,
                              wall_coulomb_friction_coefficient=0.25, weight_on_bit_n=50000.0)
    line = line_for_case(case, "multi_section", DT)
    assert sum(j.wall is not None for j in line.junctions) >= 15
    law = make_controller("pi", case, setpoint_rpm=150.0)
    res = simulate(case, "multi_section", controller=law, duration_s=20480 * DT, dt_s=DT,
                   control_period_s=10 * DT)
    assert res.summary().regime == "smooth"
    est = estimate_bit(line, res.time_s, res.table_speed_rad_s, res.surface_torque_nm, DT)
    e_w, e_t, t = _on_grid(res, est, DT)
    late = t > res.time_s[-1] - 8.0
    assert np.abs(e_w[late]).max() < 1e-9 * np.abs(res.bit_speed_rad_s).max()
    assert np.abs(e_t[late]).max() < 1e-9 * np.abs(res.bit_torque_nm).max()
    assert np.abs(e_t[~late]).max() > 1000.0           # the start, nodes standing still
    print(f"wall friction: error at the start up to {np.abs(e_t).max():.0f} N m, "
          f"{np.abs(e_w).max() * RPM:.1f} rpm; steady sliding exact")


def test_streaming_equals_batch_bit_for_bit_on_case_4():
    """Case 4 at dt = 1 ms: 48 sub-lines, fractional remainders, wall friction, the damping
    lumped on the drive."""
    case = load_case("case4")
    law = make_controller("pi", case, setpoint_rpm=60.0)
    res = simulate(case, "multi_section", controller=law, duration_s=6.0, dt_s=1e-3)
    line = line_for_case(case, "multi_section", 1e-3)
    obs = BitObserver(line, 1e-3)
    out = [e for e in (obs.push(t, w, torque) for t, w, torque in zip(
        res.time_s.tolist(), res.table_speed_rad_s.tolist(), res.surface_torque_nm.tolist()))
        if e is not None]
    batch = estimate_bit(line, res.time_s, res.table_speed_rad_s, res.surface_torque_nm, 1e-3)
    got = np.array(out)
    assert len(out) == len(batch) == len(res.time_s) - obs.warmup_samples
    assert np.array_equal(got[:, 1], batch.bit_speed_rad_s)
    assert np.array_equal(got[:, 2], batch.bit_torque_nm)


def test_the_layout_follows_the_sample_period():
    """Sampled at 10 ms the nodes are laid out for 10 ms (3 steps, 95.5 m apart), so every
    line but each section's remainder is a whole number of samples."""
    line = line_for_case(WHOLE, "multi_section", 0.01)
    steps = np.array([s.travel_time_s / 0.01 for s in line.sections])
    assert np.sum(np.abs(steps - np.round(steps)) > 1e-9) <= 3
    assert line.travel_time_s == pytest.approx(line_for_case(WHOLE, "multi_section",
                                                             DT).travel_time_s, rel=1e-12)


def test_observe_inverts_a_multi_section_run_through_its_nodes(tmp_path, capsys):
    """``drill-twin observe --model multi_section`` lays the nodes out for the RUN's period:
    its CSV is the batch estimate of the RUN's samples with that line."""
    from drill_twin.cli.main import main
    from drill_twin.observer import load_surface_run

    case = load_case("case4")
    res = simulate(case, "multi_section", table_torque_nm=30000.0, duration_s=4.0, dt_s=1e-3,
                   output_dt_s=2e-3)                     # a RUN sampled at 500 Hz
    run_csv, out = tmp_path / "run.csv", tmp_path / "est.csv"
    res.to_csv(run_csv)
    assert main(["observe", "--case", "case4", "--model", "multi_section", "--from",
                 str(run_csv), "--out", str(out), "--quiet"]) == 0
    assert "multi_section model" in capsys.readouterr().out
    run = load_surface_run(run_csv)
    want = estimate_bit(line_for_case(case, "multi_section", run.sample_period_s), run.time_s,
                        run.table_speed_rad_s, run.surface_torque_nm, run.sample_period_s)
    assert run.sample_period_s == pytest.approx(2e-3)
    got = np.loadtxt(out, delimiter=",", skiprows=1)
    assert len(got) == len(want)
    np.testing.assert_allclose(got[:, 1], want.bit_speed_rad_s, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(got[:, 2], want.bit_torque_nm, rtol=1e-8, atol=1e-6)
    # the nodes laid out for 1 ms instead would give other numbers
    other = estimate_bit(line_for_case(case, "multi_section", 1e-3), run.time_s,
                         run.table_speed_rad_s, run.surface_torque_nm, run.sample_period_s)
    n = min(len(other), len(want))                # both end with the RUN's last sample
    assert np.abs(other.bit_torque_nm[-n:] - want.bit_torque_nm[-n:]).max() > 1.0
