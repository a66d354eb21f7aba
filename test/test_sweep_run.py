"""A small sweep end to end: CSV columns, regimes, and the printed critical/minimum lines
checked against the levels' own rows (and one level against a direct simulate())."""

import csv
import re

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.cli.main import main
from drill_twin.metrics import summarize
from drill_twin.physics import simulate
from drill_twin.sweep import SWEEP_COLUMNS, RunSettings, run_sweep

# case 3, lumped: the string stops below ~8950 N m, stick-slips to ~9050, runs smooth above
TORQUES = "8800:9200:100"
LINE = re.compile(r"^(critical|minimum) speed: ([0-9.]+) rpm at ([0-9]+) N·m$")


def _rows(path):
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        return reader.fieldnames, list(reader)


def _expected_boundary(rows, regime):
    """Independent reading of the definition: the row just above the last `regime` row."""
    rows = sorted(rows, key=lambda r: float(r["table_torque_nm"]))
    last = max(i for i, r in enumerate(rows) if r["regime"] == regime)
    above = rows[last + 1]
    return float(above["mean_table_speed_rpm"]), float(above["table_torque_nm"])


def test_sweep_cli_writes_the_columns_and_prints_boundaries_of_its_own_rows(tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    code = main(["sweep", "--case", "case3", "--model", "lumped", "--torque-range", TORQUES,
                 "--duration", "100", "--out", str(out), "--plot", str(tmp_path / "s.png"),
                 "--workers", "2", "--quiet"])
    assert code == 0
    header, rows = _rows(out)
    assert tuple(header) == SWEEP_COLUMNS
    assert [float(r["table_torque_nm"]) for r in rows] == [8800, 8900, 9000, 9100, 9200]
    regimes = {r["regime"] for r in rows}
    assert regimes == {"stopped", "stick_slip", "smooth"}, "the range must span all regimes"
    printed = dict((m[1], (float(m[2]), float(m[3])))
                   for m in map(LINE.match, capsys.readouterr().out.splitlines()) if m)
    for what, regime in (("critical", "stick_slip"), ("minimum", "stopped")):
        speed, torque = _expected_boundary(rows, regime)
        assert printed[what][1] == torque
        assert printed[what][0] == pytest.approx(speed, abs=0.006)   # printed to 0.01 rpm
    assert (tmp_path / "s.png").stat().st_size > 0


def test_a_sweep_level_equals_a_direct_simulate_and_summarize():
    case = load_case("case3")
    settings = RunSettings(duration_s=60.0, transient_s=30.0)
    res = run_sweep(case, ["distributed"], [9250.0], settings, workers=1)
    row = res.rows["distributed"][0]
    direct = simulate(case, "distributed", 9250.0, duration_s=60.0, output_dt_s=0.01)
    s = summarize(direct.time_s, direct.table_speed_rad_s, direct.bit_speed_rad_s, 30.0)
    rpm = 60 / (2 * np.pi)
    assert row["regime"] == s.regime == "stick_slip"
    assert row["mean_table_speed_rpm"] == pytest.approx(s.mean_table_speed_rad_s * rpm, rel=1e-9)
    assert row["peak_bit_speed_rpm"] == pytest.approx(s.bit_speed_max_rad_s * rpm, rel=1e-9)
    assert row["ssi"] == pytest.approx(s.severity, rel=1e-9)
    assert row["stick_fraction"] == pytest.approx(s.stick_fraction, rel=1e-9)


def test_both_models_share_one_file_with_a_leading_model_column(tmp_path, capsys):
    out = tmp_path / "both.csv"
    assert main(["sweep", "--case", "case1", "--model", "both", "--torque-range",
                 "12000:12400:200", "--duration", "20", "--out", str(out), "--quiet"]) == 0
    header, rows = _rows(out)
    assert tuple(header) == ("model",) + SWEEP_COLUMNS
    assert [(r["model"], r["table_torque_nm"]) for r in rows] == [
        ("distributed", "12000"), ("distributed", "12200"), ("distributed", "12400"),
        ("lumped", "12000"), ("lumped", "12200"), ("lumped", "12400")]
    text = capsys.readouterr().out
    assert "distributed model:" in text and "lumped model:" in text


@pytest.mark.parametrize("argv, words", [
    (["--torque-range", "9000:8000:50"], "START must be below STOP"),
    (["--torque-range", "8000:9000:0"], "STEP must be > 0"),
    (["--duration", "10", "--transient", "20"], "window start"),
    (["--dt", "0.5"], "dt_s=0.5 s is too large"),
    (["--workers", "0"], "--workers must be at least 1"),
])
def test_bad_sweep_options_exit_2_with_one_line(tmp_path, capsys, argv, words):
    code = main(["sweep", "--case", "case1", "--out", str(tmp_path / "x.csv"), "--quiet"] + argv)
    err = capsys.readouterr().err
    assert code == 2
    assert words in err and len(err.strip().splitlines()) == 1


def test_an_existing_csv_is_not_overwritten_without_asking(tmp_path, capsys):
    out = tmp_path / "s.csv"
    out.write_text("keep me\n")
    assert main(["sweep", "--out", str(out), "--quiet"]) == 2
    assert "--resume" in capsys.readouterr().err
    assert out.read_text() == "keep me\n"
