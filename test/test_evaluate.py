"""``drill-twin evaluate`` end to end: built-in laws and a controller written from scratch in
this test (plain rclpy, started by --controller-cmd as its own process), scored over short
scenarios on the lockstep rig; failures reported with their reasons; the CSV reproducible
byte for byte and the same on one worker as on two; the built-in law's scorecard equal to
the offline run's; Ctrl-C stops everything.
"""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time

import pytest

from evaluate_helpers import (alive, controller_cmd, descendants, processes_mentioning,
                              write_controller, write_scenarios)

from drill_twin.cli.main import main


def _evaluate(*argv) -> int:
    return main(["evaluate", "--quiet", *map(str, argv)])


def _rows(out) -> dict:
    with open(out / "scorecard.csv", newline="") as f:
        return {(r["controller"], r["scenario"]): r for r in csv.DictReader(f)}


@pytest.fixture(scope="module")
def battery(tmp_path_factory):
    """pi and the test's own controller (on the truth, and on the surface measurements) on
    two scenarios, two workers."""
    root = tmp_path_factory.mktemp("evaluate")
    scenarios = write_scenarios(root / "scenarios")
    ctl = write_controller(root / "ctl")
    args = ("--controller", "pi", "--controller-cmd", controller_cmd(ctl, name="mine"),
            "--controller-cmd", controller_cmd(ctl, "sensed", name="sensed"),
            "--scenarios", scenarios)
    out = root / "out2"
    code = _evaluate(*args, "--workers", 2, "--out", out)
    return {"root": root, "args": args, "out": out, "code": code, "scenarios": scenarios,
            "ctl": ctl}


def test_own_controller_is_scored_beside_a_builtin_law(battery):
    out = battery["out"]
    assert battery["code"] == 0
    rows = _rows(out)
    assert sorted(rows) == [(c, s) for c in ("mine", "pi", "sensed") for s in ("fast", "slow")]
    for (c, s), r in rows.items():
        assert r["status"] == "ok", r
        assert int(r["states"]) == 201 and int(r["commands_received"]) >= 200
        assert int(r["commands_rejected"]) == 0
        assert float(r["speed_error_rms_rad_s"]) > 0
    # different controllers: different trajectories; the ideal sensors of "slow" read the
    # truth of each tick, so the same law on them runs the same trajectory
    assert rows[("mine", "slow")]["drive_energy_j"] != rows[("pi", "slow")]["drive_energy_j"]
    assert rows[("sensed", "slow")]["drive_energy_j"] == rows[("mine", "slow")]["drive_energy_j"]
    assert rows[("sensed", "fast")]["drive_energy_j"] != rows[("mine", "fast")]["drive_energy_j"]
    # it was started with sim time, on the run's domain, and stopped
    log = (out / "logs" / "mine__slow.controller.log").read_text()
    assert "my_controller up, mode good, use_sim_time True" in log
    md = (out / "scorecard.md").read_text()
    assert "| 1 |" in md and "![slow](figures/slow.png)" in md
    for f in ("figures/slow.png", "figures/fast.png", "comparison.png"):
        assert (out / f).stat().st_size > 10_000
    assert not processes_mentioning(str(battery["ctl"]))


def test_every_rig_run_is_recorded_to_mcap(battery):
    from drill_twin.recording.reader import describe

    assert sorted(p.name for p in (battery["out"] / "runs").iterdir()) == [
        f"{c}__{s}.mcap" for c in ("mine", "sensed") for s in ("fast", "slow")]   # pi: offline
    for name in ("mine__slow", "mine__fast"):
        info = describe(battery["out"] / "runs" / f"{name}.mcap")
        counts = {name: t.count for name, t in info.topics.items()}
        assert info.complete
        assert counts["/drill/joint_states"] == 201 and counts["/drill/speed_setpoint"] >= 1


def test_the_offline_runs_beside_rig_runs_ran_on_the_rigs_workers(battery):
    """pi's runs go through the offline core, on the rig's workers (after the rig runs): each
    has the log a worker writes for its job, and no recording."""
    assert "through the offline core" in (battery["out"] / "scorecard.md").read_text()
    for s in ("fast", "slow"):
        assert (battery["out"] / "logs" / f"pi__{s}.log").is_file()
        assert not (battery["out"] / "runs" / f"pi__{s}.mcap").exists()


