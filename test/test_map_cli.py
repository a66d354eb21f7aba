"""``drill-twin map``: the CSV per cell, the heat map, and bad options."""

import csv

import pytest

from drill_twin.cli.main import main
from drill_twin.sweep.stick_map import AXES, MAP_COLUMNS


def test_map_cli_writes_one_row_per_cell_and_a_heat_map(tmp_path, capsys):
    out, png = tmp_path / "map.csv", tmp_path / "map.png"
    code = main(["map", "--case", "case2", "--model", "distributed", "--wob-range",
                 "60000:100000:40000", "--rpm-range", "40:120:80", "--controller", "pi",
                 "--duration", "30", "--out", str(out), "--plot", str(png), "--quiet"])
    assert code == 0
    with open(out, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    assert tuple(reader.fieldnames) == MAP_COLUMNS
    assert [(r["wob_n"], r["setpoint_rpm"]) for r in rows] == [
        ("60000", "40"), ("60000", "120"), ("100000", "40"), ("100000", "120")]
    assert {r["regime"] for r in rows} <= {"smooth", "stick_slip", "stopped"}
    # the closed loop holds the set-point on average, whatever the regime
    for r in rows:
        assert float(r["mean_table_speed_rpm"]) == pytest.approx(float(r["setpoint_rpm"]),
                                                                 rel=0.1)
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert "cells:" in capsys.readouterr().out


@pytest.mark.parametrize("argv, words", [
    (["--wob-range", "100000:40000:2000"], "START must be below STOP"),
    (["--rpm-range", "20:200:7"], "not a whole number of STEP"),
    (["--wob-range=-10000:40000:10000"], "weight_on_bit_n"),
    (["--gain", "kp"], "--gain expects NAME=NUMBER"),
    (["--gain", "nonsense_gain=1"], "nonsense_gain"),
])
def test_bad_map_options_exit_2_before_any_work(tmp_path, capsys, argv, words):
    out = tmp_path / "m.csv"
    assert main(["map", "--out", str(out), "--quiet"] + argv) == 2
    assert words in capsys.readouterr().err
    assert not out.exists()


def test_the_axial_string_maps_block_speed_against_rpm(tmp_path):
    """--block-speed-range: the first axis is the case's block speed [m/h]; each row's axial
    columns are the steady state of that cell run by simulate() here."""
    import numpy as np

    from drill_twin.case import load_case
    from drill_twin.control import make_controller
    from drill_twin.physics import simulate

    out, png = tmp_path / "map.csv", tmp_path / "map.png"
    code = main(["map", "--case", "case5_axial_torsional_2000m", "--model", "lumped_axial",
                 "--block-speed-range", "20:60:40", "--rpm-range", "60", "--duration", "20",
                 "--out", str(out), "--plot", str(png), "--quiet"])
    assert code == 0
    with open(out, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    assert tuple(reader.fieldnames) == AXES["block_speed"].columns
    assert [(r["block_speed_m_h"], r["setpoint_rpm"]) for r in rows] == [("20", "60"),
                                                                         ("60", "60")]
    case = load_case("case5_axial_torsional_2000m").with_changes(block_speed_m_s=60 / 3600)
    res = simulate(case, model="lumped_axial", duration_s=20.0, output_dt_s=1e-2,
                   controller=make_controller("pi", case, setpoint_rpm=60.0))
    sel = res.time_s >= 10.0
    w = res.extras["weight_on_bit_n"][sel]
    assert float(rows[1]["mean_wob_n"]) == pytest.approx(w.mean(), rel=1e-9)
    assert float(rows[1]["wob_range_n"]) == pytest.approx(np.ptp(w), rel=1e-9)
    assert float(rows[1]["mean_rop_m_h"]) == pytest.approx(
        3600 * res.extras["bit_axial_velocity_m_s"][sel].mean(), rel=1e-9)
    assert float(rows[1]["mean_wob_n"]) > float(rows[0]["mean_wob_n"])     # faster: heavier
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_a_block_speed_map_needs_the_axial_string(tmp_path, capsys):
    out = tmp_path / "m.csv"
    assert main(["map", "--case", "case2", "--block-speed-range", "10:30:10", "--out",
                 str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "needs the axial string" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
    with pytest.raises(SystemExit) as exc:
        main(["map", "--wob-range", "1:2:1", "--block-speed-range", "10:30:10", "--out",
              str(out)])
    assert exc.value.code == 2 and "not allowed with argument" in capsys.readouterr().err
