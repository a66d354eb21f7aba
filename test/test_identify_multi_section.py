"""``identify`` on multi_section strings (case 4): the bit-rock friction from a noisy
stick-slip run, the wall friction from an off-bottom run, the static wall friction refused by
a run in which the string never stands; the errors are stated here.

The replays start where the observer's reconstruction of the whole string is exact (no wall
node stood within reach) or at rest; the starting values come from a scan of each key (the
observer cannot read the bit's stops through the standing bottom of the string)."""

import numpy as np
import pytest

from drill_twin.calibration import identify
from drill_twin.case import load_case
from drill_twin.cli.main import main
from drill_twin.observer.runs import SurfaceRun
from drill_twin.physics import simulate

CASE4 = load_case("case4")
SPEED_NOISE, TORQUE_NOISE = 0.05, 50.0       # 0.48 rpm, 50 N m
FRICTION = ("static_friction_coefficient", "coulomb_friction_coefficient",
            "friction_decay_s_rad")
WALL = ("wall_coulomb_friction_coefficient", "wall_static_friction_coefficient")


def _noisy(res, seed, skip=0):
    rng = np.random.default_rng(seed)
    n = res.time_s.size - skip
    return SurfaceRun(res.time_s[skip:],
                      res.table_speed_rad_s[skip:] + rng.normal(0, SPEED_NOISE, n),
                      res.surface_torque_nm[skip:] + rng.normal(0, TORQUE_NOISE, n), 1e-3,
                      "synthetic", {})


def _by_name(fit):
    return {k.name: k for k in fit.keys}


def test_bit_friction_from_a_noisy_stick_slip_run():
    """20 s of stick-slip from rest (26 kN m), a start 10-20 % off the truth (0.8, 0.5,
    0.9). Stated errors: mu_sb within 0.01, mu_cb within 0.005, gamma_b within 0.1 s/rad
    (measured 0.805, 0.4999, 0.906; over 30 s 0.797, 0.4998, 0.847: the intervals are local,
    mu_sb and gamma_b trade off along a curved valley); the residual within 1.5 times the
    torque noise."""
    res = simulate(CASE4, "multi_section", table_torque_nm=26000.0, duration_s=20.0, dt_s=1e-3)
    assert res.summary().regime == "stick_slip"
    start = CASE4.with_changes(static_friction_coefficient=0.72,
                               coulomb_friction_coefficient=0.55, friction_decay_s_rad=1.0)
    fit = identify(start, "multi_section", _noisy(res, seed=7), FRICTION)
    got = _by_name(fit)
    assert all(k.determined for k in fit.keys), [k.reason for k in fit.keys]
    assert abs(got["static_friction_coefficient"].value - 0.8) < 0.01
    assert abs(got["coulomb_friction_coefficient"].value - 0.5) < 0.005
    assert abs(got["friction_decay_s_rad"].value - 0.9) < 0.1
    assert TORQUE_NOISE < fit.rms["surface torque"] < 1.5 * TORQUE_NOISE
    assert fit.rms_start["surface torque"] > 5 * fit.rms["surface torque"]


def test_wall_friction_from_an_off_bottom_run():
    """The driller's off-bottom rotation (no weight on bit) from rest at 20 kN m, 20 s: the
    Coulomb wall coefficient sets most of the rotating torque, the static one the torque
    that breaks the string free. Stated errors: 0.001 and 0.01 (measured 0.20001 and
    0.253, from a start of 0.18 and 0.28)."""
    case = CASE4.with_changes(weight_on_bit_n=0.0)
    res = simulate(case, "multi_section", table_torque_nm=20000.0, duration_s=20.0, dt_s=1e-3)
    start = case.with_changes(wall_coulomb_friction_coefficient=0.18,
                              wall_static_friction_coefficient=0.28)
    fit = identify(start, "multi_section", _noisy(res, seed=11), WALL)
    got = _by_name(fit)
    assert all(k.determined for k in fit.keys), [k.reason for k in fit.keys]
    assert abs(got["wall_coulomb_friction_coefficient"].value - 0.2) < 0.001
    assert abs(got["wall_static_friction_coefficient"].value - 0.25) < 0.01
    assert fit.rms["surface torque"] < 1.5 * TORQUE_NOISE


def test_a_string_that_never_stands_does_not_show_its_static_wall_friction():
    """The same off-bottom rotation from 12 s on (after the start, sliding everywhere): the
    static wall coefficient is refused with the reason, the Coulomb one found."""
    case = CASE4.with_changes(weight_on_bit_n=0.0)
    res = simulate(case, "multi_section", table_torque_nm=20000.0, duration_s=24.0, dt_s=1e-3)
    start = case.with_changes(wall_coulomb_friction_coefficient=0.18,
                              wall_static_friction_coefficient=0.28)
    fit = identify(start, "multi_section", _noisy(res, seed=5, skip=12000), WALL)
    got = _by_name(fit)
    static = got["wall_static_friction_coefficient"]
    assert not static.determined and "slides everywhere" in static.reason
    assert fit.case.wall_static_friction_coefficient == 0.28            # kept, not invented
    assert abs(got["wall_coulomb_friction_coefficient"].value - 0.2) < 0.001


def test_cli_identify_multi_section_writes_a_case_that_loads(tmp_path, capsys):
    run = tmp_path / "run.csv"
    assert main(["simulate", "--case", "case4", "--model", "multi_section", "--table-torque",
                 "26000", "--duration", "15", "--out", str(run)]) == 0
    from drill_twin.case import case_path

    source = tmp_path / "start.yaml"
    text = case_path("case4").read_text()
    assert "coulomb_friction_coefficient: 0.5   #" in text
    source.write_text(text.replace("coulomb_friction_coefficient: 0.5   #",
                                   "coulomb_friction_coefficient: 0.45  #"))
    out = tmp_path / "fitted.yaml"
    capsys.readouterr()
    assert main(["identify", "--case", str(source), "--model", "multi_section", "--from",
                 str(run), "--fit", "coulomb_friction_coefficient", "--out", str(out),
                 "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "coulomb_friction_coefficient" in printed and "95 %" in printed
    fitted = load_case(out)
    assert abs(fitted.coulomb_friction_coefficient - 0.5) < 1e-3
    assert fitted.section_lengths_m == CASE4.section_lengths_m     # the rest as it was


def test_the_observers_bit_gives_starting_values_without_wall_friction():
    """Without wall friction the observer sees the bit exactly, so its equation (the model's
    bit inertia, and T_ab net of C_eb plus the last half sub-line's string damping) gives
    starting values close to the truth (0.8, 0.5, 0.9, C_eb 81.1); measured 0.794, 0.498,
    0.86, 82.9 from a clean 30 s stick-slip run."""
    from drill_twin.calibration.initial import friction_start

    case = CASE4.with_changes(wall_static_friction_coefficient=0.0,
                              wall_coulomb_friction_coefficient=0.0)
    res = simulate(case, "multi_section", table_torque_nm=10000.0, duration_s=30.0, dt_s=1e-3)
    run = SurfaceRun(res.time_s, res.table_speed_rad_s, res.surface_torque_nm, 1e-3, "clean", {})
    guess = friction_start(case, run, model="multi_section", dt_s=1e-3)
    assert abs(guess["static_friction_coefficient"] - 0.8) < 0.01
    assert abs(guess["coulomb_friction_coefficient"] - 0.5) < 0.005
    assert abs(guess["friction_decay_s_rad"] - 0.9) < 0.1
    assert abs(guess["bha_damping_nm_s_rad"] - case.bha_damping_nm_s_rad) < 0.05 * 81.1
