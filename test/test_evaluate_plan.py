"""The plain parts of ``drill-twin evaluate``: controller specs, the CSV's number format and
ranks, the Markdown, and that none of it loads ROS (the workers do)."""

import csv
import io
import math
import subprocess
import sys

import numpy as np
import pytest

from drill_twin.evaluate.outcome import RunOutcome
from drill_twin.evaluate.plan import PlanError, builtin, controllers, external
from drill_twin.evaluate.tables import CSV_COLUMNS, csv_text, number
from drill_twin.metrics import score


def test_builtin_specs_take_the_rigs_gain_names_and_shared_gains():
    spec = builtin("pi:kp=6000,ki_nm_rad=30", {"kp_nm_s_rad": 1.0, "impedance_nm_s_rad": 2.0})
    assert spec.law == "pi" and spec.label == "pi:kp=6000,ki_nm_rad=30"
    assert dict(spec.gains) == {"kp_nm_s_rad": 6000.0, "ki_nm_rad": 30.0}   # its own win
    z = builtin("ztorque", {"kp_nm_s_rad": 1.0, "impedance_nm_s_rad": 2.0})
    assert dict(z.gains) == {"kp_nm_s_rad": 1.0, "impedance_nm_s_rad": 2.0}
    assert builtin("open_loop:table-torque=9000").gains == (("table_torque_nm", 9000.0),)
    assert builtin("pi:kp=6000").slug == "pi_kp_6000"
    with pytest.raises(PlanError, match="has no gain 'torque-filter'"):
        builtin("soft_torque:torque-filter=1")
    with pytest.raises(PlanError, match="not a finite number"):
        builtin("pi:kp=nan")


def test_external_specs_are_named_and_checked():
    py = sys.executable
    assert external(f"{py} {__file__}").label == "test_evaluate_plan"
    assert external(f"mine={py} {__file__} --fast").command == (py, __file__, "--fast")
    assert external("true").label == "true"
    with pytest.raises(PlanError, match="the command is empty"):
        external("   ")
    with pytest.raises(PlanError, match="No closing quotation"):
        external(f"{py} 'oops")
    with pytest.raises(PlanError, match="two controllers are named 'true'"):
        controllers([], ["true", "true"], {})
    with pytest.raises(PlanError, match="--impedance applies to no controller given"):
        controllers(["pi"], [], {"impedance_nm_s_rad": 3.0})


def test_numbers_have_a_fixed_precision():
    assert number(1 / 3) == "0.333333" and number(123456789.0) == "1.23457e+08"
    assert number(math.inf) == "inf" and number(math.nan) == "" and number(None) == ""
    assert number(-0.0) == "0"


def _card(bit_speed, energy_scale=1.0):
    t = np.arange(5.0)
    return score(t, bit_speed, 2.0, [1.0, 2.0, 3.0, 2.0, 1.0],
                 [energy_scale] * 5, np.arange(5.0), 10.0, window_s=2.0, hold_s=1.0)


def _outcome(controller, scenario, **kw):
    return RunOutcome(controller=controller, scenario=scenario, time_s=np.arange(5.0),
                      **{n: np.zeros(5) for n in ("table_speed_rad_s", "bit_speed_rad_s",
                                                  "bit_torque_nm", "surface_torque_nm",
                                                  "table_angle_rad", "bit_angle_rad")}, **kw)


