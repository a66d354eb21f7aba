"""Issue 13: Ctrl-C at any moment of a rig's start-up exits 130 without a traceback and leaves
no process behind (it used to give a KeyboardInterrupt traceback and exit 1 in the first
0.2 s, while the subcommands' modules were imported).

SIGINT goes to the real console script (``.venv/bin/drill-twin rig``) at a spread of delays
after spawn: ~0 ms, during the imports (numpy, numba, rclpy), the node start-up, the
matching and the run (a 5 s realtime run, so a SIGINT that were lost would show as exit 0
after 5 s). The delay is the stimulus; the exit is waited for with a timeout.

The interpreter's own start-up is not the program's: before Python installs its SIGINT
handler the kernel's default ends the process by the signal (status -SIGINT, what a shell
shows as 130, nothing printed), and during its ``site`` import (the venv's .pth files; the
ROS wheels' bootstrapper re-executes the interpreter there, so it starts twice, ~50 ms here)
CPython itself reports "Fatal Python error: init_import_site" before any line of drill_twin
runs. A sample that lands there did not reach the program and is taken again (at most
:data:`RETRIES` times, each :data:`RETRY_LATER_S` later); every other outcome must be 130.
"""

import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
from proc_helpers import child_pids, exited

DRILL_TWIN = Path(sys.executable).parent / "drill-twin"
DELAYS_S = (0.0, 0.15, 0.3, 0.45, 0.6, 0.8, 1.0, 1.3, 1.6, 2.0, 2.5, 3.2)
PROCESS_DELAYS_S = (0.0, 0.3, 0.8, 1.6, 2.5, 3.5, 5.0)     # its node processes start later
RIG = ["rig", "--duration", "5", "--clock", "realtime"]
EXIT_TIMEOUT_S = 60.0
RETRIES = 5
RETRY_LATER_S = 0.1
INTERPRETER_START = "Fatal Python error: init_import_site"
MARK = "DRILL_TWIN_SIGNAL_TEST"


def _marked(marker: str) -> list:
    """Processes whose environment carries ``marker`` (the rig and every child it made)."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/environ", "rb") as f:
                    if marker.encode() in f.read():
                        found.append(int(entry))
            except OSError:
                pass
    return found


def _interrupt_once(extra: list, delay_s: float):
    """Spawn the rig, SIGINT after ``delay_s``; (exit code, stderr, processes left, stage)."""
    marker = uuid.uuid4().hex
    env = {**os.environ, MARK: marker}
    proc = subprocess.Popen([str(DRILL_TWIN), *RIG, *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    try:
        time.sleep(delay_s)              # the stimulus, not a synchronisation
        children = child_pids(proc.pid)
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=EXIT_TIMEOUT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=EXIT_TIMEOUT_S)
    left = [pid for pid in set(children) | set(_marked(f"{MARK}={marker}"))
            if not exited(pid, EXIT_TIMEOUT_S)]
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    stage = ("run" if "rig [" in err else "nodes" if "[drill_simulator]" in err or children
             else "start-up")
    return proc.returncode, err, left, stage


def _interrupt(extra: list, delay_s: float):
    """One sample; one that lands in the interpreter's start-up (longer on a loaded machine)
    is taken again a little later, at most :data:`RETRIES` times."""
    for attempt in range(RETRIES):
        code, err, left, stage = _interrupt_once(extra, delay_s + attempt * RETRY_LATER_S)
        if INTERPRETER_START not in err:
            return code, err, left, stage + (f" (after {attempt} in the interpreter's start-up)"
                                             if attempt else "")
    pytest.fail(f"{RETRIES} SIGINTs from {delay_s} s on all landed in the interpreter's own "
                f"start-up:\n{err[-1500:]}")


@pytest.mark.parametrize("processes", [False, True], ids=["one_process", "processes"])
def test_ctrl_c_at_any_moment_of_the_start_up_exits_130(processes):
    extra = ["--processes"] if processes else []
    stages = []
    delays = PROCESS_DELAYS_S if processes else DELAYS_S
    for delay_s in delays:
        code, err, left, stage = _interrupt(extra, delay_s)
        stages.append(f"{delay_s:g} s: {stage}")
        before_python = code == -signal.SIGINT and err == ""
        assert code == 130 or before_python, (delay_s, code, err[-3000:])
        assert "Traceback" not in err and "FATAL" not in err, (delay_s, err[-3000:])
        if code == 130:
            assert err.rstrip().endswith("interrupted"), (delay_s, err[-1000:])
        assert not left, f"processes {left} outlived the rig interrupted at {delay_s} s"
    print("stages reached:", ", ".join(stages))
