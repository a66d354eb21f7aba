"""The Dask path: a small map on an in-process LocalCluster equals the local run exactly,
and a Dask worker that dies mid-task has its task rescheduled, not dropped."""

import logging
import os
import signal
import sys

import pytest

distributed = pytest.importorskip("distributed")
cloudpickle = pytest.importorskip("cloudpickle")

from drill_twin.case import load_case  # noqa: E402
from drill_twin.sweep import RunSettings, run_tasks  # noqa: E402
from drill_twin.sweep.stick_map import run_map  # noqa: E402


@pytest.fixture(scope="module")
def cluster():
    # worker processes (not threads), so that one can be killed; two keep it light
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=logging.ERROR) as c:
        yield c


def crash_once(task):
    """Double ``value``; the first time ``value == crash_at``, kill this worker process."""
    marker, value, crash_at = task
    if value == crash_at and not os.path.exists(marker):
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    return 2 * value


def test_map_on_a_dask_localcluster_equals_the_local_run(cluster, tmp_path):
    case = load_case("case2")
    wobs, rpms = (60000.0, 100000.0), (40.0, 120.0)
    settings = RunSettings(duration_s=30.0)
    local = run_map(case, "distributed", "pi", wobs, rpms, settings, out=tmp_path / "local.csv",
                    workers=1)
    with distributed.Client(cluster) as client:
        dask = run_map(case, "distributed", "pi", wobs, rpms, settings,
                       out=tmp_path / "dask.csv", scheduler=client)
    assert len(dask.rows) == 4
    assert dask.rows == local.rows
    assert (tmp_path / "dask.csv").read_bytes() == (tmp_path / "local.csv").read_bytes()
    # the map is not trivial: both regimes appear (so equality compares real work)
    assert {r["regime"] for r in local.rows} == {"smooth", "stick_slip"}


def test_dask_reschedules_the_task_of_a_killed_worker(cluster, tmp_path):
    # the workers cannot import this test module: ship crash_once by value
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    marker = str(tmp_path / "crashed")
    tasks = [(marker, v, 3) for v in range(8)]
    got = {}
    try:
        with distributed.Client(cluster) as client:
            run_tasks(crash_once, tasks, lambda i, r: got.setdefault(i, r), scheduler=client)
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    assert os.path.exists(marker), "the crash did not happen: the test tests nothing"
    assert got == {i: 2 * i for i in range(8)}
