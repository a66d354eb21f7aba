"""The autodriller in a scenario: the offline run equals a hand-driven Plant with the torque
law and the autodriller, bit for bit; its axial metrics, the drilling-ahead objective and the
scorecard's axial columns; the scenario file's checks."""

import csv
import io
import math
from types import SimpleNamespace

import numpy as np
import pytest

from drill_twin.control import Autodriller, make_controller
from drill_twin.metrics import Objective, score, score_result, verdict
from drill_twin.physics import simulate
from drill_twin.physics.plant import Plant
from drill_twin.scenario import ScenarioError, parse_scenario

CASE5 = "case5_axial_torsional_2000m"


def _scenario(autodriller="weight_on_bit_n: 100000.0", objective="", duration=20.0,
              case=CASE5, model="lumped_axial", score_from=10.0):
    return parse_scenario(f"""
name: ad
case: {case}
model: {model}
duration_s: {duration}
speed_setpoint_rpm: 60.0
score_from_s: {score_from}
controller: {{law: soft_torque, control_period_s: 0.01}}
autodriller: {{{autodriller}}}
objective: {{max_speed_error_rms_rpm: 30.0{objective}}}
""", source="ad.yaml")


def test_the_offline_run_is_a_hand_driven_plant_with_both_loops_bit_for_bit():
    sc = _scenario()
    res = simulate(scenario=sc, output_dt_s=0.01)
    # the same run by hand: each period both laws read the state, then the plant steps
    plant = Plant(sc.case, "lumped_axial", 1e-3)
    ctl = make_controller("soft_torque", sc.case, setpoint_rpm=60.0)
    ad = Autodriller(sc.case, "wob", 100e3, speed_setpoint_rpm=60.0)
    rows = []
    for _ in range(2000):
        surface, _ = plant.torques_nm()
        hoist = ad.update(plant.hook_load_n, plant.weight_on_bit_n, 0.01)
        rows.append((plant.bit_speed_rad_s, plant.weight_on_bit_n, plant.hook_load_n, hoist))
        torque = sc.case.gear_ratio * ctl.update(plant.table_speed_rad_s, surface, 0.01)
        plant.step(torque, 10, hoist_speed_m_s=hoist)
    rows = np.array(rows)
    assert np.array_equal(res.bit_speed_rad_s[:-1], rows[:, 0])
    assert np.array_equal(res.extras["weight_on_bit_n"][:-1], rows[:, 1])
    assert np.array_equal(res.extras["hook_load_n"][:-1], rows[:, 2])
    # the block speed in force at each sample (as /drill/axial_states gives it): the command
    # of the period that ends there; at t = 0 the case's
    assert np.array_equal(res.extras["hoist_speed_m_s"][1:], rows[:, 3])
    assert res.extras["hoist_speed_m_s"][0] == sc.case.block_speed_m_s
    assert res.bit_speed_rad_s[-1] == plant.bit_speed_rad_s
    # it did lower the block and load the bit (else the comparison says little)
    assert rows[-1, 3] > 0 and rows[-1, 1] > 50e3
    assert res.meta["autodriller"]["mode"] == "wob"


def test_the_axial_metrics_and_the_drilling_ahead_objective():
    sc = _scenario(objective=", min_rop_m_h: 10.0", duration=60.0, score_from=40.0)
    res = simulate(scenario=sc, output_dt_s=0.01)
    card = score_result(res)
    sel = res.time_s >= 40.0
    v, w = res.extras["bit_axial_velocity_m_s"][sel], res.extras["weight_on_bit_n"][sel]
    assert card.rop_mean_m_s == pytest.approx(np.mean(v), rel=1e-12)
    assert card.wob_range_n == pytest.approx(np.ptp(w), rel=1e-12)
    assert card.wob_error_rms_n == pytest.approx(np.sqrt(np.mean((w - 100e3) ** 2)), rel=1e-12)
    assert card.wob_setpoint_n == 100e3
    rop_m_h = card.rop_mean_m_s * 3600
    assert rop_m_h > 10.0 and verdict(card, sc.objective).state == "drilled"
    slow = verdict(card, Objective(max_speed_error_rms_rad_s=10.0, min_rop_m_s=1.0))
    assert slow == verdict(card, Objective(max_speed_error_rms_rad_s=10.0, min_rop_m_s=1.0))
    assert slow.state == "did_not_drill"
    assert f"mean rate of penetration {rop_m_h:.2f} m/h (< 3600 m/h)" in slow.reason


def test_a_run_without_axial_dynamics_does_not_drill_ahead():
    t = np.arange(0.0, 40.0, 0.01)
    card = score(t, np.full_like(t, 5.0), 5.0, 1000.0, 1000.0, 5.0 * t, 1e5)
    assert math.isnan(card.rop_mean_m_s) and not card.axial
    v = verdict(card, Objective(min_rop_m_s=10.0 / 3600))
    assert v.state == "did_not_drill" and "no rate of penetration" in v.reason
    assert verdict(card, Objective()).state == "drilled"


