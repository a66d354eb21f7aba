"""``drill-twin evaluate`` over the standard battery, for one built-in law.

Target (issue 9, on the 2-core machine): the standard battery (``scenarios/standard``) for
one built-in controller in at most 60 s. Timed as a user runs it, ``drill-twin evaluate
--controller pi --out DIR`` in a fresh process (every run on the lockstep rig and recorded
to MCAP, the scorecard and figures written), on all cores (one worker per core), beside the
same command with ``--workers 1``: the same runs one after another, measured in the same
benchmark, alternating, so both see the same machine. Medians of ``BENCH_REPEATS`` (default
3) pairs; whether every ``scorecard.csv`` came out byte-identical; the CPU time of all the
evaluation's processes and each run's wall and CPU time (its progress line), hence the least
time the battery can take on idle cores, max(longest run's CPU, total CPU / cores): the
machine is shared, and what other sessions take shows in the wall times only.

``python -m benchmarks bench_evaluate``; ``DRILL_TWIN_BENCH_EVAL_LAW`` picks the law.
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

REPEATS = int(os.environ.get("BENCH_REPEATS", "3"))
LAW = os.environ.get("DRILL_TWIN_BENCH_EVAL_LAW", "pi")
TARGET_S = 60.0
_RUN = re.compile(r"^\[\s*\d+/\d+\] (\S+) on (\S+): (\S+).*\((\d+\.\d+) s, "
                  r"(\d+\.\d+) s CPU\)$")


def battery(out: Path, workers: int | None) -> tuple[float, float, dict, bytes]:
    """One evaluation in a fresh process: wall time, CPU time of all its processes,
    {scenario: (run wall time, run CPU time)}, the CSV."""
    argv = [sys.executable, "-m", "drill_twin.cli.main", "evaluate", "--controller", LAW,
            "--out", str(out)]
    if workers is not None:
        argv += ["--workers", str(workers)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode != 0:
        raise RuntimeError(f"evaluate failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    runs = {}
    for line in proc.stderr.splitlines():
        m = _RUN.match(line.strip())
        if m:
            runs[m.group(2)] = (float(m.group(4)), float(m.group(5)))
    return wall, cpu, runs, (out / "scorecard.csv").read_bytes()


def main() -> None:
    from drill_twin.scenario import load_scenario, shipped_scenarios
    from drill_twin.sweep.executor import default_workers

    files = shipped_scenarios()
    scenarios = [load_scenario(f) for f in files]
    ticks = sum(round(s.duration_s / s.controller.control_period_s) for s in scenarios)
    cores = default_workers()
    print(f"standard battery: {len(scenarios)} scenarios, "
          f"{sum(s.duration_s for s in scenarios):g} s simulated, {ticks} lockstep control "
          f"periods; controller {LAW}; {cores} core(s); load average "
          f"{os.getloadavg()[0]:.1f} at the start")
    root = Path(tempfile.mkdtemp(prefix="drill_twin_bench_eval_"))
    walls = {"parallel": [], "sequential": []}
    cpus = {"parallel": [], "sequential": []}
    per = {"parallel": [], "sequential": []}
    csvs = set()
    try:
        for i in range(REPEATS):
            for kind, workers in (("parallel", None), ("sequential", 1)):
                out = root / f"{kind}{i}"
                wall, cpu, runs, text = battery(out, workers)
                walls[kind].append(wall)
                cpus[kind].append(cpu)
                per[kind].append(runs)
                csvs.add(text)
                shutil.rmtree(out)
                print(f"  {kind} #{i + 1}: {wall:.1f} s wall, {cpu:.1f} s CPU (all processes); "
                      f"load average {os.getloadavg()[0]:.1f}", flush=True)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    med = {k: statistics.median(v) for k, v in walls.items()}
    p, s = med["parallel"], med["sequential"]
    ok = "meets" if p <= TARGET_S else "MISSES"
    print(f"parallel ({cores} workers, the default): median {p:.1f} s of "
          f"{', '.join(f'{t:.1f}' for t in walls['parallel'])} -> {ok} the {TARGET_S:.0f} s "
          "target")
    print(f"sequential (--workers 1): median {s:.1f} s of "
          f"{', '.join(f'{t:.1f}' for t in walls['sequential'])}; sequential / parallel = "
          f"{s / p:.2f}")
    print(f"scorecard.csv byte-identical over all {2 * REPEATS} evaluations: "
          f"{'yes' if len(csvs) == 1 else f'NO ({len(csvs)} different)'}")
    cpu = statistics.median(cpus["parallel"])
    longest = max(statistics.median(r[sc.name][1] for r in per["parallel"] if sc.name in r)
                  for sc in scenarios)
    print(f"CPU time of a parallel evaluation, all processes: median {cpu:.1f} s; its longest "
          f"run {longest:.1f} s CPU; so on {cores} idle cores it cannot take less than "
          f"max({longest:.1f}, {cpu:.1f} / {cores}) = {max(longest, cpu / cores):.1f} s")
    print("each run (median wall / CPU; parallel, then sequential):")
    for sc in scenarios:
        cells = []
        for kind in ("parallel", "sequential"):
            got = [r[sc.name] for r in per[kind] if sc.name in r]
            cells.append(f"{statistics.median(w for w, _ in got):6.1f} s / "
                         f"{statistics.median(c for _, c in got):5.1f} s" if got else "-")
        print(f"  {sc.name:<24} {sc.duration_s:>6g} s simulated: {cells[0]};  {cells[1]}")


if __name__ == "__main__":
    main()
