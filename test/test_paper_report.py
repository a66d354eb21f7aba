"""The paper report on a reduced configuration, and the checks it rests on."""

import re

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.paper import PaperConfig, run_case
from drill_twin.paper.balance import check, implied_wob_n
from drill_twin.paper.experiment import cycle_peaks_rpm
from drill_twin.paper.reference import CLAIMS, CRITICAL, Reported
from drill_twin.paper.writer import write_report
from drill_twin.physics import simulate

REDUCED = PaperConfig(torque_range="8000:14000:1000", duration_s=20.0, long_duration_s=30.0,
                      long_window_s=10.0, whatif_torque_range="9000:15000:2000",
                      bisection_steps=2, lifetime_duration_s=40.0, lifetime_levels=1)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    studies = {name: run_case(name, REDUCED, workers=2) for name in REDUCED.cases}
    return write_report(studies, REDUCED, out), studies


def _table_rows(md, heading):
    section = md.split(f"## {heading}\n", 1)[1].split("\n## ", 1)[0]
    return [[c.strip() for c in line.strip("|").split("|")]
            for line in section.splitlines() if line.startswith("| case") and "(" in line[:12]]


def test_report_has_the_paper_beside_ours_with_correct_differences(report):
    path, studies = report
    md = path.read_text()
    rows = _table_rows(md, "Critical speed")
    assert len(rows) == 6
    for (case, model), rep in CRITICAL.items():
        label = "D-L" if model == "distributed" else "lumped"
        row = next(r for r in rows if r[0].startswith(case) and r[1] == label)
        assert f"{rep.speed_rpm:.1f} rpm at {rep.torque_nm:.0f} N·m" in row[2]
        b = studies[case].sweep.critical(model)
        if b.found:
            assert row[3] == f"{b.speed_rpm:.1f} rpm at {b.torque_nm:.0f} N·m"
            ours = float(re.match(r"([0-9.]+) rpm", row[3])[1])
            assert float(row[4].rstrip(" %")) == pytest.approx(
                100 * (b.speed_rpm / rep.speed_rpm - 1), abs=0.051)
            assert ours == pytest.approx(b.speed_rpm, abs=0.051)
        else:
            assert row[3] == "not in range"
    assert len(_table_rows(md, "Minimum speed")) == 6


def test_report_judges_every_claim_and_links_existing_figures(report):
    path, _ = report
    md = path.read_text()
    for text in CLAIMS.values():
        line = next(ln for ln in md.splitlines() if ln.startswith("| " + text))
        assert re.search(r"\*\*(holds|does not hold|undecided)\*\*", line)
    figures = re.findall(r"!\[[^]]*\]\(([^)]+\.png)\)", md)
    assert len(figures) >= 3 * 4
    for name in figures:
        data = (path.parent / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) < 400_000


def test_implied_wob_puts_the_reported_pair_on_the_balance():
    case = load_case("case1")
    rep = CRITICAL[("case1", "distributed")]
    wob = implied_wob_n(case, rep)
    again = check(case.with_changes(weight_on_bit_n=wob), rep)
    assert again.balance_torque_nm == pytest.approx(rep.torque_nm, rel=1e-12)
    assert check(case, rep).torque_gap > 0.1          # Table A-1 does not balance it


def test_balance_matches_a_simulated_smooth_steady_state():
    # independent of the balance formula: the dynamics at a torque well above critical
    case = load_case("case2")
    for model in ("distributed", "lumped"):
        res = simulate(case, model, 14000.0, duration_s=150.0, output_dt_s=0.01)
        s = res.summary(100.0)
        assert s.regime == "smooth"
        rpm = s.mean_table_speed_rad_s * 60 / (2 * np.pi)
        b = check(case, Reported(rpm, 14000.0, "test"))
        assert b.balance_torque_nm == pytest.approx(14000.0, rel=2e-3)


def test_cycle_peaks_skip_micro_slips_and_cut_cycles():
    t = np.arange(0, 30, 0.01)
    w = np.zeros_like(t)
    for start, peak in ((2, 10.0), (8, 12.0), (14, 0.5), (20, 11.0), (28.5, 9.0)):
        sel = (t > start) & (t < start + 3)
        w[sel] = peak * np.sin(np.pi * (t[sel] - start) / 3)
    peaks = cycle_peaks_rpm(t, w, table_mean_rad_s=3.0, start_s=1.0)
    # the 0.5 rad/s nudge is not a cycle; the slip cut by the window end is not complete
    assert peaks == pytest.approx(np.array([10.0, 12.0, 11.0]) * 60 / (2 * np.pi), rel=1e-3)
