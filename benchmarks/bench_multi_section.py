"""Speed of the multi_section model (issue 8), and against the peers' upwind scheme.

``python -m benchmarks multi_section`` (or ``make bench``). ``BENCH_QUICK=1`` shortens every
run (a check that the benchmark works, not a figure).

* One hour of case 4 (4700 m deviated, damping and wall friction on, default node spacing)
  at dt = 1 ms: median of 3 (target: at most 5 s on one core), beside the D-L model's hour of
  case 3 as the same-run baseline; and one hour of a 1 kg m^2 bit on collars at 1 ms.
* Matched accuracy against the peers' method, first-order upwind on the Riemann invariants
  (``benchmarks/_upwind.py``), on the same string: 60 s of case 4 from rest at 26 kN m, a
  stick-slip run. Accuracy is what a drilling engineer reads off such a run: the stick
  fraction, the peak bit speed, the stick-slip period (of the sticks longer than 0.1 s) and
  the mean table speed of the second half; the error is the largest relative error of the
  four against a fine reference, the independent lumped chain of the tests
  (``test/chain_reference.py``, 544 segments, converged in its step). The upwind scheme runs
  at the largest step up to 1 ms that its Courant number allows, with 250 to 16 000 cells.
  Matched accuracy is bracketed: the most expensive upwind run still less accurate than the
  model bounds the speed-up below, the cheapest one as accurate bounds it above. Target: at
  least 20x faster than the upwind scheme. The reference's own uncertainty (the chain of half
  as many segments) and the RMS gap of the bit speed over the first 20 s are printed too
  (the RMS gap hides the stick fraction: the first stick, from rest, is the same for all).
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
from benchmarks._matched import print_matched_cost
from drill_twin.physics import load_case, simulate

QUICK = os.environ.get("BENCH_QUICK", "") not in ("", "0")
HOUR_S = 60.0 if QUICK else 3600.0
ACCURACY_S = 45.0 if QUICK else 60.0
RMS_S = 20.0                                # the window of the secondary RMS measure
TORQUE_NM = 26000.0
CELLS = (250, 1000) if QUICK else (250, 500, 1000, 2000, 4000, 8000, 16000)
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
    from drill_twin.physics.models.multi_section_lines import sub_lines

    lay = sub_lines(case4, 1e-3)
    print(f"  case 4, multi_section, {lay.n_lines} sub-lines ({lay.steps_per_node} steps, "
          f"{lay.steps_per_node * case4.wave_speed_m_s * 1e-3:.0f} m per node): "
          f"{ms * scale:.2f} s per simulated hour ({ms * 1e9 / (HOUR_S * 1e3):.0f} ns/step); "
          f"target <= 5 s: {'met' if ms * scale <= 5.0 else 'MISSED'}")
    print(f"  baseline, same run: case 3, distributed (D-L), {dl * scale:.2f} s per hour "
          f"(multi_section costs {ms / dl:.1f}x the D-L step)")
    return ms * scale


def light_bit_hour() -> float:
    """Seconds for one simulated hour of a 1 kg m^2 bit under 2000 m of 5 in pipe and 200 m
    of 8 in collars (case 2's rig and law) at dt = 1 ms, printed: the ends are integrated
    against the line impedance, so the light bit takes the default step (the earlier Heun
    ends needed dt <= 66 us here, 15x the steps)."""
    base = load_case("case2")
    case = base.with_changes(
        section_lengths_m=[2000.0, 200.0], bit_inertia_kg_m2=1.0,
        section_outer_diameters_m=[base.pipe_outer_diameter_m, 0.2032],
        section_inner_diameters_m=[base.pipe_inner_diameter_m, 0.0714375])
    simulate(case, model="multi_section", table_torque_nm=14000.0, duration_s=1.0)
    cost = _median_time(lambda: simulate(case, model="multi_section", table_torque_nm=14000.0,
                                         duration_s=HOUR_S, dt_s=1e-3, output_dt_s=0.1))
    print(f"  a 1 kg m^2 bit on 200 m of collars under 2000 m of pipe, dt = 1 ms: "
          f"{cost * 3600.0 / HOUR_S:.2f} s per simulated hour")
    return cost * 3600.0 / HOUR_S


def _reference(case, level=CHAIN_LEVEL):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))
    from chain_reference import chain_speeds, segment_counts

    counts = segment_counts(case, 16, level)
    shortest = min(s.length_m / m for s, m in zip(case.sections, counts))
    h = 1e-3 / math.ceil(1e-3 / min(2.5e-4, 0.03 * shortest / case.wave_speed_m_s))
    t0 = time.perf_counter()
    speeds, _ = chain_speeds(case, counts, TORQUE_NM, ACCURACY_S, h, int(round(1e-3 / h)))
    print(f"  reference: lumped chain of {sum(counts)} segments, step {h * 1e6:.0f} us "
          f"({time.perf_counter() - t0:.0f} s)")
    return speeds[:, 0], speeds[:, 1]


def _figures(w_rt, w_b):
    """(stick fraction, peak bit speed, period of the long sticks, mean table speed) of the
    second half of a run sampled every 1 ms."""
    from drill_twin.metrics import summarize

    t = np.arange(len(w_b)) * 1e-3
    s = summarize(t, w_rt, w_b)
    stuck = np.concatenate([[False], w_b == 0.0, [False]])
    edges = np.flatnonzero(np.diff(stuck.astype(int)))
    starts, ends = edges[::2], edges[1::2]
    keep = (t[np.minimum(ends, len(t) - 1)] - t[starts] > 0.1) & (t[starts] >= t[-1] / 2)
    period = float(np.diff(t[starts[keep]]).mean()) if keep.sum() > 1 else math.nan
    return np.array([s.stick_fraction, s.bit_speed_max_rad_s, period, s.mean_table_speed_rad_s])


def _errors(w_rt, w_b, ref):
    """(largest relative figure error, RMS bit-speed gap of the first RMS_S / mean speed)."""
    rel = np.abs(_figures(w_rt, w_b) / ref["figures"] - 1.0)
    worst = float(np.nanmax(rel)) if not np.isnan(rel).all() else math.inf
    if np.isnan(rel).any():
        worst = math.inf                    # no stick-slip period: the figures are wrong
    n = int(round(RMS_S * 1e3)) + 1
    rms = float(np.sqrt(np.mean((w_b[:n] - ref["w_b"][:n]) ** 2)) / np.mean(ref["w_rt"][:n]))
    return worst, rms


def _text(err: float) -> str:
    return f"{err:.2e}" if math.isfinite(err) else "inf (no two long sticks: no period)"


def matched_accuracy(multi_hour_s: float) -> None:
    case = load_case("case4")
    w_rt, w_b = _reference(case)
    ref = {"w_rt": w_rt, "w_b": w_b, "figures": _figures(w_rt, w_b)}
    f = ref["figures"]
    print(f"  reference figures: stick fraction {f[0]:.4f}, peak bit speed {f[1] * 9.5493:.1f} "
          f"rpm, period {f[2]:.3f} s, mean table speed {f[3] * 9.5493:.2f} rpm")
    res = simulate(case, model="multi_section", table_torque_nm=TORQUE_NM,
                   duration_s=ACCURACY_S, dt_s=1e-3)
    target, rms = _errors(res.table_speed_rad_s, res.bit_speed_rad_s, ref)
    print(f"  multi_section, default spacing, dt 1 ms: figure error {target:.2e} (RMS "
          f"{rms:.2e}), {multi_hour_s:.2f} s per hour")
    upwind_speeds(case, CELLS[0], TORQUE_NM, 0.01, largest_step_s(case, CELLS[0]), 1)  # compile
    rows = []
    for n in CELLS:
        dt = largest_step_s(case, n)
        t0 = time.perf_counter()
        speeds = upwind_speeds(case, n, TORQUE_NM, ACCURACY_S, dt, int(round(1e-3 / dt)))
        cost = (time.perf_counter() - t0) * 3600.0 / ACCURACY_S
        err, rms = _errors(speeds[:, 0], speeds[:, 1], ref)
        stick = _figures(speeds[:, 0], speeds[:, 1])[0]
        rows.append((err, cost))
        print(f"  upwind, {n} cells, dt {dt * 1e3:.3f} ms: figure error {_text(err)} (stick "
              f"fraction {stick:.4f}; RMS {rms:.2e}), {cost:.1f} s per hour "
              f"({cost / multi_hour_s:.0f}x multi_section)")
    coarse = _figures(*_reference(case, CHAIN_LEVEL - 1))
    spread = float(np.nanmax(np.abs(coarse / ref["figures"] - 1.0)))
    print(f"  the reference's own uncertainty: the chain of half as many segments differs by "
          f"{spread:.2e} in the figures")
    print_matched_cost(CELLS, rows, target, multi_hour_s, 20.0, "figure error", _text)


def main() -> None:
    print(f"{'QUICK run (BENCH_QUICK=1): not figures; ' if QUICK else ''}"
          f"load average {os.getloadavg()[0]:.1f}")
    print("one hour at dt = 1 ms:")
    hour = one_hour()
    light_bit_hour()
    print(f"matched accuracy, {ACCURACY_S:g} s of case 4 from rest at 26 kN m (stick-slip):")
    matched_accuracy(hour)


if __name__ == "__main__":
    main()
