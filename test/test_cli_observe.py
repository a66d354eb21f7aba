"""``drill-twin observe`` end to end: a simulate CSV or MCAP in, the bit estimate out; bad
RUN input is one line on stderr and exit 2."""

import numpy as np
import pytest

from drill_twin.cli.main import main


@pytest.fixture(scope="module")
def run_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("observe") / "run.csv"
    assert main(["simulate", "--case", "case2", "--table-torque", "9250", "--duration", "15",
                 "--out", str(path)]) == 0
    return path


def _one_line_error(capsys, command="observe"):
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith(f"drill-twin {command}: error:"), err
    assert "Traceback" not in err
    return err


def test_observe_a_simulated_run(tmp_path, run_csv, capsys):
    out, png = tmp_path / "est.csv", tmp_path / "est.png"
    capsys.readouterr()
    assert main(["observe", "--case", "case2", "--model", "distributed", "--from", str(run_csv),
                 "--out", str(out), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    lines = out.read_text().splitlines()
    assert lines[0] == "time_s,bit_speed_rad_s,bit_torque_nm"
    est = np.loadtxt(out, delimiter=",", skiprows=1)
    sim = np.loadtxt(run_csv, delimiter=",", skiprows=1)
    tau = 0.6280703478186541
    assert est[0, 0] == pytest.approx(1257e-3 - tau, abs=1e-6)       # the first estimate
    assert est[-1, 0] == pytest.approx(15.0 - tau, abs=1e-6)
    # the estimate follows the simulation's bit (CSV rounding aside)
    w = np.interp(est[:, 0], sim[:, 0], sim[:, 2])
    assert np.sqrt(np.mean((est[:, 1] - w) ** 2)) < 1e-3
    assert "RMS error" in text and "rpm" in text and "travel time" in text
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_observe_an_mcap_recording(tmp_path, capsys):
    mcap = tmp_path / "run.mcap"
    assert main(["simulate", "--case", "case1", "--table-torque", "9000", "--duration", "3",
                 "--output-dt", "0.002", "--mcap", str(mcap)]) == 0
    out = tmp_path / "est.csv"
    assert main(["observe", "--case", "case1", "--from", str(mcap), "--out", str(out)]) == 0
    est = np.loadtxt(out, delimiter=",", skiprows=1)
    from drill_twin.case import load_case

    warmup = int(2 * load_case("case1").wave_travel_time_s / 0.002) + 1
    assert est.shape[1] == 3 and len(est) == 1501 - warmup


def test_help_states_the_physical_delay(capsys):
    with pytest.raises(SystemExit) as info:
        main(["observe", "--help"])
    assert info.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "physical limit" in text and "t + tau" in text and "interpolated" in text


def test_sample_rate_too_low_for_the_travel_time(tmp_path, capsys):
    coarse = tmp_path / "coarse.csv"
    assert main(["simulate", "--case", "case1", "--table-torque", "9000", "--duration", "4",
                 "--output-dt", "0.02", "--out", str(coarse)]) == 0
    capsys.readouterr()
    assert main(["observe", "--case", "case1", "--from", str(coarse), "--out",
                 str(tmp_path / "e.csv")]) == 2
    err = _one_line_error(capsys)
    assert "too low" in err and "50 Hz" in err and "0.157" in err


@pytest.mark.parametrize("text, needle", [
    ("", "empty"),
    ("time_s,table_speed_rad_s\n0,1\n0.001,1\n", "missing column"),
    ("time_s,table_speed_rad_s,surface_torque_nm\n0,1,1\n0.001,nan,1\n", "not a finite"),
    ("time_s,table_speed_rad_s,surface_torque_nm\n0,1,1\n0,1,1\n", "repeats"),
])
def test_bad_runs_exit_2_with_one_line(tmp_path, capsys, text, needle):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    assert main(["observe", "--from", str(path), "--out", str(tmp_path / "e.csv")]) == 2
    assert needle in _one_line_error(capsys)


def test_too_short_and_lumped(tmp_path, run_csv, capsys):
    short = tmp_path / "short.csv"
    short.write_text("\n".join(run_csv.read_text().splitlines()[:1001]) + "\n")
    assert main(["observe", "--from", str(short), "--out", str(tmp_path / "e.csv")]) == 2
    assert "two travel times" in _one_line_error(capsys)
    assert main(["observe", "--model", "lumped", "--from", str(run_csv), "--out",
                 str(tmp_path / "e.csv")]) == 2
    assert "distributed" in _one_line_error(capsys)


def test_unwritable_output_is_refused_before_reading(tmp_path, run_csv, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    assert main(["observe", "--from", str(run_csv), "--out", str(blocker / "e.csv")]) == 2
    assert str(blocker) in _one_line_error(capsys)


def test_outputs_follow_the_rules_and_never_replace_the_run(tmp_path, run_csv, capsys):
    out = tmp_path / "est.csv"
    out.write_text("keep me")
    assert main(["observe", "--from", str(run_csv), "--out", str(out)]) == 2
    assert "--overwrite" in _one_line_error(capsys) and out.read_text() == "keep me"
    assert main(["observe", "--from", str(run_csv), "--out", str(run_csv), "--overwrite"]) == 2
    assert "same file" in _one_line_error(capsys)
    assert run_csv.read_text().startswith("time_s,")
    assert main(["observe", "--from", str(run_csv), "--out", str(out), "--overwrite"]) == 0
    assert out.read_text().startswith("time_s,bit_speed_rad_s")
