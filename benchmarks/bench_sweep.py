"""Sweep and map throughput against a plain single-process loop over ``simulate()``.

Targets (issue 5, on the 2-core machine): the full paper sweep (3 cases x 2 models x torque
levels every 50 N m from 7000 to 16000 N m, 100 s each: 1086 runs) in under 60 s, and a
41 x 37 map of 100 s closed-loop runs (case 2, D-L, PI) in under 60 s.

Baseline: what a user would write without the sweep engine, a loop of
``simulate(...).summary()`` in one process with the default output (every step). It is timed
on an evenly spread subset of the same runs in the same session and extrapolated per run;
the report says so. Each target is timed ``REPEATS`` times and the median reported.
Also printed: where the time goes (compile/cache load, per-call overhead, the compiled loop
per step, pool start-up).
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time

from drill_twin.case import load_case
from drill_twin.paper.experiment import PAPER_MODELS
from drill_twin.sweep import RunSettings, default_workers, parse_range, run_sweep
from drill_twin.sweep.stick_map import run_map

REPEATS = int(os.environ.get("BENCH_REPEATS", "3"))
CASES = ("case1", "case2", "case3")
TORQUES = "7000:16000:50"
WOBS, RPMS = "40000:120000:2000", "20:200:5"
SETTINGS = RunSettings(duration_s=100.0)
TARGET_S = 60.0


def _median_time(fn, repeats=REPEATS):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), times


def full_sweep():
    torques = parse_range(TORQUES)
    for name in CASES:
        run_sweep(load_case(name), PAPER_MODELS, torques, SETTINGS)


def full_map():
    run_map(load_case("case2"), "distributed", "pi", parse_range(WOBS), parse_range(RPMS),
            SETTINGS)


def baseline_sweep_per_run(stride=15):
    """Plain loop: simulate() with default outputs, then .summary(); seconds per run."""
    from drill_twin.physics import simulate

    torques = parse_range(TORQUES)[::stride]
    n, t0 = 0, time.perf_counter()
    for name in CASES:
        case = load_case(name)
        for m in PAPER_MODELS:
            for t in torques:
                simulate(case, m, t, duration_s=SETTINGS.duration_s).summary()
                n += 1
    return (time.perf_counter() - t0) / n, n


def baseline_map_per_run(stride_w=8, stride_r=6):
    from drill_twin.control import make_controller
    from drill_twin.physics import simulate

    case = load_case("case2")
    n, t0 = 0, time.perf_counter()
    for w in parse_range(WOBS)[::stride_w]:
        cw = case.with_changes(weight_on_bit_n=w)
        for r in parse_range(RPMS)[::stride_r]:
            simulate(cw, "distributed", controller=make_controller("pi", cw, setpoint_rpm=r),
                     duration_s=SETTINGS.duration_s).summary()
            n += 1
    return (time.perf_counter() - t0) / n, n


def where_time_goes():
    """Compile/cache load in a fresh process, per-call overhead, loop cost per step."""
    from drill_twin.physics import simulate

    code = ("import time; t=time.perf_counter(); import drill_twin.sweep.warm; "
            "print(time.perf_counter()-t)")
    load_s = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                  check=True).stdout.split()[-1])
    case = load_case("case2")
    short = statistics.median(_median_time(
        lambda: simulate(case, "distributed", 9000.0, duration_s=0.01, output_dt_s=0.01),
        20)[1])
    long, _ = _median_time(
        lambda: simulate(case, "distributed", 9000.0, duration_s=100.0, output_dt_s=0.01), 5)
    every, _ = _median_time(
        lambda: simulate(case, "distributed", 9000.0, duration_s=100.0), 5)
    t0 = time.perf_counter()
    run_sweep(case, ["lumped"], [9000.0, 9050.0], RunSettings(duration_s=0.01),
              workers=default_workers())
    pool_s = time.perf_counter() - t0
    return {"import + cache load + warm-up (fresh process)": f"{load_s:.2f} s",
            "simulate() per-call overhead (10 steps)": f"{1e3 * short:.2f} ms",
            "compiled loop, D-L, output every 10 ms": f"{1e9 * long / 1e5:.0f} ns/step",
            "compiled loop, D-L, output every step": f"{1e9 * every / 1e5:.0f} ns/step",
            "pool start-up + 2 tiny tasks": f"{pool_s:.2f} s"}


def _report(what, n_runs, median_s, times, per_run_s, n_base):
    base_s = per_run_s * n_runs
    ok = "meets" if median_s < TARGET_S else "MISSES"
    print(f"{what}: {n_runs} runs of {SETTINGS.duration_s:g} s")
    print(f"  parallel ({default_workers()} workers): median {median_s:.1f} s of "
          f"{', '.join(f'{t:.1f}' for t in times)} -> {ok} the {TARGET_S:.0f} s target")
    print(f"  plain loop over simulate(): {1e3 * per_run_s:.1f} ms/run measured on {n_base} "
          f"runs, extrapolated to {base_s:.1f} s for {n_runs}")
    print(f"  speed-up against the plain loop: {base_s / median_s:.1f}x")


def main():
    from drill_twin.sweep import warm  # noqa: F401  (compile/load the core before timing)

    print(f"cores: {default_workers()}, repeats: {REPEATS}")
    for k, v in where_time_goes().items():
        print(f"  {k}: {v}")
    n_sweep = len(CASES) * len(PAPER_MODELS) * len(parse_range(TORQUES))
    per_run, n_base = baseline_sweep_per_run()
    med, times = _median_time(full_sweep)
    _report("full paper sweep", n_sweep, med, times, per_run, n_base)
    n_map = len(parse_range(WOBS)) * len(parse_range(RPMS))
    per_run, n_base = baseline_map_per_run()
    med, times = _median_time(full_map)
    _report("41 x 37 map (case2, D-L, pi)", n_map, med, times, per_run, n_base)


if __name__ == "__main__":
    main()
