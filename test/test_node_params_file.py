"""Issue 13: ``simulator_node``, ``controller_node`` and ``observer_node --params-file`` are as
strict as ``load_case``: each defect of a case file is one line on stderr, the very message
``load_case`` gives, exit 2, no traceback; a missing key is never filled from another case
(a case-3 file without pipe_length_m ran as case3_5700m with case 2's 2000 m).

Every defect goes through every script's ``main()`` in this process (the same code from its
argument list on; ``rclpy.init`` is made to fail, so a defect the check let through fails the
test instead of starting a node); each console script also runs as a subprocess, a few at a
time, on one defect and on the other cases below (an interpreter start-up per defect had
been 27 of them, about 35 s of CPU).
"""

import importlib
import select
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from types import SimpleNamespace

import pytest

from drill_twin.case import CaseError, case_path, load_case
from drill_twin.live.params_file import (check_params_files, entry_matches, node_full_name,
                                        params_files)
from drill_twin.run import schema

BIN = Path(sys.executable).parent
SCRIPTS = ("simulator_node", "controller_node", "observer_node")
CASE3 = case_path("case3").read_text()
TIMEOUT_S = 120.0


def _without(text, key):
    return "".join(line for line in text.splitlines(True) if not line.strip().startswith(key))


def _with(text, line):
    return text.rstrip("\n") + "\n    " + line + "\n"


CASE_DEFECTS = {   # name: file text; load_case gives the message each script must repeat
    "missing": _without(CASE3, "pipe_length_m:"),
    "unknown": _with(CASE3, "bogus_key: 1.0"),
    "misspelt": CASE3.replace("pipe_length_m:", "pipe_lenght_m:"),
    "duplicate": _with(CASE3, "gear_ratio: 7.2"),
    "empty": "",
    "comments_only": "# nothing here\n",
    "two_documents": CASE3 + "---\n" + CASE3,
    "malformed": _with(CASE3, "gear_ratio: [1.0, {"),
    "huge_gear_ratio": CASE3.replace("gear_ratio: 7.2", "gear_ratio: 1.0e+300"),
    "pipe_1e12": CASE3.replace("pipe_length_m: 5700.0", "pipe_length_m: 1.0e+12"),
    "pipe_1e8": CASE3.replace("pipe_length_m: 5700.0", "pipe_length_m: 1.0e+8"),
    "unsigned_exponent": CASE3.replace("gear_ratio: 7.2", "gear_ratio: 1.0e300"),
    "integer": CASE3.replace("gear_ratio: 7.2", "gear_ratio: 7"),
}


def _run(script, argv, timeout_s=TIMEOUT_S):
    return subprocess.run([str(BIN / script), *argv], capture_output=True, text=True,
                          timeout=timeout_s)


def _all(jobs):
    """Run (script, argv) jobs, two at a time (the machine has two cores)."""
    with ThreadPoolExecutor(max_workers=2) as pool:
        return list(pool.map(lambda job: _run(*job), jobs))


def _one_line(proc, script):
    err = proc.stderr.strip()
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert "Traceback" not in proc.stderr and "\n" not in err, proc.stderr[-2000:]
    assert err.startswith(f"{script}: error: "), err
    return err[len(f"{script}: error: "):]


# the defects of the issue for every script; simulator_node (the finding's) gets them all
LISTED = ("missing", "unknown", "misspelt", "duplicate", "empty", "two_documents", "malformed")


def _in_process(script, argv, capsys):
    """``script``'s ``main()`` here, as its console script calls it: (returncode, stderr)."""
    code = importlib.import_module(f"drill_twin.ros.nodes.{script}").main([script, *argv])
    return SimpleNamespace(returncode=code, stderr=capsys.readouterr().err)


def _no_node(*_args, **_kwargs):
    raise AssertionError("the script went past its --params-file check")


