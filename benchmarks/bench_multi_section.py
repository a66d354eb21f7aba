"""Speed of the multi_section model (issue 8), and against the peers' upwind scheme.

``python -m benchmarks multi_section`` (or ``make bench``). ``BENCH_QUICK=1`` shortens every
run (a check that the benchmark works, not a figure).

* One hour of case 4 (4700 m deviated, damping and wall friction on, default node spacing)
  at dt = 1 ms: median of 3 (target: at most 5 s on one core), beside the D-L model's hour of
  case 3 as the same-run baseline.
* Matched accuracy against the peers' method, first-order upwind on the Riemann invariants
  (``benchmarks/_upwind.py``), on the same string and run: 20 s of stick-slip from rest at
  26 kN m. Accuracy is the RMS bit-speed error over the run, divided by the mean table
  speed, against a fine reference: the independent lumped chain of the tests
  (``test/chain_reference.py``, 544 segments, converged in its step). The upwind scheme runs
  at the largest step up to 1 ms that its Courant number allows, with 250 to 8000 cells; its
  cell count at the multi_section model's accuracy is interpolated (log-log) between the two
  counts around it, and so is its cost per simulated hour. Target: at least 20x faster than
  the upwind scheme at matched accuracy.
"""

from __future__ import annotations

import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks._upwind import largest_step_s, upwind_speeds
from drill_twin.physics import load_case, simulate

QUICK = os.environ.get("BENCH_QUICK", "") not in ("", "0")
HOUR_S = 60.0 if QUICK else 3600.0
ACCURACY_S = 10.0 if QUICK else 20.0
TORQUE_NM = 26000.0
CELLS = (250, 500, 1000) if QUICK else (250, 500, 1000, 2000, 4000, 8000)
CHAIN_LEVEL = 3 if QUICK else 5            # 136 / 544 segments
REPEATS = 1 if QUICK else 3


def _median_time(fn, repeats=REPEATS):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def one_hour() -> float:
    """Seconds for one simulated hour of case 4 (the multi_section model), printed."""
    case4, case3 = load_case("case4"), load_case("case3")
    for case, model in ((case4, "multi_section"), (case3, "distributed")):
        simulate(case, model=model, table_torque_nm=TORQUE_NM, duration_s=1.0)   # compile
    ms = _median_time(lambda: simulate(case4, model="multi_section", table_torque_nm=TORQUE_NM,
                                       duration_s=HOUR_S, dt_s=1e-3, output_dt_s=0.1))
    dl = _median_time(lambda: simulate(case3, model="distributed", table_torque_nm=10000.0,
                                       duration_s=HOUR_S, dt_s=1e-3, output_dt_s=0.1))
    scale = 3600.0 / HOUR_S
    from drill_twin.physics.string_layout import string_layout

    lay = string_layout(case4, 1e-3)
    print(f"  case 4, multi_section, {lay.n_lines} sub-lines ({lay.steps_per_node} steps, "
          f"{lay.steps_per_node * case4.wave_speed_m_s * 1e-3:.0f} m per node): "
          f"{ms * scale:.2f} s per simulated hour ({ms * 1e9 / (HOUR_S * 1e3):.0f} ns/step); "
          f"target <= 5 s: {'met' if ms * scale <= 5.0 else 'MISSED'}")
    print(f"  baseline, same run: case 3, distributed (D-L), {dl * scale:.2f} s per hour "
          f"(multi_section costs {ms / dl:.1f}x the D-L step)")
    return ms * scale


def _reference(case):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))
    from chain_reference import chain_speeds, segment_counts

    counts = segment_counts(case, 16, CHAIN_LEVEL)
    shortest = min(s.length_m / m for s, m in zip(case.sections, counts))
    h = 1e-3 / math.ceil(1e-3 / min(2.5e-4, 0.03 * shortest / case.wave_speed_m_s))
    t0 = time.perf_counter()
    speeds, _ = chain_speeds(case, counts, TORQUE_NM, ACCURACY_S, h, int(round(1e-3 / h)))
    print(f"  reference: lumped chain of {sum(counts)} segments, step {h * 1e6:.0f} us "
          f"({time.perf_counter() - t0:.1f} s)")
    return speeds


def _error(bit, ref):
    return float(np.sqrt(np.mean((bit - ref[:, 1]) ** 2)) / np.mean(ref[:, 0]))


def _interpolate(x, pairs):
    """log-log interpolation of y at error x between the (error, y) pairs bracketing it."""
    for (e1, y1), (e2, y2) in zip(pairs, pairs[1:]):
        if min(e1, e2, x) > 0.0 and e2 <= x <= e1 and e1 != e2:
            f = math.log(x / e1) / math.log(e2 / e1)
            return math.exp(math.log(y1) + f * (math.log(y2) - math.log(y1)))
    return None


def matched_accuracy(multi_hour_s: float) -> None:
    case = load_case("case4")
    ref = _reference(case)
    res = simulate(case, model="multi_section", table_torque_nm=TORQUE_NM,
                   duration_s=ACCURACY_S, dt_s=1e-3)
    target = _error(res.bit_speed_rad_s, ref)
    print(f"  multi_section, default spacing, dt 1 ms: error {target:.2e}, "
          f"{multi_hour_s:.2f} s per hour")
    rows = []
    for n in CELLS:
        dt = largest_step_s(case, n)
        every = int(round(1e-3 / dt))
        bit = upwind_speeds(case, n, TORQUE_NM, ACCURACY_S, dt, every)[:, 1]
        err = _error(bit, ref)
        timed_s = min(60.0, HOUR_S)
        cost = _median_time(lambda: upwind_speeds(case, n, TORQUE_NM, timed_s, dt, every),
                            repeats=1) * 3600.0 / timed_s
        rows.append((err, cost))
        print(f"  upwind, {n} cells, dt {dt * 1e3:.3f} ms: error {err:.2e}, "
              f"{cost:.1f} s per hour ({cost / multi_hour_s:.0f}x multi_section)")
    cost = _interpolate(target, rows)
    if cost is None:
        best = min(rows)
        side = "more accurate than every upwind run" if target < best[0] else \
            "less accurate than every upwind run"
        print(f"  matched accuracy: multi_section is {side}; no interpolation")
        return
    ratio = cost / multi_hour_s
    print(f"  matched accuracy (upwind interpolated to error {target:.2e}): {cost:.1f} s per "
          f"hour, {ratio:.0f}x multi_section; target >= 20x: "
          f"{'met' if ratio >= 20.0 else 'MISSED'}")


def main() -> None:
    print(f"{'QUICK run (BENCH_QUICK=1): not figures; ' if QUICK else ''}"
          f"load average {os.getloadavg()[0]:.1f}")
    print("one hour at dt = 1 ms:")
    hour = one_hour()
    print(f"matched accuracy, {ACCURACY_S:g} s of stick-slip from rest, case 4, 26 kN m:")
    matched_accuracy(hour)


if __name__ == "__main__":
    main()
