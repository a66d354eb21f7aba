"""``python -m drill_twin.evaluate.worker``: one evaluation worker process.

It reserves a ROS domain id for its whole life (:mod:`drill_twin.live.domains`, a
machine-wide lock) before rclpy is imported, so its rigs, and the user controllers they
start, never meet another worker's or anyone else's. It talks JSON lines with the parent
(:mod:`drill_twin.evaluate.pool`): it says ``{"ready": ..., "domain_id": ...}``, then for each
job line runs the rig (:mod:`drill_twin.evaluate.rig_run`), or the offline core for an offline
job beside the rig runs (:mod:`drill_twin.evaluate.offline`), and answers ``{"index": ...}``
once the job's :class:`~drill_twin.evaluate.outcome.RunOutcome` is saved. During a job the
process's stdout and stderr (the nodes' logs) go to the job's log file. SIGINT or SIGTERM
during a run stops it cleanly (the recording finished, the controller stopped); the worker
then exits 130. It stops when its parent dies.
"""

from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import replace

from drill_twin.live.parent import stop_with_parent

DOMAIN_RANGE = (1, 232)


def run_job(job: dict, domain_id: int, on_launch=None):
    from drill_twin.evaluate.outcome import RunOutcome
    from drill_twin.evaluate.plan import ControllerSpec, job_config
    from drill_twin.evaluate.rig_run import run_builtin, run_external

    if job["path"] == "offline":     # with rig runs, the offline ones share their workers
        from drill_twin.evaluate.offline import run_offline

        return run_offline(job)
    spec = ControllerSpec.from_dict(job["controller"])
    try:
        cfg = job_config(job)
        if spec.external:
            return run_external(cfg, spec.command, spec.label, job["scenario_name"], domain_id,
                                job["controller_log"], job["start_timeout_s"], on_launch)
        cfg.match_timeout_s = job["start_timeout_s"]
        return run_builtin(cfg, spec.label, job["scenario_name"])
    except KeyboardInterrupt:
        raise
    except Exception as exc:      # a bug of ours must not cost the other runs
        import traceback

        traceback.print_exc()
        return RunOutcome.failed(spec.label, job["scenario_name"],
                                 f"the run raised {type(exc).__name__}: {exc}")


class _Redirect:
    """fd 1 and 2 into a file for the length of a job."""

    def __init__(self, path):
        self.path = path

    def __enter__(self):
        sys.stdout.flush()
        sys.stderr.flush()
        self.saved = (os.dup(1), os.dup(2))
        fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        os.close(fd)
        return self

    def __exit__(self, *_exc):
        sys.stdout.flush()
        sys.stderr.flush()
        for target, fd in zip((1, 2), self.saved):
            os.dup2(fd, target)
            os.close(fd)


def main() -> int:
    import signal

    stop_with_parent()
    # SIGTERM as Ctrl-C: between runs too, the worker ends with its clean-up
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    from drill_twin.live.domains import reserve_domain_id

    domain = reserve_domain_id(*DOMAIN_RANGE)
    os.environ["ROS_DOMAIN_ID"] = str(domain.domain_id)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    # the protocol keeps the original stdout; fd 1 then carries only stray prints
    channel = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    import rclpy  # noqa: F401  (after ROS_DOMAIN_ID: the rigs live on the reserved domain)

    channel.write(json.dumps({"ready": True, "domain_id": domain.domain_id}) + "\n")
    try:
        for line in sys.stdin:
            job = json.loads(line)
            with _Redirect(job["log"]):
                cpu = time.process_time()
                outcome = run_job(job, domain.domain_id, lambda pid: channel.write(
                    json.dumps({"launcher": pid}) + "\n"))
                outcome = replace(outcome, cpu_s=time.process_time() - cpu)
                outcome.save(job["outcome"])
            channel.write(json.dumps({"index": job["index"]}) + "\n")
    except KeyboardInterrupt:      # Ctrl-C or SIGTERM (during a run: after its clean stop)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