def test_every_case_file_defect_is_the_load_case_message_on_one_line(tmp_path, capsys,
                                                                       monkeypatch):
    import rclpy

    monkeypatch.setattr(rclpy, "init", _no_node)
    expected = []
    for name, text in CASE_DEFECTS.items():
        path = tmp_path / f"{name}.yaml"
        path.write_text(text)
        with pytest.raises(CaseError) as info:
            load_case(path)
        for script in SCRIPTS if name in LISTED else SCRIPTS[:1]:
            proc = _in_process(script, ["--ros-args", "--params-file", str(path)], capsys)
            assert _one_line(proc, script) == str(info.value), (name, script)
            expected.append((name, script, str(info.value)))
    assert len(expected) == 27
    messages = {name: msg for name, _s, msg in expected}
    assert messages["missing"].endswith("missing key(s) 'pipe_length_m'")
    assert "(did you mean 'pipe_length_m'?)" in messages["misspelt"]
    assert "'gear_ratio' must be in [0.1, 100]" in messages["huge_gear_ratio"]
    assert "'pipe_length_m' must be in [0.01, 20000] m" in messages["pipe_1e12"]
    # read as ROS 2's own parameter parser reads it: a double (YAML 1.1 read it as text)
    assert messages["unsigned_exponent"].split(": ", 1)[1] == \
        messages["huge_gear_ratio"].split(": ", 1)[1]


def test_each_console_script_gives_a_case_file_defect_on_one_line(tmp_path):
    """The scripts themselves, started as a user starts them: the same one line."""
    path = tmp_path / "misspelt.yaml"
    path.write_text(CASE_DEFECTS["misspelt"])
    with pytest.raises(CaseError) as info:
        load_case(path)
    for proc, script in zip(_all([(s, ["--ros-args", "--params-file", str(path)])
                                  for s in SCRIPTS]), SCRIPTS):
        assert _one_line(proc, script) == str(info.value), script


NODE_ENTRY_DEFECTS = [   # (file text, script, words of the one line)
    ("drill_simulator:\n  ros__parameters:\n    clock_mode: sometimes\n", "simulator_node",
     "clock_mode must be one of lockstep, realtime, got 'sometimes'"),
    ("drill_simulator:\n  ros__parameters:\n    clok_mode: realtime\n", "simulator_node",
     "unknown key(s) 'clok_mode' (did you mean 'clock_mode'?)"),
    ("drill_simulatr:\n  ros__parameters:\n    clock_mode: realtime\n", "simulator_node",
     "entry 'drill_simulatr' names no node (did you mean 'drill_simulator'?)"),
    ("drill_simulator:\n  ros__parameters:\n    publish_rate_hz: 100\n", "simulator_node",
     "publish_rate_hz must be a double, got integer 100 (write 100.0, not 100"),
    ("drill_controller:\n  ros__parameters:\n    kp_nm_s_rad: .nan\n", "controller_node",
     "kp_nm_s_rad must be a finite double, got float nan"),
    ("drill_controller:\n  ros__parameters:\n    kp_nm_s_rad: 3000\n", "controller_node",
     "kp_nm_s_rad must be a double, got integer 3000 (write 3000.0, not 3000"),
    ("drill_observer:\n  ros__parameters:\n    surface_topic: /elsewhere\n", "observer_node",
     "surface_topic must be one of /drill/joint_states, /drill/surface_measurements"),
    ("/**:\n  ros__parameters:\n    weight_on_bit_n: 90000.0\n", "observer_node",
     "missing key(s) 'case_name', 'shear_modulus_pa'"),
]


def _argv(path):
    return ["script", "--ros-args", "--params-file", str(path)]


@pytest.mark.parametrize("text, script, words", NODE_ENTRY_DEFECTS)
def test_node_entries_are_checked_by_the_run_schema_and_misspellings_named(tmp_path, text,
                                                                          script, words):
    path = tmp_path / "entry.yaml"
    path.write_text(text)
    node_key = {"simulator_node": schema.SIMULATOR, "controller_node": schema.CONTROLLER,
                "observer_node": schema.OBSERVER}[script]
    with pytest.raises(CaseError) as info:
        check_params_files(_argv(path), node_key)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and words in message and "\n" not in message


def test_a_node_entry_defect_is_one_line_from_the_script_too(tmp_path):
    text, script, words = NODE_ENTRY_DEFECTS[0]
    path = tmp_path / "entry.yaml"
    path.write_text(text)
    assert words in _one_line(_run(script, _argv(path)[1:]), script)


