"""``drill-twin map``: the CSV per cell, the heat map, and bad options."""

import csv

import pytest

from drill_twin.cli.main import main
from drill_twin.sweep.stick_map import MAP_COLUMNS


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
