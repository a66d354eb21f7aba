"""Lost workers: a killed worker's cells are computed again, never dropped.

Local pool: a task kills its own worker process once (a marker file says it already did);
the pool breaks, and the executor resubmits what had not come back. A sweep whose worker is
killed from outside (SIGKILL, as the OOM killer would) still ends with every level, equal to
an in-process run. Dask: a worker that dies mid-task is replaced and the task rescheduled by
the scheduler (allowed-failures).
"""

import multiprocessing
import os
import signal

import pytest

from drill_twin.case import load_case
from drill_twin.sweep import RunSettings, WorkerLost, run_sweep, run_tasks


def crash_once(task):
    """Double ``value``; the first time ``value == crash_at``, kill this worker instead."""
    marker, value, crash_at = task
    if value == crash_at and not os.path.exists(marker):
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    return 2 * value


def always_crash(task):
    os.kill(os.getpid(), signal.SIGKILL)


def test_local_pool_reruns_the_tasks_of_a_killed_worker(tmp_path):
    marker = str(tmp_path / "crashed")
    tasks = [(marker, v, 5) for v in range(12)]
    got = {}
    run_tasks(crash_once, tasks, lambda i, r: got.setdefault(i, r), workers=2)
    assert os.path.exists(marker), "the crash did not happen: the test tests nothing"
    assert got == {i: 2 * i for i in range(12)}


def test_local_pool_gives_up_with_the_missing_tasks_when_workers_keep_dying():
    with pytest.raises(WorkerLost) as info:
        run_tasks(always_crash, list(range(4)), lambda i, r: None, workers=2, max_restarts=1)
    assert sorted(info.value.missing) == [0, 1, 2, 3]


def test_sweep_whose_worker_is_killed_from_outside_still_has_every_level(tmp_path):
    case = load_case("case1")
    torques = [9000.0 + 100.0 * i for i in range(24)]
    settings = RunSettings(duration_s=40.0)
    killed = []

    def kill_a_worker(fraction):
        if 0 < fraction < 1 and not killed:
            children = multiprocessing.active_children()
            if children:
                os.kill(children[0].pid, signal.SIGKILL)
                killed.append(children[0].pid)

    par = run_sweep(case, ["lumped"], torques, settings, out=tmp_path / "par.csv", workers=2,
                    progress=kill_a_worker)
    assert killed, "no worker was killed: the test tests nothing"
    ser = run_sweep(case, ["lumped"], torques, settings, out=tmp_path / "ser.csv", workers=1)
    assert len(par.rows["lumped"]) == len(torques)
    assert par.rows == ser.rows
    assert (tmp_path / "par.csv").read_bytes() == (tmp_path / "ser.csv").read_bytes()


def test_a_pool_started_early_forks_its_workers_from_that_server(tmp_path):
    """``start_local_pool`` (evaluate calls it before it checks its runs) starts the
    forkserver that ``run_tasks`` then forks its workers from: every worker's parent is the
    server started early, and the tasks give their results as ever."""
    import subprocess
    import sys

    (tmp_path / "early_tasks.py").write_text(
        "import os\n\ndef parent(value):\n    return os.getppid(), 2 * value\n")
    script = (
        "import sys\n"
        f"sys.path.insert(0, {str(tmp_path)!r})\n"
        "from multiprocessing import forkserver\n"
        "from drill_twin.sweep.executor import run_tasks, start_local_pool\n"
        "import early_tasks\n"
        "start_local_pool()\n"
        "server = forkserver._forkserver._forkserver_pid\n"
        "got = {}\n"
        "run_tasks(early_tasks.parent, list(range(6)), got.__setitem__, workers=2)\n"
        "assert server is not None\n"
        "assert {p for p, _ in got.values()} == {server}, (server, got)\n"
        "assert [got[i][1] for i in range(6)] == [0, 2, 4, 6, 8, 10]\n"
        "print('ok')\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-3000:]