def test_a_missing_file_and_a_missing_value_are_one_line_errors(tmp_path):
    with pytest.raises(CaseError, match="parameter file not found"):
        check_params_files(_argv(tmp_path / "none.yaml"), schema.SIMULATOR)
    with pytest.raises(CaseError, match="the ROS argument --params-file needs a value"):
        check_params_files(["script", "--ros-args", "--params-file"], schema.SIMULATOR)
    err = _one_line(_run("simulator_node", ["--ros-args", "--params-file",
                                            str(tmp_path / "none.yaml")]), "simulator_node")
    assert err == f"parameter file not found: {tmp_path / 'none.yaml'}"


def _start_and_read_until(argv, words, deadline_s=TIMEOUT_S):
    """Start simulator_node, read stderr until a line holds ``words``; SIGINT; (line, rc)."""
    proc = subprocess.Popen([str(BIN / "simulator_node"), *argv], stderr=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, text=True)
    deadline, seen = time.monotonic() + deadline_s, []
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([proc.stderr], [], [], deadline - time.monotonic())
            line = proc.stderr.readline() if ready else ""
            if not line:
                break
            seen.append(line)
            if words in line:
                proc.send_signal(signal.SIGINT)
                proc.communicate(timeout=deadline_s)
                return line, proc.returncode
        pytest.fail(f"no line with {words!r}:\n" + "".join(seen))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=deadline_s)


def test_a_whole_case_file_with_node_entries_runs_that_case(tmp_path):
    path = tmp_path / "case3_realtime.yaml"
    path.write_text(CASE3 + "drill_simulator:\n  ros__parameters:\n    clock_mode: realtime\n"
                    "    publish_rate_hz: 50.0\ndrill_controller:\n  ros__parameters:\n"
                    "    controller: ztorque\n")
    line, code = _start_and_read_until(["--ros-args", "--params-file", str(path)],
                                       "case3_5700m, distributed model")
    assert "50 Hz" in line and "realtime clock" in line and code == 0


def test_a_key_the_file_leaves_out_is_never_taken_from_the_case_parameter(tmp_path):
    """``-p case:=case4`` with a case-2 file: the multi_section keys case 4 sets and the file
    leaves out are the schema's defaults (the file's case), not case 4's sections."""
    import rclpy

    from drill_twin.ros.nodes.simulator_node import SimulatorNode

    argv = ["simulator_node", "--ros-args", "--params-file", str(case_path("case2")),
            "-p", "case:=case4"]
    base = check_params_files(argv, schema.SIMULATOR)
    assert base == load_case("case2")
    assert load_case("case4").section_lengths_m          # what would have been filled in
    context = rclpy.Context()
    rclpy.init(args=argv, context=context)
    node = None
    try:
        node = SimulatorNode(context=context, case_base=base)
        assert node.case == load_case("case2")
        assert node.case.section_lengths_m == ()
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.shutdown(context=context)


def test_ros_argument_parsing():
    argv = ["x", "--executor", "single", "--ros-args", "-p", "a:=1", "--params-file", "f1",
            "-r", "__ns:=/rig1", "--", "--params-file", "not_ros", "--ros-args",
            "--params-file", "f2", "-r", "drill_controller:__node:=other"]
    assert params_files(argv) == ["f1", "f2"]
    assert node_full_name(argv, "drill_simulator") == "/rig1/drill_simulator"
    assert node_full_name(argv, "drill_controller") == "/rig1/other"
    for pattern, name, hit in (("/**", "/a/drill_simulator", True),
                               ("drill_simulator", "/drill_simulator", True),
                               ("drill_simulator", "/rig1/drill_simulator", False),
                               ("/**/drill_simulator", "/rig1/drill_simulator", True),
                               ("/rig1/*", "/rig1/drill_simulator", True),
                               ("/rig1/*", "/rig1/a/drill_simulator", False),
                               ("/drill_controller", "/drill_simulator", False)):
        assert entry_matches(pattern, name) is hit, (pattern, name)


def test_the_rig_processes_still_start_from_the_case_file():
    """The rig passes the shipped case file plus -p run parameters: accepted as before."""
    from drill_twin.rig.processes import node_command

    argv = node_command("drill_twin.ros.nodes.simulator_node", {"clock_mode": "lockstep"},
                        case_path("case3"), None)
    assert check_params_files(argv, schema.SIMULATOR) == load_case("case3")
    assert argv[-2:] == ["-p", "clock_mode:=lockstep"]
