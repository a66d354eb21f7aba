"""The observer and the calibration: live-input cost and identify on a long run.

``python -m benchmarks observer`` (or ``make bench``); ``python -m benchmarks.bench_observer
--identify-s 60`` for a short run. Figures are medians measured in this run, beside a
baseline measured in the same run (the machine is shared and noisy: compare the ratios).

* the streaming :class:`~drill_twin.observer.BitObserver` at 1 kHz: its per-sample cost
  against the 1 ms a sample leaves, and against a bare Python loop over the same samples
  that only adds two numbers (what any per-sample Python consumer pays); the batch
  :func:`~drill_twin.observer.estimate_bit` for scale; for case 2's D-L pipe (one section)
  and for case 4's multi_section string (48 sections: its sub-lines and nodes at 1 ms);
* ``identify`` on a 10-minute 1 kHz case-2 stick-slip run with sensor noise (0.05 rad/s,
  50 N m), five keys (mu_sb, mu_cb, gamma_b, C_eb, C_ms; the table torque recorded) from a
  start 10-20 % off (target: 30 s), against one ``simulate()`` of the same run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

KEYS = ("static_friction_coefficient", "coulomb_friction_coefficient", "friction_decay_s_rad",
        "bha_damping_nm_s_rad", "drive_damping_nm_s_rad")
TRUTH = (0.8, 0.5, 0.9, 50.0, 425.0)


def _median(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def bench_stream(case, res, model="distributed", repeats=5):
    from drill_twin.observer import BitObserver, estimate_bit, line_for_case

    line = line_for_case(case, model)
    samples = list(zip(res.time_s.tolist(), res.table_speed_rad_s.tolist(),
                       res.surface_torque_nm.tolist()))
    n = len(samples)

    def stream():
        obs = BitObserver(line, 1e-3)
        push = obs.push
        for t, w, torque in samples:
            push(t, w, torque)

    def bare():
        acc = 0.0
        for t, w, torque in samples:
            acc = w + torque
        return acc

    per = _median(stream, repeats) / n
    base = _median(bare, repeats) / n
    batch = _median(lambda: estimate_bit(line, res.time_s, res.table_speed_rad_s,
                                         res.surface_torque_nm, 1e-3), repeats) / n
    print(f"streaming observer, {model} model, {n} samples of {case.case_name} at 1 kHz "
          f"({len(line.sections)} line sections, tau = {line.travel_time_s:.3f} s, "
          f"{2 * line.travel_time_s / 1e-3:.0f} samples of history):")
    print(f"  BitObserver.push: {per * 1e6:.2f} us per sample = {100 * per / 1e-3:.2f} % of "
          f"the 1 ms budget (one core at 1 kHz)")
    print(f"  baseline, a bare Python loop over the same samples: {base * 1e6:.3f} us per "
          f"sample (push costs {per / base:.0f}x that)")
    print(f"  batch estimate_bit: {batch * 1e9:.1f} ns per sample")
    return per


def _noisy_run(res, seed=1):
    from drill_twin.observer.runs import SurfaceRun

    rng = np.random.default_rng(seed)
    n = res.time_s.size
    return SurfaceRun(res.time_s, res.table_speed_rad_s + rng.normal(0, 0.05, n),
                      res.surface_torque_nm + rng.normal(0, 50.0, n), 1e-3, "synthetic",
                      {"table_torque_nm": res.table_torque_nm + rng.normal(0, 50.0, n)})


def bench_identify(case, duration_s):
    from drill_twin.calibration import identify
    from drill_twin.physics import simulate

    def sim():
        return simulate(case, "distributed", table_torque_nm=9250.0, duration_s=duration_s,
                        dt_s=1e-3)

    res = sim()
    t_sim = _median(sim, 3)
    run = _noisy_run(res)
    start = case.with_changes(static_friction_coefficient=0.72,
                              coulomb_friction_coefficient=0.55, friction_decay_s_rad=1.0,
                              bha_damping_nm_s_rad=60.0, drive_damping_nm_s_rad=380.0)
    t0 = time.perf_counter()
    fit = identify(start, "distributed", run, KEYS)
    elapsed = time.perf_counter() - t0
    if duration_s >= 600.0:
        target = "target 30 s: " + ("met" if elapsed <= 30.0 else "MISSED")
    else:
        target = "a short run: the 30 s target is for 10 minutes"
    print(f"identify, {duration_s:g} s case-2 stick-slip run at 1 kHz ({len(run)} samples), "
          f"noise 0.05 rad/s and 50 N m, {len(KEYS)} keys from a start 10-20 % off:")
    print(f"  {elapsed:.1f} s ({fit.evaluations} replays; {target})")
    print(f"  baseline, one simulate() of the same run: {t_sim:.2f} s "
          f"(identify = {elapsed / t_sim:.0f} simulate() runs)")
    for k, truth in zip(fit.keys, TRUTH):
        shown = (f"{k.value:.5g} +- {k.half_width_95:.2g} (truth {truth:g}, error "
                 f"{k.value - truth:+.3g})") if k.determined else f"not determined: {k.reason}"
        print(f"  {k.name}: {shown}")
    print("  RMS residual: " + ", ".join(f"{g} {v:.1f} N m" for g, v in fit.rms.items()))


def main(argv=()) -> int:
    parser = argparse.ArgumentParser(prog="bench_observer")
    parser.add_argument("--identify-s", type=float,
                        default=float(os.environ.get("DRILL_TWIN_BENCH_IDENTIFY_S", 600.0)),
                        help="length of the identify run [s] (default 600: the target's)")
    parser.add_argument("--stream-s", type=float, default=60.0,
                        help="samples for the streaming figure [s of 1 kHz input]")
    args = parser.parse_args(list(argv))
    from drill_twin.case import load_case
    from drill_twin.physics import simulate

    case = load_case("case2")
    res = simulate(case, "distributed", table_torque_nm=9250.0, duration_s=args.stream_s,
                   dt_s=1e-3)
    one = bench_stream(case, res)
    case4 = load_case("case4")
    res4 = simulate(case4, "multi_section", table_torque_nm=26000.0,
                    duration_s=args.stream_s, dt_s=1e-3)
    many = bench_stream(case4, res4, "multi_section")
    print(f"  the multi_section line costs {many / one:.0f}x the distributed one per sample "
          f"(one ring per line section)")
    bench_identify(case, args.identify_s)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
