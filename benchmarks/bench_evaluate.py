"""``drill-twin evaluate`` over the standard battery, for one built-in law.

Target (issue 9, on the 2-core machine): the standard battery (``scenarios/standard``) for
one built-in controller in at most 60 s. Timed as a user runs it, ``drill-twin evaluate
--controller pi --out DIR`` in a fresh process (every run on the lockstep rig and recorded
to MCAP, the scorecard and figures written), on all cores (one worker per core), beside the
same command with ``--workers 1``: the same runs one after another, measured in the same
benchmark, alternating, so both see the same machine. Medians of ``BENCH_REPEATS`` (default
3) pairs; each run's own wall time (the longest decides the parallel battery) from the
progress lines; and whether every ``scorecard.csv`` came out byte-identical.

``python -m benchmarks bench_evaluate``; ``DRILL_TWIN_BENCH_EVAL_LAW`` picks the law.
"""

from __future__ import annotations

import os
import re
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
_RUN = re.compile(r"^\[\s*\d+/\d+\] (\S+) on (\S+): (\S+).*\((\d+\.\d+) s\)$")


def battery(out: Path, workers: int | None) -> tuple[float, dict, bytes]:
    """One evaluation in a fresh process: wall time, {scenario: run wall time}, the CSV."""
    argv = [sys.executable, "-m", "drill_twin.cli.main", "evaluate", "--controller", LAW,
            "--out", str(out)]
    if workers is not None:
        argv += ["--workers", str(workers)]
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"evaluate failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    runs = {}
    for line in proc.stderr.splitlines():
        m = _RUN.match(line.strip())
        if m:
            runs[m.group(2)] = float(m.group(4))
    return wall, runs, (out / "scorecard.csv").read_bytes()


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
    par, seq, csvs, runs_par, runs_seq = [], [], set(), [], []
    try:
        for i in range(REPEATS):
            for kind, workers, times, per in (("parallel", None, par, runs_par),
                                              ("sequential", 1, seq, runs_seq)):
                out = root / f"{kind}{i}"
                wall, runs, text = battery(out, workers)
                times.append(wall)
                per.append(runs)
                csvs.add(text)
                shutil.rmtree(out)
                print(f"  {kind} #{i + 1}: {wall:.1f} s", flush=True)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    p, s = statistics.median(par), statistics.median(seq)
    ok = "meets" if p <= TARGET_S else "MISSES"
    print(f"parallel ({cores} workers, the default): median {p:.1f} s of "
          f"{', '.join(f'{t:.1f}' for t in par)} -> {ok} the {TARGET_S:.0f} s target")
    print(f"sequential (--workers 1): median {s:.1f} s of {', '.join(f'{t:.1f}' for t in seq)}"
          f"; sequential / parallel = {s / p:.2f}")
    print(f"scorecard.csv byte-identical over all {2 * REPEATS} evaluations: "
          f"{'yes' if len(csvs) == 1 else f'NO ({len(csvs)} different)'}")
    print(f"load average at the end: {os.getloadavg()[0]:.1f}")
    print("each run's wall time (median; parallel / sequential):")
    for sc in scenarios:
        a = statistics.median(r.get(sc.name, float("nan")) for r in runs_par)
        b = statistics.median(r.get(sc.name, float("nan")) for r in runs_seq)
        print(f"  {sc.name:<24} {sc.duration_s:>6g} s simulated: {a:6.1f} s / {b:6.1f} s")


if __name__ == "__main__":
    main()
