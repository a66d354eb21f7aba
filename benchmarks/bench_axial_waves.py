"""Speed of the multi_section model with its axial side on, and against the peers' upwind
scheme.

``python -m benchmarks axial_waves`` (or ``make bench``). ``BENCH_QUICK=1`` shortens every
run (a check that the benchmark works, not a figure).

* One hour of case 5 (2000 m, rgd) at dt = 1 ms with the axial side on, median of 3, against
  the torsional-only multi_section hour of the same case (``axial_dynamics`` 0.0, the law at
  the fixed WOB) in the same run (target: at most 2x).
* Matched accuracy against the peers' method, first-order upwind on the Riemann invariants
  (``benchmarks/_upwind_axial.py``), on the same string: 15 s of the damped case 5 drilling
  from rest (the runs of test/test_physics_multi_axial_chain.py). The error is the larger of
  the RMS gaps of the bit speed (over 2 pi rad/s) and of the WOB (over its mean) to a fine
  reference, the independent lumped chain of the tests (``test/axial_chain_reference.py``,
  1600 segments). The upwind scheme runs at its axial Courant number 1 (dt = dx / c_a, at
  most 1 ms) with 250 to 16 000 cells. Matched accuracy is bracketed as in
  bench_multi_section: the most expensive upwind run still less accurate than the model
  bounds the speed-up below. Target: at least 50x faster. The reference's own uncertainty
  (the chain of half as many segments) is printed too.
"""

from __future__ import annotations

import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks._upwind_axial import largest_step_s, upwind_parameters, upwind_run
from benchmarks._matched import print_matched_cost
from drill_twin.physics import load_case, simulate

QUICK = os.environ.get("BENCH_QUICK", "") not in ("", "0")
HOUR_S = 60.0 if QUICK else 3600.0
ACCURACY_S = 15.0
CELLS = (250, 1000) if QUICK else (250, 500, 1000, 2000, 4000, 8000, 16000)
CHAIN = 400 if QUICK else 1600
CHAIN_DT_S = 5e-5
REPEATS = 1 if QUICK else 3
TORQUE_NM = 10520.0
DAMPED = dict(string_axial_damping_n_s_m2=20.0, string_damping_nm_s_rad_m=0.05)


def _median_time(fn, repeats=REPEATS):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def one_hour() -> float:
    """Seconds for one simulated hour of case 5 with the axial side on, printed."""
    axial = load_case("case5_axial_torsional_2000m")
    torsional = axial.with_changes(axial_dynamics=0.0)
    for case in (axial, torsional):
        simulate(case, model="multi_section", table_torque_nm=TORQUE_NM, duration_s=1.0)

    def hour(case):
        return _median_time(lambda: simulate(case, model="multi_section",
                                             table_torque_nm=TORQUE_NM, duration_s=HOUR_S,
                                             dt_s=1e-3, output_dt_s=0.1))
    a, t = hour(axial), hour(torsional)
    scale = 3600.0 / HOUR_S
    print(f"  case 5, multi_section, axial and rgd: {a * scale:.2f} s per simulated hour; "
          f"torsional only (fixed WOB), same run: {t * scale:.2f} s; ratio {a / t:.2f}x, "
          f"target <= 2x: {'met' if a <= 2.0 * t else 'MISSED'}")
    return a * scale


def _chain(case, n):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))
    from axial_chain_reference import (P_LOAD_S, P_LOAD_X, P_RAMP, P_W0, chain_parameters,
                                       run_chain)
    from axial_runs import LOAD_S, LOAD_X, RAMP_S

    g = chain_parameters(case, n)
    g[P_W0], g[P_RAMP], g[P_LOAD_S], g[P_LOAD_X] = 2 * math.pi, RAMP_S, LOAD_S, LOAD_X
    t0 = time.perf_counter()
    w, wob, _, _ = run_chain(g, ACCURACY_S, CHAIN_DT_S, int(round(1e-3 / CHAIN_DT_S)))
    print(f"  reference: lumped chain of {n} segments, step {CHAIN_DT_S * 1e6:.0f} us "
          f"({time.perf_counter() - t0:.0f} s)")
    return w, wob


def _error(w, wob, ref):
    w0, wob0 = ref
    return max(math.sqrt(np.mean((w - w0) ** 2)) / (2 * math.pi),
               math.sqrt(np.mean((wob - wob0) ** 2)) / wob0.mean())


def matched_accuracy(hour_s: float) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))
    from axial_runs import LOAD_S, LOAD_X, RAMP_S, run_model

    case = load_case("case5_axial_torsional_2000m").with_changes(**DAMPED)
    ref = _chain(case, CHAIN)
    t0 = time.perf_counter()
    _, w, wob, _ = run_model(case, 1e-3, ACCURACY_S)
    model_cost = (time.perf_counter() - t0) * 3600.0 / ACCURACY_S
    target = _error(w, wob, ref)
    print(f"  multi_section, dt 1 ms: error {target:.2e} (this Python-stepped run "
          f"{model_cost:.1f} s per hour; compiled, {hour_s:.2f} s per hour)")
    g0 = upwind_parameters(case, CELLS[0])
    upwind_run(g0, 2 * math.pi, RAMP_S, LOAD_S, LOAD_X, 0.01, largest_step_s(case, CELLS[0]), 1)
    rows = []
    for n in CELLS:
        dt = largest_step_s(case, n)
        every = max(1, math.ceil(1e-3 / dt - 1e-9))
        dt = 1e-3 / every
        t0 = time.perf_counter()
        w, wob = upwind_run(upwind_parameters(case, n), 2 * math.pi, RAMP_S, LOAD_S, LOAD_X,
                            ACCURACY_S, dt, every)
        cost = (time.perf_counter() - t0) * 3600.0 / ACCURACY_S
        err = _error(w, wob, ref)
        rows.append((err, cost))
        print(f"  upwind, {n} cells, dt {dt * 1e3:.4f} ms: error {err:.2e}, {cost:.1f} s per "
              f"hour ({cost / hour_s:.0f}x multi_section)")
    coarse = _chain(case, CHAIN // 2)
    print(f"  the reference's own uncertainty: the chain of half as many segments is "
          f"{_error(*coarse, ref):.2e} off it")
    print_matched_cost(CELLS, rows, target, hour_s, 50.0)


def main() -> None:
    print(f"{'QUICK run (BENCH_QUICK=1): not figures; ' if QUICK else ''}"
          f"load average {os.getloadavg()[0]:.1f}")
    print("one hour at dt = 1 ms:")
    hour = one_hour()
    print(f"matched accuracy, {ACCURACY_S:g} s of the damped case 5 drilling from rest:")
    matched_accuracy(hour)


if __name__ == "__main__":
    main()
