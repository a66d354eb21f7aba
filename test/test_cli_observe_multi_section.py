"""``observe`` and ``simulate --table-speed-from`` on multi_section strings, end to end: a
simulate run of case 4 in, the estimate (and its error against the run's own bit columns)
or the replayed surface torque out; the run's own speed replayed from its MCAP gives its
torque back bit for bit."""

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.cli.main import main
from drill_twin.units import RPM_PER_RAD_S as RPM

MS = ["--case", "case4", "--model", "multi_section"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """12 s of case 4 at 30 kN m (from rest; smooth after ~7 s) as CSV, its first 4 s as
    MCAP."""
    d = tmp_path_factory.mktemp("observe_ms")
    csv, mcap = d / "run.csv", d / "run.mcap"
    assert main(["simulate", *MS, "--table-torque", "30000", "--duration", "12", "--out",
                 str(csv), "--quiet"]) == 0
    assert main(["simulate", *MS, "--table-torque", "30000", "--duration", "4", "--mcap",
                 str(mcap), "--quiet"]) == 0
    return csv, mcap


def test_observe_multi_section(tmp_path, runs, capsys):
    csv, _ = runs
    out, png = tmp_path / "est.csv", tmp_path / "est.png"
    capsys.readouterr()
    assert main(["observe", *MS, "--from", str(csv), "--out", str(out), "--plot",
                 str(png)]) == 0
    text = capsys.readouterr().out
    tau = load_case("case4").string_length_m / load_case("case4").wave_speed_m_s
    est = np.loadtxt(out, delimiter=",", skiprows=1)
    sim = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert est[0, 0] > tau - 1e-3 and est[-1, 0] == pytest.approx(12.0 - tau, abs=2e-3)
    assert "travel time, 1.476" in text and "wall friction" in text and "stands still" in text
    # once the whole string slides (after ~7 s here) the estimate is the bit, to the CSV's
    # 9 digits and one interpolation
    late = est[:, 0] > 8.0
    w = np.interp(est[late, 0], sim[:, 0], sim[:, 2])
    assert np.sqrt(np.mean((est[late, 1] - w) ** 2)) * RPM < 0.01
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_observe_refuses_a_rate_too_low_for_the_shortest_sub_line(tmp_path, capsys):
    coarse = tmp_path / "coarse.csv"
    assert main(["simulate", *MS, "--table-torque", "30000", "--duration", "6",
                 "--output-dt", "0.02", "--out", str(coarse), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["observe", *MS, "--from", str(coarse), "--out", str(tmp_path / "e.csv")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    assert "50 Hz" in err and "shortest section" in err and "5 in drill pipe" in err


def test_replay_of_its_own_mcap_is_bit_for_bit_and_of_its_csv_to_the_digits(runs, capsys):
    csv, mcap = runs
    capsys.readouterr()
    assert main(["simulate", *MS, "--table-speed-from", str(mcap)]) == 0
    assert "RMS residual 0 N m" in capsys.readouterr().out          # float64 in the MCAP
    assert main(["simulate", *MS, "--table-speed-from", str(csv)]) == 0
    rms = float(capsys.readouterr().out.split("RMS residual ")[1].split(" N m")[0])
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    z_top = load_case("case4").sections[0].impedance_nm_s_rad
    rounding = 5e-9 * (np.abs(data[:, 4]).max() + 2 * z_top * np.abs(data[:, 1]).max())
    assert 0 < rms < rounding                   # the CSV's 9 significant digits