def test_csv_rows_in_the_order_given_with_verdicts_places_and_pi_ratios():
    from types import SimpleNamespace

    from drill_twin.evaluate.board import make_board
    from drill_twin.metrics import Objective

    cards = {"b": {"s1": _card([2.0] * 5), "s2": None},
             "a": {"s1": _card([1.0, 3.0, 1.0, 3.0, 2.0], 2.0), "s2": _card([2.0] * 5)}}
    outcomes = {("b", "s1"): _outcome("b", "s1", counts={"received": 5}),
                ("b", "s2"): RunOutcome.failed("b", "s2", "it crashed, badly"),
                ("a", "s1"): _outcome("a", "s1"), ("a", "s2"): _outcome("a", "s2")}
    scenarios = [SimpleNamespace(name=n, objective=Objective(max_stick_fraction=0.5))
                 for n in ("s1", "s2")]
    board = make_board(["b", "a"], scenarios, cards, {"s1": cards["a"]["s1"], "s2": None})
    text = csv_text(board, outcomes)
    lines = text.splitlines()
    assert lines[0] == ",".join(CSV_COLUMNS)
    rows = list(csv.DictReader(io.StringIO(text)))
    assert [(r["controller"], r["scenario"], r["status"]) for r in rows] == [
        ("b", "s1", "ok"), ("b", "s2", "failed"), ("a", "s1", "ok"), ("a", "s2", "ok")]
    assert '"it crashed, badly"' in lines[2]
    # b is steady on s1 (severity 0), a is not: b first; the failed run is last on s2
    assert [(r["verdict"], r["scenario_rank"]) for r in rows] == [
        ("drilled", "1"), ("failed", "2"), ("drilled", "2"), ("drilled", "1")]
    assert rows[0]["severity_ratio_to_pi"] == "0" and rows[0]["energy_ratio_to_pi"] == "0.5"
    assert rows[2]["severity_ratio_to_pi"] == "1" and rows[3]["energy_ratio_to_pi"] == ""
    assert rows[1]["score"] == "" and float(rows[0]["score"]) < float(rows[2]["score"])
    assert csv_text(board, outcomes) == text


def test_the_plain_modules_load_no_ros():
    probe = ("import sys, drill_twin.cli.evaluate, drill_twin.evaluate.session, "
             "drill_twin.evaluate.pool, drill_twin.evaluate.external, "
             "drill_twin.evaluate.launch, drill_twin.evaluate.figures, "
             "drill_twin.evaluate.tables, drill_twin.evaluate.offline, "
             "drill_twin.evaluate.cluster, drill_twin.evaluate.board; "
             "print(' '.join(m for m in sys.modules if m.split('.')[0] == 'rclpy'))")
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == ""


def test_default_workers_follow_the_measured_rule():
    from drill_twin.evaluate.plan import default_workers

    # one per core, offline and on the rig; never more than the runs
    assert [default_workers("offline", 40, cores) for cores in (1, 2, 8)] == [1, 2, 8]
    assert [default_workers("rig", 40, cores) for cores in (1, 2, 3, 8)] == [1, 2, 3, 8]
    assert default_workers("offline", 3, 8) == 3 and default_workers("rig", 0, 8) == 1


def test_the_workers_take_the_rig_runs_longest_first_then_the_offline_runs():
    """With rig runs, the offline ones (the reference's, the built-in laws') share the rig's
    workers after them: the rig runs' order decides the end, the offline runs fill in."""
    from drill_twin.evaluate.pool import run_order

    jobs = [{"name": n, "path": p, "duration_s": d} for n, p, d in
            [("ref_long", "offline", 3600.0), ("rig_short", "rig", 100.0),
             ("ref_short", "offline", 100.0), ("rig_long", "rig", 3600.0),
             ("rig_mid", "rig", 130.0)]]
    assert [j["name"] for j in sorted(jobs, key=run_order)] == [
        "rig_long", "rig_mid", "rig_short", "ref_long", "ref_short"]


