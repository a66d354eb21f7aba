"""An interrupted sweep resumes from its partial CSV and ends with the same file as an
uninterrupted run; a CSV from another sweep is refused, not mixed in."""

import pytest

from drill_twin.case import load_case
from drill_twin.cli.main import main
from drill_twin.sweep import RunSettings, TableError, run_sweep

CASE = load_case("case1")
TORQUES = [11800.0 + 100.0 * i for i in range(10)]
SETTINGS = RunSettings(duration_s=20.0)


class Interrupt:
    """A progress callback that presses Ctrl-C once ``after`` cells are in."""

    def __init__(self, total, after):
        self.total, self.after, self.first = total, after, None

    def __call__(self, fraction):
        if self.first is None:
            self.first = fraction
        if round(fraction * self.total) >= self.after:
            raise KeyboardInterrupt


@pytest.fixture(scope="module")
def full_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("full") / "full.csv"
    run_sweep(CASE, ["distributed", "lumped"], TORQUES, SETTINGS, out=path, workers=1)
    return path.read_bytes()


@pytest.mark.parametrize("workers", [1, 2])
def test_resumed_sweep_ends_with_the_same_csv_as_an_uninterrupted_one(tmp_path, full_csv,
                                                                      workers):
    out = tmp_path / "part.csv"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(CASE, ["distributed", "lumped"], TORQUES, SETTINGS, out=out,
                  workers=workers, progress=Interrupt(20, after=7))
    done = out.read_text().splitlines()[1:]
    assert 7 <= len(done) < 20, "the interruption must leave a partial file"
    resumed = Interrupt(20, after=99)
    res = run_sweep(CASE, ["distributed", "lumped"], TORQUES, SETTINGS, out=out, resume=True,
                    workers=workers, progress=resumed)
    assert resumed.first == pytest.approx(len(done) / 20), "finished levels were run again"
    assert out.read_bytes() == full_csv
    assert len(res.rows["lumped"]) == len(res.rows["distributed"]) == 10


def test_a_half_written_last_line_is_dropped_and_recomputed(tmp_path, full_csv):
    out = tmp_path / "cut.csv"
    lines = full_csv.decode().splitlines(keepends=True)
    out.write_text("".join(lines[:6]) + lines[6][:9])            # killed mid-line
    run_sweep(CASE, ["distributed", "lumped"], TORQUES, SETTINGS, out=out, resume=True,
              workers=1)
    assert out.read_bytes() == full_csv


def test_resume_refuses_a_csv_with_another_header(tmp_path):
    out = tmp_path / "other.csv"
    out.write_text("time_s,table_speed_rad_s\n0,0\n")
    with pytest.raises(TableError, match="header"):
        run_sweep(CASE, ["lumped"], TORQUES, SETTINGS, out=out, resume=True, workers=1)
    assert out.read_text() == "time_s,table_speed_rad_s\n0,0\n"


def test_resume_refuses_other_settings_and_foreign_levels(tmp_path):
    out = tmp_path / "s.csv"
    run_sweep(CASE, ["lumped"], TORQUES[:3], SETTINGS, out=out, workers=1)
    before = out.read_bytes()
    with pytest.raises(TableError, match="duration_s"):
        run_sweep(CASE, ["lumped"], TORQUES[:3], RunSettings(duration_s=30.0), out=out,
                  resume=True, workers=1)
    with pytest.raises(TableError, match="not in this sweep's grid"):
        run_sweep(CASE, ["lumped"], TORQUES[1:5], SETTINGS, out=out, resume=True, workers=1)
    assert out.read_bytes() == before
    # a wider range on the same grid is fine: only the new levels run
    res = run_sweep(CASE, ["lumped"], TORQUES[:5], SETTINGS, out=out, resume=True, workers=1)
    assert len(res.rows["lumped"]) == 5


def test_cli_resume_completes_a_partial_file(tmp_path, capsys):
    out = tmp_path / "cli.csv"
    argv = ["sweep", "--case", "case1", "--model", "lumped", "--torque-range",
            "11800:12200:100", "--duration", "20", "--out", str(out), "--quiet", "--workers", "1"]
    assert main(argv) == 0
    full = out.read_bytes()
    out.write_bytes(b"".join(full.splitlines(keepends=True)[:3]))
    assert main(argv + ["--resume"]) == 0
    assert out.read_bytes() == full
