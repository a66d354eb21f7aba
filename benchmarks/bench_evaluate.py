"""``drill-twin evaluate`` over the standard battery: built-in laws offline, and on the rig.

Target (on the 2-core machine): the four built-in laws on the standard battery
(``scenarios/standard``) in at most 20 s, as a user runs it (``drill-twin evaluate --out DIR``
in a fresh process: the laws through the offline core, the scorecard and figures written).
In the same benchmark, alternating so that both see the same machine:

* the same evaluation with ``--workers 1`` and ``--workers 2`` (the offline side of the
  ``--workers`` rule, drill_twin.evaluate.plan.default_workers);
* the rig path: one law (``DRILL_TWIN_BENCH_EVAL_LAW``, default pi) with ``--on-rig`` (every
  run on the lockstep rig, recorded to MCAP) on one worker and on two (the rig side of the
  rule), beside the same law offline; its CSV must be the offline one, byte for byte;
* an outside controller (``examples/outside_pi.py``, plain rclpy, its own process per run)
  on the rig, on the default workers (one per core) and on one more (target: at most 60 s on
  this machine).

Medians of ``BENCH_REPEATS`` (default 1: the rig side takes minutes) rounds; the CPU time of
all the evaluation's processes; the load average before and after (the machine is shared).

``python -m benchmarks bench_evaluate``.
"""

from __future__ import annotations

import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPEATS = int(os.environ.get("BENCH_REPEATS", "1"))
LAW = os.environ.get("DRILL_TWIN_BENCH_EVAL_LAW", "pi")
TARGET_S = 20.0
OUTSIDE_TARGET_S = 60.0        # one outside controller on the standard battery
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "outside_pi.py"
OUTSIDE = f"outside={sys.executable} {EXAMPLE}"


_RUN = re.compile(r"^\[\s*\d+/\d+\] .*\((offline|rig), (\d+\.\d+) s, (\d+\.\d+) s CPU\)$")


def evaluation(out: Path, *options: str) -> tuple[float, float, bytes]:
    """One evaluation in a fresh process: wall time, CPU time (the larger of what its
    processes report to it and the sum of its runs' own CPU times: the offline pool's
    workers are not its children), the CSV."""
    argv = [sys.executable, "-m", "drill_twin.cli.main", "evaluate", "--out", str(out),
            *options]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        raise RuntimeError(f"evaluate {' '.join(options)} failed ({proc.returncode}):\n"
                           f"{proc.stderr[-2000:]}")
    runs = sum(float(m.group(3)) for m in map(_RUN.match, proc.stderr.splitlines()) if m)
    return wall, max(cpu, runs), (out / "scorecard.csv").read_bytes()


_CORES = len(os.sched_getaffinity(0))      # the rig's rule: one run per core; one more here
KINDS = (
    ("four laws offline, default workers", ()),
    ("four laws offline, --workers 1", ("--workers", "1")),
    ("four laws offline, --workers 2", ("--workers", "2")),
    (f"{LAW} offline, default workers", ("--controller", LAW)),
    (f"{LAW} on the rig (--on-rig), default workers", ("--controller", LAW, "--on-rig")),
    (f"{LAW} on the rig (--on-rig), --workers 2", ("--controller", LAW, "--on-rig",
                                                   "--workers", "2")),
    ("outside controller on the rig, default workers", ("--controller-cmd", OUTSIDE)),
    (f"outside controller on the rig, --workers {_CORES + 1}",
     ("--controller-cmd", OUTSIDE, "--workers", str(_CORES + 1))),
)


def main() -> None:
    from drill_twin.evaluate.plan import default_workers
    from drill_twin.scenario import load_scenario, shipped_scenarios
    from drill_twin.sweep.executor import default_workers as cores

    scenarios = [load_scenario(f) for f in shipped_scenarios()]
    ticks = sum(round(s.duration_s / s.controller.control_period_s) for s in scenarios)
    n = len(scenarios)
    print(f"standard battery: {n} scenarios, {sum(s.duration_s for s in scenarios):g} s "
          f"simulated, {ticks} control periods per controller; {cores()} core(s): default "
          f"--workers {default_workers('offline', 5 * n)} offline, "
          f"{default_workers('rig', n)} on the rig; load average {os.getloadavg()[0]:.1f} "
          f"at the start", flush=True)
    root = Path(tempfile.mkdtemp(prefix="drill_twin_bench_eval_"))
    walls = {k: [] for k, _ in KINDS}
    cpus = {k: [] for k, _ in KINDS}
    csvs = {k: set() for k, _ in KINDS}
    try:
        # once, untimed: the compiled core's cache is loaded as a user's second run finds it
        evaluation(root / "warm", "--controller", LAW, "--scenarios", "standard/steady_60rpm")
        for i in range(REPEATS):
            for kind, options in KINDS:
                out = root / f"run{i}"
                wall, cpu, text = evaluation(out, *options)
                walls[kind].append(wall)
                cpus[kind].append(cpu)
                csvs[kind].add(text)
                shutil.rmtree(out)
                print(f"  #{i + 1} {kind}: {wall:.1f} s wall, {cpu:.1f} s CPU; load average "
                      f"{os.getloadavg()[0]:.1f}", flush=True)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    med = {k: statistics.median(v) for k, v in walls.items()}
    first = KINDS[0][0]
    ok = "meets" if med[first] <= TARGET_S else "MISSES"
    print(f"{first}: median {med[first]:.1f} s -> {ok} the {TARGET_S:.0f} s target")
    for kind, _ in KINDS:
        print(f"  {kind:<48} median {med[kind]:6.1f} s wall, "
              f"{statistics.median(cpus[kind]):6.1f} s CPU")
    law_offline, law_rig = KINDS[3][0], KINDS[4][0]
    print(f"rig / offline for {LAW}: {med[law_rig] / med[law_offline]:.1f}x the wall time")
    same = csvs[law_offline] == csvs[law_rig] == csvs[KINDS[5][0]] and \
        len(csvs[law_offline]) == 1
    print(f"{LAW}'s scorecard.csv offline and on the rig (default and 2 workers) byte-identical: "
          f"{'yes' if same else 'NO'}")
    outside = KINDS[6][0]
    ok = "meets" if med[outside] <= OUTSIDE_TARGET_S else "MISSES"
    print(f"{outside}: median {med[outside]:.1f} s -> {ok} the {OUTSIDE_TARGET_S:.0f} s "
          f"target; its scorecard.csv the same on every worker count: "
          f"{'yes' if len(set().union(*(csvs[k] for k, _ in KINDS[6:]))) == 1 else 'NO'}")
    four = set().union(*(csvs[k] for k, _ in KINDS[:3]))
    print(f"the four laws' scorecard.csv the same on every worker count: "
          f"{'yes' if len(four) == 1 else 'NO'}")


if __name__ == "__main__":
    main()