def test_the_markdown_shows_states_not_infinities():
    import re
    from types import SimpleNamespace

    from drill_twin.evaluate.board import make_board
    from drill_twin.evaluate.tables import markdown_text
    from drill_twin.metrics import Objective
    from drill_twin.scenario.model import ControllerHints

    stuck = _card([0.0] * 5)                     # never turns: infinite indices
    turning = _card([2.0] * 5)
    assert math.isinf(stuck.windowed_severity_mean) and math.isinf(stuck.worst_suppression_s)
    sc = SimpleNamespace(name="s1", objective=Objective(), description="", duration_s=4.0,
                         model="distributed", score_from_s=0.0, controller=ControllerHints())
    cards = {"a": {"s1": stuck}, "b": {"s1": turning}}
    board = make_board(["a", "b"], [sc], cards, {"s1": turning})
    specs = [SimpleNamespace(label=lbl, describe=lambda lbl=lbl: lbl) for lbl in ("a", "b")]
    md = markdown_text(specs, [sc], {("a", "s1"): _outcome("a", "s1"),
                                     ("b", "s1"): _outcome("b", "s1")}, board, {}, None,
                       {"offline"})
    assert not re.search(r"\binf\b", md), md
    row = [line for line in md.splitlines() if line.startswith("| 2 | a |")][-1]  # s1's table
    assert "| stuck: the bit did not turn for" in row and "not suppressed" in row
    assert board.placing("a", "s1").verdict.state == "stuck"


def _prepare(tmp_path, overwrite=False):
    from evaluate_helpers import write_scenarios

    from drill_twin.evaluate.session import prepare

    sc = write_scenarios(tmp_path / "sc", names=("slow",))
    return prepare(controllers(["pi"], [], {}), sorted(sc.glob("*.yaml")), tmp_path / "out",
                   overwrite, 1, 5.0, 60.0)


def test_a_second_evaluation_on_a_folder_in_use_is_refused_naming_the_first(tmp_path, capsys):
    import os
    import socket

    from drill_twin.cli.main import main
    from drill_twin.evaluate.session import discard

    ev = _prepare(tmp_path)
    try:
        assert main(["evaluate", "--quiet", "--controller", "pi", "--scenarios",
                     str(tmp_path / "sc"), "--out", str(tmp_path / "out"), "--overwrite"]) == 2
        err = capsys.readouterr().err.strip()
        assert err == (f"drill-twin evaluate: error: --out {tmp_path / 'out'}: another "
                       f"evaluation (pid {os.getpid()} on {socket.gethostname()}) is writing "
                       f"there; wait for it to end or choose another folder")
    finally:
        discard(ev)
        os.close(ev.lock_fd)
    again = _prepare(tmp_path, overwrite=True)       # released: the next one may write
    discard(again)
    os.close(again.lock_fd)


def test_the_folder_holds_the_old_evaluation_until_the_new_one_is_complete(tmp_path):
    """--overwrite keeps the old outputs while the new evaluation runs (staged in the
    folder); one that does not finish leaves them as they were; a finished one replaces them
    (old own files it did not write again removed, the user's own files kept)."""
    import os

    from drill_twin.evaluate.session import discard, publish

    out = tmp_path / "out"
    for name, text in (("scorecard.csv", "old"), ("scorecard.md", "old"),
                       ("runs/a.mcap", "old"), ("runs/b.mcap", "old"), ("logs/b.log", "old"),
                       ("mine.txt", "keep")):
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_text(text)

    def staged(ev):
        assert ev.out != out and ev.out.parent == out
        for name in ("scorecard.csv", "scorecard.md", "runs/a.mcap", "figures/slow.png",
                     "logs/a.log"):
            (ev.out / name).write_text("new")

    ev = _prepare(tmp_path, overwrite=True)
    staged(ev)
    assert (out / "runs" / "b.mcap").read_text() == "old"      # nothing removed yet
    discard(ev)                                                # interrupted
    os.close(ev.lock_fd)
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()) == [
        ".drill_twin_evaluate.lock", "logs/b.log", "mine.txt", "runs/a.mcap", "runs/b.mcap",
        "scorecard.csv", "scorecard.md"]
    assert (out / "scorecard.csv").read_text() == "old"
    ev = _prepare(tmp_path, overwrite=True)
    staged(ev)
    publish(ev)
    os.close(ev.lock_fd)
    assert ev.out == out
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()) == [
        ".drill_twin_evaluate.lock", "figures/slow.png", "logs/a.log", "mine.txt",
        "runs/a.mcap", "scorecard.csv", "scorecard.md"]
    assert {(out / n).read_text() for n in ("scorecard.csv", "runs/a.mcap")} == {"new"}