def test_axial_columns_only_in_a_scorecard_with_an_axial_run():
    from drill_twin.evaluate.board import make_board
    from drill_twin.evaluate.outcome import RunOutcome
    from drill_twin.evaluate.tables import (AXIAL_CSV_COLUMNS, CSV_COLUMNS, csv_text,
                                            markdown_text)

    t = np.arange(0.0, 30.0, 0.1)
    flat = score(t, np.full_like(t, 5.0), 5.0, 1000.0, 1000.0, 5.0 * t, 1e5)
    axial = score(t, np.full_like(t, 5.0), 5.0, 1000.0, 1000.0, 5.0 * t, 1e5,
                  weight_on_bit_n=100e3 + 1e3 * np.sin(t), bit_axial_velocity_m_s=0.01,
                  wob_setpoint_n=100e3)
    zeros = {n: np.zeros(t.size) for n in ("table_speed_rad_s", "bit_speed_rad_s",
                                           "bit_torque_nm", "surface_torque_nm",
                                           "table_angle_rad", "bit_angle_rad")}
    objective = Objective(min_rop_m_s=20.0 / 3600)
    scs = [SimpleNamespace(name="flat", objective=Objective(), description="",
                           duration_s=30.0, model="distributed", score_from_s=0.0,
                           controller=SimpleNamespace(feedback="truth"), autodriller=None),
           SimpleNamespace(name="ax", objective=objective, description="", duration_s=30.0,
                           model="lumped_axial", score_from_s=0.0,
                           controller=SimpleNamespace(feedback="truth"),
                           autodriller=SimpleNamespace(mode="wob", setpoint=100e3,
                                                       feedback="surface"))]
    outcomes = {("pi", s): RunOutcome(controller="pi", scenario=s, time_s=t, **zeros)
                for s in ("flat", "ax")}
    only_flat = make_board(["pi"], scs[:1], {"pi": {"flat": flat}}, {"flat": flat})
    assert csv_text(only_flat, outcomes).splitlines()[0] == ",".join(CSV_COLUMNS)
    assert "rop_mean_m_s" not in CSV_COLUMNS
    both = make_board(["pi"], scs, {"pi": {"flat": flat, "ax": axial}},
                      {"flat": flat, "ax": axial})
    text = csv_text(both, outcomes)
    assert text.splitlines()[0] == ",".join(AXIAL_CSV_COLUMNS)
    rows = {r["scenario"]: r for r in csv.DictReader(io.StringIO(text))}
    assert rows["flat"]["rop_mean_m_s"] == "" and rows["ax"]["rop_mean_m_s"] == "0.01"
    assert rows["ax"]["verdict"] == "drilled"          # 36 m/h >= 20 m/h
    # the WOB term is in the axial run's secondary score alone
    assert float(rows["ax"]["secondary_score"]) == pytest.approx(
        float(rows["flat"]["secondary_score"]) + 0.1 * np.sqrt(np.mean(
            (1e3 * np.sin(t)) ** 2)) / 100e3, rel=1e-5)
    spec = SimpleNamespace(label="pi", describe=lambda: "pi")
    md = markdown_text([spec], scs, outcomes, both, {}, None, {"offline"})
    flat_part, ax_part = md.split("## ax")
    assert "ROP mean [m/h]" not in flat_part.split("## flat")[1] and "ROP mean [m/h]" in ax_part
    assert "36.0" in ax_part and "the autodriller holding 100 kN weight on bit" in ax_part
    assert "mean rate of penetration >= 20 m/h" in ax_part


@pytest.mark.parametrize("text, match", [
    ("", "give exactly one set-point"),
    ("weight_on_bit_n: 1.0e5, rate_of_penetration_m_h: 30.0", "give exactly one set-point"),
    ("weight_on_bit_n: -5.0", r"autodriller.weight_on_bit_n: must be > 0"),
    ("rate_of_penetration_m_h: 30.0, feedback: sonic", "must be one of surface, downhole"),
    ("weight_on_bit_n: 1.0e5, gains: {max_block_speed_m_s: -1.0}",
     r"autodriller.gains.max_block_speed_m_s: autodriller gain max_block_speed_m_s must be > 0"),
    ("weight_on_bit_n: 1.0e5, gains: {kp: 1.0}", "has no gain 'kp'"),
    ("weight_on_bit_n: 1.0e5, wob: 3", "unknown key 'wob'"),
])
def test_bad_autodriller_blocks_are_one_line_errors(text, match):
    with pytest.raises(ScenarioError, match=match) as err:
        _scenario(autodriller=text)
    assert "\n" not in str(err.value) and str(err.value).startswith("ad.yaml:")


def test_an_autodriller_needs_axial_dynamics():
    with pytest.raises(ScenarioError, match="needs axial dynamics"):
        _scenario(case="case2", model="distributed")