def test_the_builtin_scorecard_is_the_offline_one(battery):
    """The lockstep rig gives the offline closed loop bit for bit, so the rig's scorecard,
    as written to the CSV, is the offline run's sampled at the control period."""
    from drill_twin.evaluate.tables import number
    from drill_twin.metrics import score_result
    from drill_twin.physics import simulate
    from drill_twin.scenario import load_scenario

    rows = _rows(battery["out"])
    for name in ("slow", "fast"):
        sc = load_scenario(battery["scenarios"] / f"{name}.yaml")
        card = score_result(simulate(scenario=sc, output_dt_s=0.01)).to_dict()
        row = rows[("pi", name)]
        for key in ("severity", "stick_fraction", "speed_error_rms_rad_s",
                    "surface_torque_rms_nm", "surface_torque_peak_nm", "drive_energy_j",
                    "torque_limit_fraction", "worst_suppression_s"):
            assert row[key] == number(card[key]), (name, key)


def test_the_builtin_laws_offline_give_the_rigs_scorecard_byte_for_byte(battery):
    """Built-in laws run through the offline core by default; --on-rig runs them on the
    lockstep rig (recorded): every law, on the truth and on the sensed channels, gives the
    same scorecard.csv byte for byte."""
    laws = [a for law in ("open_loop", "pi", "soft_torque", "ztorque")
            for a in ("--controller", law)]
    offline, rig = battery["root"] / "laws_offline", battery["root"] / "laws_rig"
    assert _evaluate(*laws, "--scenarios", battery["scenarios"], "--out", offline) == 0
    assert _evaluate(*laws, "--scenarios", battery["scenarios"], "--out", rig, "--on-rig") == 0
    assert (offline / "scorecard.csv").read_bytes() == (rig / "scorecard.csv").read_bytes()
    assert not list((offline / "runs").iterdir())
    assert len(list((rig / "runs").glob("*.mcap"))) == 8
    assert "through the offline core" in (offline / "scorecard.md").read_text()
    assert "through the offline core" not in (rig / "scorecard.md").read_text()


def test_scorecard_csv_is_byte_identical_again_and_on_one_worker(battery):
    first = (battery["out"] / "scorecard.csv").read_bytes()
    again = battery["root"] / "again"
    assert _evaluate(*battery["args"], "--workers", 2, "--out", again) == 0
    one = battery["root"] / "one"
    assert _evaluate(*battery["args"], "--workers", 1, "--out", one) == 0
    assert (again / "scorecard.csv").read_bytes() == first
    assert (one / "scorecard.csv").read_bytes() == first


def test_crashing_hanging_and_garbage_controllers_fail_their_run_only(tmp_path):
    scenarios = write_scenarios(tmp_path / "scenarios")
    ctl = write_controller(tmp_path / "ctl")
    out = tmp_path / "out"
    code = _evaluate("--scenarios", scenarios, "--out", out, "--command-timeout", 3,
                     *[a for mode in ("crash", "hang", "nan")
                       for a in ("--controller-cmd", controller_cmd(ctl, mode, name=mode))])
    assert code == 1                      # some runs failed; the scorecard is still written
    rows = _rows(out)
    for mode in ("crash", "hang", "nan"):
        assert rows[(mode, "slow")]["status"] == "ok"          # the other scenario still ran
        assert rows[(mode, "slow")]["speed_error_rms_rad_s"] != ""
        assert rows[(mode, "fast")]["status"] == "failed"
        assert rows[(mode, "fast")]["speed_error_rms_rad_s"] == ""
    assert rows[("crash", "fast")]["reason"] == (
        "the controller process exited with code 1 (RuntimeError: controller bug on purpose) "
        "at t = 0.50 s, before the run finished")
    assert rows[("hang", "fast")]["reason"].startswith(
        "lockstep stalled: no motor torque command answered step 50 (t = 0.500 s) within "
        "command_timeout_s = 3 s")
    assert rows[("nan", "fast")]["reason"].startswith(
        "151 of 201 motor torque commands were not finite (NaN or inf)")
    md = (out / "scorecard.md").read_text()
    assert "- hang on fast: lockstep stalled" in md
    assert not processes_mentioning(str(ctl))


def test_a_controller_that_never_connects_fails_at_the_start_timeout(tmp_path):
    scenarios = write_scenarios(tmp_path / "scenarios", names=("slow",))
    mute = f"mute={sys.executable} -c 'import time; time.sleep(120)'"
    out = tmp_path / "out"
    assert _evaluate("--scenarios", scenarios, "--out", out, "--start-timeout", 3,
                     "--controller-cmd", mute) == 1
    rows = _rows(out)
    assert rows[("mute", "slow")]["reason"] == (
        "the controller did not connect within 3 s; missing: a publisher on "
        "/drill/motor_torque_cmd or /drill/motor_torque_cmd_stamped, a subscription to "
        "/drill/joint_states or "
        "/drill/surface_measurements or /drill/downhole_measurements, a subscription to "
        "/drill/speed_setpoint")
    assert not processes_mentioning("time.sleep(120)")


