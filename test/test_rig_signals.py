"""Ctrl-C and SIGTERM on a recording ``drill-twin rig``: exit 130, no error logged from inside a
callback, and a finished MCAP file (summary and index), in one process and as OS processes."""

import os
import signal
import subprocess
import sys

import pytest

from drill_twin.recording.reader import describe
from proc_helpers import child_pids, exited

DEADLINE_S = 60.0


def _run_until_progress(cmd, env):
    """Start ``cmd`` and return it once its progress bar shows the run advancing."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, bufsize=1)
    seen = []
    for line in proc.stderr:             # progress lines go to stderr, one per percent step
        seen.append(line)
        if line.startswith("rig [") and "%" in line:
            return proc, seen
    proc.wait(timeout=DEADLINE_S)
    pytest.fail(f"the rig ended before it made progress (rc {proc.returncode}):\n"
                + "".join(seen))


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("processes", [False, True], ids=["one_process", "processes"])
def test_signal_stops_the_rig_cleanly_and_finishes_the_recording(tmp_path, sig, processes):
    mcap = tmp_path / "run.mcap"
    cmd = [sys.executable, "-m", "drill_twin.cli.main", "rig", "--clock", "realtime",
           "--duration", "120", "--record", str(mcap)] + (["--processes"] if processes else [])
    proc, seen = _run_until_progress(cmd, dict(os.environ))
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=DEADLINE_S)
    err = "".join(seen) + err
    assert proc.returncode == 130, err
    assert "interrupted" in err
    assert "FATAL" not in err and "Traceback" not in err, err
    info = describe(mcap)
    assert info.complete, "the recording has no summary and index"
    assert info.intact_bytes == info.size
    assert info.topics["/drill/joint_states"].count > 0


def test_node_processes_stop_when_the_rig_is_killed(tmp_path):
    """SIGKILL of the rig (no teardown runs): its node processes still stop, and the
    recorder's file is finished (they get SIGINT from the kernel when their parent dies)."""
    mcap = tmp_path / "run.mcap"
    cmd = [sys.executable, "-m", "drill_twin.cli.main", "rig", "--clock", "realtime",
           "--duration", "120", "--processes", "--record", str(mcap)]
    proc, _seen = _run_until_progress(cmd, dict(os.environ))
    children = child_pids(proc.pid)
    assert len(children) == 3, children          # recorder, controller, simulator
    proc.kill()
    proc.wait(timeout=DEADLINE_S)
    left = [pid for pid in children if not exited(pid, DEADLINE_S)]
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, f"node processes {left} outlived their rig"
    assert describe(mcap).complete