def test_evaluate_scores_an_autodriller_scenario_offline_as_on_the_rig(tmp_path, capsys):
    from drill_twin.cli.main import main

    path = tmp_path / "ad.yaml"
    path.write_text(f"""
name: ad
case: {CASE5}
model: lumped_axial
duration_s: 60.0
speed_setpoint_rpm: 60.0
score_from_s: 40.0
controller: {{law: pi}}
autodriller: {{weight_on_bit_n: 100000.0}}
objective: {{max_speed_error_rms_rpm: 30.0, min_rop_m_h: 10.0}}
""")
    out = tmp_path / "eval"
    assert main(["evaluate", "--controller", "pi", "--scenarios", str(path), "--out",
                 str(out), "--quiet"]) == 0
    rows = list(csv.DictReader(io.StringIO((out / "scorecard.csv").read_text())))
    res = simulate(scenario=str(path), output_dt_s=0.01)
    card = score_result(res)
    assert float(rows[0]["rop_mean_m_s"]) == pytest.approx(card.rop_mean_m_s, rel=1e-5)
    assert float(rows[0]["wob_error_rms_n"]) == pytest.approx(card.wob_error_rms_n, rel=1e-5)
    assert rows[0]["verdict"] == verdict(card, Objective(
        max_speed_error_rms_rad_s=math.pi, min_rop_m_s=10 / 3600)).state
    # the lockstep rig (the controller node answering the hoist): the same bytes
    assert main(["evaluate", "--controller", "pi", "--scenarios", str(path), "--out",
                 str(tmp_path / "rig"), "--on-rig", "--quiet"]) == 0
    assert (tmp_path / "rig" / "scorecard.csv").read_bytes() == \
        (out / "scorecard.csv").read_bytes()
    capsys.readouterr()
    assert main(["evaluate", "--controller-cmd", "true", "--scenarios", str(path), "--out",
                 str(tmp_path / "cmd")]) == 2
    assert "would have to answer the hoist itself" in capsys.readouterr().err


def test_hoist_events_cannot_go_with_an_autodriller():
    text = """
name: ad
case: case5_axial_torsional_2000m
model: lumped_axial
duration_s: 20.0
speed_setpoint_rpm: 60.0
controller: {law: pi}
autodriller: {weight_on_bit_n: 100000.0}
events:
  - {at_s: 5.0, hoist: pick_up, distance_m: 0.5}
"""
    with pytest.raises(ScenarioError, match="events\\[0\\]: the scenario's autodriller drives"):
        parse_scenario(text, source="ad.yaml")


def test_simulate_takes_an_autodriller_beside_a_torque_law():
    """simulate(autodriller=...) without a scenario: the hand-driven Plant with both loops,
    bit for bit, and the same run as the scenario that says the same."""
    sc = _scenario()
    ctl = make_controller("soft_torque", sc.case, setpoint_rpm=60.0)
    ad = Autodriller(sc.case, "wob", 100e3, speed_setpoint_rpm=60.0)
    res = simulate(sc.case, model="lumped_axial", controller=ctl, autodriller=ad,
                   duration_s=20.0, output_dt_s=0.01)
    ref = simulate(scenario=sc, output_dt_s=0.01)
    assert np.array_equal(res.bit_speed_rad_s, ref.bit_speed_rad_s)
    for name in ("weight_on_bit_n", "hook_load_n", "hoist_speed_m_s"):
        assert np.array_equal(res.extras[name], ref.extras[name]), name
    with pytest.raises(ValueError, match="at most one of hoist_speed_m_s and autodriller"):
        simulate(sc.case, model="lumped_axial", controller=ctl, autodriller=ad,
                 hoist_speed_m_s=0.01, duration_s=1.0)
    with pytest.raises(ValueError, match="needs axial dynamics"):
        simulate("case2", model="lumped", table_torque_nm=9000.0, duration_s=1.0,
                 autodriller=Autodriller(sc.case, "wob", 100e3))


def test_cli_simulate_runs_an_autodriller_and_refuses_bad_ones(tmp_path, capsys):
    from drill_twin.cli.main import main

    out = tmp_path / "run.csv"
    base = ["simulate", "--case", CASE5, "--model", "lumped_axial", "--table-torque", "9000",
            "--duration", "5", "--quiet"]
    assert main(base + ["--autodriller-wob", "100000", "--out", str(out)]) == 0
    header = out.read_text().splitlines()[0].split(",")
    assert header[-1] == "hoist_speed_m_s" and "weight_on_bit_n" in header
    assert "the autodriller at 100 kN" in capsys.readouterr().out
    for argv, words in ((["--autodriller-rop", "-3"], "--autodriller-rop must be a finite "
                                                      "number > 0 [m/h]"),
                        (["--autodriller-wob", "1e5", "--case", "case2", "--model", "lumped"],
                         "needs axial dynamics")):
        assert main(base + argv) == 2
        err = capsys.readouterr().err
        assert words in err and len(err.strip().splitlines()) == 1