@pytest.mark.parametrize("argv, message", [
    (["--controller", "pid"], "unknown law 'pid'"),
    (["--controller", "pi:impedance=3"], "pi has no gain 'impedance'"),
    (["--controller", "pi:kp=abc"], "'abc' is not a number"),
    (["--controller", "open_loop", "--kp", "5"], "--kp applies to no controller given"),
    (["--controller", "pi", "--controller", "pi"], "two controllers are named 'pi'"),
    (["--controller-cmd", "no_such_program_xyz run"], "program 'no_such_program_xyz' not found"),
    (["--controller-cmd", f"{sys.executable} /nonexistent/ctl.py"], "no such file"),
    (["--controller", "pi", "--workers", "0"], "--workers must be >= 1"),
    (["--controller", "pi", "--command-timeout", "-1"], "command_timeout_s must be"),
    (["--controller", "pi", "--scenarios", "/nonexistent/x.yaml"], "scenario file not found"),
])
def test_bad_options_exit_2_on_one_line_before_any_work(tmp_path, capsys, argv, message):
    write_scenarios(tmp_path / "sc")
    if "--scenarios" not in argv:
        argv = argv + ["--scenarios", str(tmp_path / "sc")]
    out = tmp_path / "out"
    assert _evaluate(*argv, "--out", out) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("drill-twin evaluate: error: ") and "\n" not in err, err
    assert message in err, err
    assert not out.exists()                # nothing was started or written


def test_a_non_empty_out_is_refused_and_a_bad_scenario_named(tmp_path, capsys):
    sc = write_scenarios(tmp_path / "sc", names=("slow",))
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("keep me")
    assert _evaluate("--controller", "pi", "--scenarios", sc, "--out", out) == 2
    assert "not empty; pass --overwrite" in capsys.readouterr().err
    (sc / "bad.yaml").write_text((sc / "slow.yaml").read_text().replace("duration_s",
                                                                         "duraton_s"))
    assert _evaluate("--controller", "pi", "--scenarios", sc, "--out", tmp_path / "o2") == 2
    err = capsys.readouterr().err.strip()
    assert "bad.yaml:" in err and "unknown key 'duraton_s'" in err and "\n" not in err
    assert (out / "mine.txt").read_text() == "keep me"


