"""The physics core against an earlier version of itself: same run, interleaved, CPU time.

``DRILL_TWIN_BENCH_BEFORE=/path/to/an/older/checkout python -m benchmarks core_ab`` (say
``git worktree add /tmp/before <commit>``). Without it the benchmark says so and skips.

Each round runs one fresh process per tree (before, then this one), each timing the same
offline runs (dt = 1 ms, a sample every 0.1 s) as the process CPU time (``process_time``:
a loaded machine steals wall time, not CPU time), the median of 3 repeats after a warm-up
run; a first round fills each tree's compile cache and is not counted. The figure is the
median over the rounds and the after/before ratio, which is what to compare on a shared
machine. A speed claim such as "every figure within noise" is a ratio near 1 here.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROUNDS = 3
RUNS = [("case2", "lumped", 9250.0, 600.0), ("case2", "distributed", 9250.0, 600.0),
        ("case3", "distributed", 10000.0, 3600.0), ("case4", "multi_section", 10000.0, 600.0)]

_PROBE = """
import json, sys, time
from drill_twin.physics import load_case, simulate
out = {}
for name, model, torque, duration in json.loads(sys.argv[1]):
    case = load_case(name)
    simulate(case, model=model, table_torque_nm=torque, duration_s=1.0)
    times = []
    for _ in range(3):
        t0 = time.process_time()
        simulate(case, model=model, table_torque_nm=torque, duration_s=duration, dt_s=1e-3,
                 output_dt_s=0.1)
        times.append(time.process_time() - t0)
    out[f"{name} {model} {duration:.0f} s"] = sorted(times)[1]
print(json.dumps(out))
"""


def _one(tree: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree))
    done = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(RUNS)], cwd=tree, env=env,
                          capture_output=True, text=True, check=False)
    if done.returncode:
        raise RuntimeError(f"the probe failed in {tree}: {done.stderr.strip()[-500:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(rounds: int = ROUNDS) -> None:
    before = os.environ.get("DRILL_TWIN_BENCH_BEFORE", "")
    if not before or not (Path(before) / "drill_twin").is_dir():
        print("  skipped: set DRILL_TWIN_BENCH_BEFORE to a checkout of the version to "
              "compare with (git worktree add /tmp/before <commit>)")
        return
    trees = {"before": Path(before).resolve(), "after": Path(__file__).resolve().parents[1]}
    figures = {label: [] for label in trees}
    for r in range(rounds + 1):
        for label, tree in trees.items():
            result = _one(tree)
            if r:                            # round 0 fills the compile caches
                figures[label].append(result)
    print(f"  before: {trees['before']}; {rounds} interleaved rounds, CPU s, medians")
    for run in figures["after"][0]:
        b = statistics.median(f[run] for f in figures["before"])
        a = statistics.median(f[run] for f in figures["after"])
        print(f"  {run:28s} before {b:.3f} s, after {a:.3f} s, after/before {a / b:.2f}")


if __name__ == "__main__":
    main()
