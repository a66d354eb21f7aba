"""Run the jobs on N worker processes (:mod:`drill_twin.evaluate.worker`); no rclpy here.

Each worker holds its own ROS domain id for its whole life, so runs in parallel never see
each other. A thread per worker hands it one job at a time (the rig runs longest first, then
any offline runs: :func:`run_order`) and waits for its answer; the main thread only collects them,
so Ctrl-C and SIGTERM (a KeyboardInterrupt there) are handled at once: every worker gets
SIGTERM (its run stops cleanly: recording finished, controller stopped), then SIGKILL after
a grace; the workers' controllers stop with them. A worker that dies during a job fails that
job only (its reason says so); a fresh worker takes the next one.
"""

from __future__ import annotations

import json
import queue
import signal
import subprocess
import sys
import threading
from pathlib import Path

from drill_twin.live.parent import child_environment

from drill_twin.evaluate.external import STOP_S

STOP_GRACE_S = STOP_S + 3.0      # a worker stops its controller (the launcher's graces) first


class Worker:
    def __init__(self, log_path: Path):
        env = child_environment()
        self.log = open(log_path, "ab")
        self.proc = subprocess.Popen([sys.executable, "-m", "drill_twin.evaluate.worker"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=self.log, env=env, text=True, bufsize=1)
        hello = self.proc.stdout.readline()
        if not hello:
            raise RuntimeError(f"an evaluation worker did not start (exit code "
                               f"{self.proc.wait()}); see {log_path}")
        self.domain_id = json.loads(hello)["domain_id"]
        self.launchers: list[int] = []      # the user controllers' launchers it started

    def run(self, job: dict) -> bool:
        """Hand over one job; True once it answered, False if the worker died."""
        try:
            self.proc.stdin.write(json.dumps(job) + "\n")
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            return False
        while True:
            line = self.proc.stdout.readline()
            if not line:
                return False
            said = json.loads(line)
            if "launcher" not in said:
                self.launchers.clear()      # the job is over: its controller was stopped
                return said.get("index") == job["index"]
            self.launchers.append(int(said["launcher"]))

    def exit_code(self) -> int | None:
        return self.proc.poll()

    def stop(self, grace_s: float = STOP_GRACE_S) -> None:
        """End of input (an idle worker exits), then SIGTERM, then SIGKILL."""
        for action in ("close", signal.SIGTERM, signal.SIGKILL):
            if self.proc.poll() is not None:
                break
            if action == "close":
                try:
                    self.proc.stdin.close()
                except OSError:
                    pass
            else:
                self.proc.send_signal(action)
            try:
                self.proc.wait(timeout=grace_s)
            except subprocess.TimeoutExpired:
                continue
        self.proc.wait()
        self.log.close()
        self._end_launchers()

    def _end_launchers(self) -> None:
        """A launcher that outlived its worker (killed or slow to stop) is asked once more
        and then killed with its session: the evaluation leaves no controller behind."""
        import os
        import select

        for pid in self.launchers:
            try:
                fd = os.pidfd_open(pid)
            except (ProcessLookupError, OSError):
                continue
            try:
                if not select.select([fd], [], [], 0)[0]:
                    os.kill(pid, signal.SIGTERM)
                    if not select.select([fd], [], [], STOP_S)[0]:
                        os.killpg(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            finally:
                os.close(fd)
        self.launchers.clear()


def run_order(job: dict) -> tuple:
    """The order the workers take the jobs in: the rig runs first, longest first (so the last
    runs to finish are short), then the offline runs, longest first (each a small share of a
    rig run's cost: they fill the cores as the rig runs end)."""
    return job["path"] == "offline", -job["duration_s"]


def run_jobs(jobs: list[dict], workers: int, on_done, on_lost, log_dir: Path) -> None:
    """Run every job; ``on_done(job)`` when its outcome file is written, ``on_lost(job,
    reason)`` when its worker died. Both are called in this (the main) thread."""
    todo: queue.Queue = queue.Queue()
    for job in sorted(jobs, key=run_order):
        todo.put(job)
    results: queue.Queue = queue.Queue()
    live: list[Worker] = []
    lock = threading.Lock()
    stopping = threading.Event()

    def serve(slot: int) -> None:
        worker = None
        while not stopping.is_set():
            try:
                job = todo.get_nowait()
            except queue.Empty:
                break
            try:
                if worker is None:
                    worker = Worker(log_dir / f"worker{slot}.log")
                    with lock:
                        live.append(worker)
                    if stopping.is_set():       # interrupted while it started
                        break
            except Exception as exc:       # could not start: this job fails, the slot ends
                results.put(("lost", job, str(exc)))
                return
            if worker.run(job):
                results.put(("done", job, ""))
                continue
            if stopping.is_set():
                return
            worker.stop()
            results.put(("lost", job, f"the evaluation worker died during the run (exit "
                                      f"code {worker.proc.returncode}); see "
                                      f"logs/{job['name']}.log"))
            worker = None
        if worker is not None:
            worker.stop()

    threads = [threading.Thread(target=serve, args=(i,), daemon=True)
               for i in range(max(1, min(workers, len(jobs))))]
    for t in threads:
        t.start()
    try:
        for _ in range(len(jobs)):
            kind, job, reason = _next(results, threads)
            if kind == "done":
                on_done(job)
            else:
                on_lost(job, reason)
    except BaseException:
        stopping.set()
        with lock:
            for w in live:
                if w.exit_code() is None:
                    w.proc.send_signal(signal.SIGTERM)
            for w in live:
                w.stop()
        raise
    finally:
        for t in threads:
            t.join(timeout=STOP_GRACE_S)


def _next(results: queue.Queue, threads):
    """The next result; short waits so that a signal reaches the main thread at once."""
    while True:
        try:
            return results.get(timeout=0.2)
        except queue.Empty:
            if not any(t.is_alive() for t in threads) and results.empty():
                raise RuntimeError("the evaluation workers stopped before every run was done")