def test_ctrl_c_stops_every_run_and_child_and_exits_130(tmp_path):
    scenarios = write_scenarios(tmp_path / "sc", names=("slow",), duration_s=600.0)
    ctl = write_controller(tmp_path / "ctl")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "drill_twin.cli.main", "evaluate",
                             "--controller", "pi", "--controller-cmd", controller_cmd(ctl),
                             "--scenarios", str(scenarios), "--out", str(out), "--quiet",
                             "--on-rig", "--workers", "2"],      # both runs on the rig at once
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen: set[int] = set()
    deadline = time.monotonic() + 120
    running = f"{ctl} --ros-args"       # the controller itself (the command line gains these)
    # the runs write to the staging folder inside --out until the evaluation is complete
    while not processes_mentioning(running) or not list(out.glob(".partial-*/runs/*.mcap")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the runs did not start"
        seen |= descendants(proc.pid)
        time.sleep(0.1)            # polling a condition with a deadline, not a synchronisation
    seen |= descendants(proc.pid)
    proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    assert len(seen) >= 3                  # two workers and the controller, at least
    assert not alive(seen)
    assert not processes_mentioning(running)


def test_a_worker_killed_mid_run_fails_that_run_only_and_leaves_no_controller(tmp_path):
    """SIGKILL to the worker running the long scenario: its controller goes with it (the
    kernel's parent-death signal), the run is reported failed, a fresh worker runs the rest."""
    scenarios = write_scenarios(tmp_path / "sc", names=("slow",), duration_s=600.0)
    write_scenarios(tmp_path / "sc", names=("fast",))
    ctl = write_controller(tmp_path / "ctl")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "drill_twin.cli.main", "evaluate",
                             "--controller-cmd", controller_cmd(ctl, name="mine"),
                             "--scenarios", str(scenarios), "--out", str(out), "--workers", "1",
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    running = f"{ctl} --ros-args"
    deadline = time.monotonic() + 120
    while not processes_mentioning(running) or \
            not list(out.glob(".partial-*/runs/mine__slow.mcap")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the long run did not start"
        time.sleep(0.1)            # polling a condition with a deadline, not a synchronisation
    (worker,) = [p for p in descendants(proc.pid) if p in processes_mentioning(
        "drill_twin.evaluate.worker")]
    os.kill(worker, signal.SIGKILL)
    _out, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    rows = _rows(out)
    assert rows[("mine", "slow")]["status"] == "failed"
    assert rows[("mine", "slow")]["reason"] == (
        "the evaluation worker died during the run (exit code -9); see logs/mine__slow.log")
    assert rows[("mine", "fast")]["status"] == "ok"
    deadline = time.monotonic() + 30
    while processes_mentioning(running):       # SIGINT from the kernel: it stops by itself
        assert time.monotonic() < deadline, "the killed worker's controller is still running"
        time.sleep(0.1)


def test_repeated_answers_and_an_intruder_on_clock_are_exact_or_failed_with_reasons(tmp_path):
    """A controller on the stamped command scores as the plain one; answering every state
    twice on it changes nothing (the copies are dropped); on the plain command the copies
    fail the run with the reason, and 200 copies per state stop it at once (no hang); a
    publisher on /clock beside the simulator fails the run naming its node."""
    scenarios = write_scenarios(tmp_path / "scenarios", names=("slow",))
    ctl = write_controller(tmp_path / "ctl")
    out = tmp_path / "out"
    modes = ("good", "stamped", "twice_stamped", "twice", "flood", "clock")
    assert _evaluate("--scenarios", scenarios, "--out", out, "--command-timeout", 3,
                     *[a for mode in modes
                       for a in ("--controller-cmd", controller_cmd(ctl, mode, name=mode))]) == 1
    rows = _rows(out)
    for mode in ("good", "stamped", "twice_stamped"):
        assert rows[(mode, "slow")]["status"] == "ok", rows[(mode, "slow")]
    for key in ("drive_energy_j", "speed_error_rms_rad_s", "surface_torque_peak_nm"):
        assert rows[("stamped", "slow")][key] == rows[("good", "slow")][key] \
            == rows[("twice_stamped", "slow")][key]
    for mode in ("twice", "flood"):
        assert rows[(mode, "slow")]["status"] == "failed"
        assert "motor torque commands on the plain Float64 topic answered no state (more " \
               "than one answer per state)" in rows[(mode, "slow")]["reason"]
    reason = rows[("clock", "slow")]["reason"]
    assert "/clock has a publisher that is not this rig's (node /my_controller)" in reason
    assert not processes_mentioning(str(ctl))


def test_sigterm_ends_controllers_that_ignore_signals_or_daemonise_and_says_so(tmp_path):
    """SIGTERM to evaluate while a controller that ignores SIGINT and SIGTERM and one that
    left a double-forked setsid daemon run: exit 130, and nothing of either is left (the
    launcher is their subreaper and escalates to SIGKILL); the logs say what was killed."""
    scenarios = write_scenarios(tmp_path / "sc", names=("slow",), duration_s=600.0)
    ctl = write_controller(tmp_path / "ctl")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "drill_twin.cli.main", "evaluate",
                             "--controller-cmd", controller_cmd(ctl, "stubborn", name="stubborn"),
                             "--controller-cmd", controller_cmd(ctl, "daemon", name="daemon"),
                             "--scenarios", str(scenarios), "--out", str(out), "--workers", "2",
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    deadline = time.monotonic() + 120
    stages = [f"{ctl} stubborn --ros-args", f"{ctl} daemon --ros-args"]
    staged = lambda name: list(out.glob(f".partial-*/runs/{name}__slow.mcap"))   # noqa: E731
    while not (all(processes_mentioning(s) for s in stages) and staged("stubborn")
               and staged("daemon") and len(processes_mentioning(stages[1])) >= 2):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the runs did not start"
        time.sleep(0.1)            # polling a condition with a deadline, not a synchronisation
    proc.send_signal(signal.SIGTERM)
    _out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    for s in stages:
        assert not processes_mentioning(s), s
    assert not (out / "scorecard.csv").exists() and not list(out.glob(".partial-*"))


def test_the_shipped_example_controller_is_scored_as_the_same_pi(battery):
    """examples/outside_pi.py (the docs' outside controller) on the rig: its runs are ok, one
    answer per state, and it is the test's own PI (the same gains, its integral over the
    fixed period instead of the stamps' differences): the same figures to rounding."""
    from pathlib import Path

    example = Path(__file__).resolve().parents[1] / "examples" / "outside_pi.py"
    out = battery["root"] / "example"
    assert _evaluate("--controller-cmd", f"example={sys.executable} {example}",
                     "--scenarios", battery["scenarios"], "--out", out) == 0
    rows, mine = _rows(out), _rows(battery["out"])
    for s in ("fast", "slow"):
        # it stopped at the launcher's first signal: nothing left to stop or kill
        assert "[drill_twin.launch]" not in (out / "logs" / f"example__{s}.controller.log"
                                             ).read_text()
        r = rows[("example", s)]
        assert r["status"] == "ok" and int(r["states"]) == 201, r
        assert int(r["commands_received"]) >= 200 and int(r["commands_rejected"]) == 0
    r, m = rows[("example", "slow")], mine[("mine", "slow")]
    for name in ("drive_energy_j", "speed_error_rms_rad_s"):
        assert float(r[name]) == pytest.approx(float(m[name]), rel=1e-6), name
