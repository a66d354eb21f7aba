"""Speed of the physics core: steps per second, a one-hour deep run, and scipy's solve_ivp.

``python -m benchmarks core`` (or ``make bench``). Figures are medians of repeats measured in
this run; the machines are shared, so compare the ratios rather than the absolute times.

* numba compile time (a fresh cache in a subprocess) apart from the cached start-up;
* steady-state steps per second of each model (the compiled ``simulate()`` loop), and the
  cost of one ``Plant.step`` call from Python (what the live simulator node pays);
* one hour of case 3 (5700 m) with the D-L model at dt = 1 ms (target: under 1 s);
* the lumped model against ``solve_ivp`` (RK45, rtol 1e-6) at matched accuracy, both errors
  measured against an independent fine reference (DOP853, rtol 1e-12, stick/slip switches
  located as events): a smooth frictionless spin-up, and the stick-slip run of the paper.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from drill_twin.units import RPM_PER_RAD_S as RPM

REPEATS = 5


def _median_time(fn, repeats=REPEATS):
    """Median wall time of ``fn()``; short calls get more repeats (the machine is noisy)."""
    times = []
    while len(times) < repeats:
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
        if len(times) == 1 and times[0] < 0.05:
            repeats = max(repeats, 15)
    return statistics.median(times)


def _machine() -> str:
    model = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            model = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    import numba

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    load = ", load average {:.1f}".format(os.getloadavg()[0]) if hasattr(os, "getloadavg") else ""
    return (f"{time.strftime('%Y-%m-%d %H:%M %Z')}, {cores} cores, {model}{load}, "
            f"numpy {np.__version__}, numba {numba.__version__}")


_COMPILE_PROBE = """
import json, time
t0 = time.perf_counter()
from drill_twin.physics import Plant, load_case, simulate
out = {"import_s": time.perf_counter() - t0}
case = load_case("case2")
for model in ("lumped", "distributed"):
    t0 = time.perf_counter()
    simulate(case, model=model, table_torque_nm=9250.0, duration_s=0.01)
    out[model + "_first_simulate_s"] = time.perf_counter() - t0
t0 = time.perf_counter()
Plant(case, "distributed", 1e-3).step(9250.0)
out["first_plant_step_s"] = time.perf_counter() - t0
print(json.dumps(out))
"""


def compile_times() -> None:
    """First-call times in fresh interpreters: with an empty numba cache, then with it warm."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("fresh cache (compiles)", "warm cache (loads)"):
            text = subprocess.run([sys.executable, "-c", _COMPILE_PROBE], env=env, check=True,
                                  capture_output=True, text=True).stdout
            r = json.loads(text.strip().splitlines()[-1])
            print(f"  {label:24s} import {r['import_s']:.2f} s, first simulate() "
                  f"{r['lumped_first_simulate_s']:.2f} s (both models compiled), "
                  f"then D-L {r['distributed_first_simulate_s']:.3f} s, "
                  f"first Plant.step {r['first_plant_step_s']:.2f} s")


def steps_per_second() -> None:
    from drill_twin.physics import Plant, load_case, simulate

    case = load_case("case2")
    n = 600_000
    for model in ("lumped", "distributed"):
        simulate(case, model=model, table_torque_nm=9250.0, duration_s=1.0)   # warm
        t = _median_time(lambda: simulate(case, model=model, table_torque_nm=9250.0,
                                          duration_s=n * 1e-3, dt_s=1e-3, output_dt_s=0.1))
        plant = Plant(case, model, 1e-3)
        calls = 20_000
        per_call = _median_time(lambda: [plant.step(9250.0) for _ in range(calls)]) / calls
        print(f"  {model:11s} simulate(): {n / t / 1e6:5.2f} M steps/s ({t / n * 1e9:5.0f} ns/step, "
              f"case 2 stick-slip, 1 ms); Plant.step() from Python: {per_call * 1e6:4.2f} us/call")


def one_hour_case3() -> None:
    from drill_twin.physics import load_case, simulate

    case = load_case("case3")
    simulate(case, model="distributed", table_torque_nm=10000.0, duration_s=1.0)
    holder = {}

    def run():
        holder["res"] = simulate(case, model="distributed", table_torque_nm=10000.0,
                                 duration_s=3600.0, dt_s=1e-3, output_dt_s=0.1)

    t = _median_time(run, repeats=3)
    res = holder["res"]
    print(f"  3.6 M steps (tau = {case.wave_travel_time_s:.3f} s, ring of "
          f"{int(case.wave_travel_time_s / 1e-3) + 2} samples x 2): {t:.2f} s "
          f"(target < 1 s: {'met' if t < 1.0 else 'MISSED'}); {len(res)} rows kept, "
          f"{res.nbytes / 1e6:.1f} MB; regime {res.summary().regime}")


# --- the lumped model written for scipy ----------------------------------------------------

def _lumped_constants(case):
    return (case.drive_inertia_kg_m2, case.lumped_bit_inertia_kg_m2, case.pipe_stiffness_nm_rad,
            case.drive_damping_nm_s_rad, case.pipe_damping_nm_s_rad, case.bha_damping_nm_s_rad,
            case.static_friction_torque_nm, case.coulomb_friction_torque_nm,
            case.friction_decay_s_rad)


def _lumped_rhs(case, torque_nm, mode=None, band_rad_s=None):
    """Eqs 1-2 as a plain-Python RHS. ``mode``: 0 stuck, +-1 sliding (event-located use);
    ``band_rad_s``: instead a Karnopp zero-speed band, as a variable-step solver uses it."""
    j_ms, j_ds, k, c_ms, c_dp, c_eb, t_sb, t_cb, gamma = _lumped_constants(case)

    def rhs(t, y):
        w_rt, w_b, phi = y
        pipe = k * phi + c_dp * (w_rt - w_b)
        t_ab = pipe - c_eb * w_b
        if band_rad_s is not None and abs(w_b) < band_rad_s:
            dw_b = 0.0 if abs(t_ab) <= t_sb else (t_ab - math.copysign(t_sb, t_ab)) / j_ds
        elif mode == 0:
            dw_b = 0.0
        else:
            s = mode if mode is not None else math.copysign(1.0, w_b)
            dw_b = (t_ab - s * (t_cb + (t_sb - t_cb) * math.exp(-gamma * abs(w_b)))) / j_ds
        return [(torque_nm - c_ms * w_rt - pipe) / j_ms, dw_b, w_rt - w_b]

    return rhs


def _reference(case, torque_nm, duration_s, t_eval):
    """Fine reference: DOP853 at rtol 1e-12 between located stick/slip switches."""
    from scipy.integrate import solve_ivp

    j_ms, j_ds, k, c_ms, c_dp, c_eb, t_sb, *_ = _lumped_constants(case)
    y, t0, mode = np.zeros(3), 0.0, 0
    out = np.empty((3, t_eval.size))
    while t0 < duration_s:
        if mode == 0:
            def event(t, y):
                return abs(k * y[2] + c_dp * y[0]) - t_sb
        else:
            def event(t, y):
                return y[1]
        event.terminal, event.direction = True, (1 if mode == 0 else -mode)
        sel = (t_eval >= t0) & (t_eval <= duration_s)
        sol = solve_ivp(_lumped_rhs(case, torque_nm, mode=mode), (t0, duration_s), y,
                        method="DOP853", rtol=1e-12, atol=1e-12, events=event, dense_output=True)
        t_end = sol.t[-1]
        inside = sel & (t_eval <= t_end)
        out[:, inside] = sol.sol(t_eval[inside])
        if mode == 0:
            out[1, inside] = 0.0
        y, t0 = sol.y[:, -1].copy(), t_end
        if sol.status != 1:
            break
        t_ab = k * y[2] + c_dp * y[0]
        if mode != 0:
            y[1] = 0.0
            mode = 0 if abs(t_ab) <= t_sb else int(math.copysign(1, t_ab))
        else:
            mode = int(math.copysign(1, t_ab))
    return out


def _rk45(case, torque_nm, duration_s, t_eval, band_rad_s=None):
    from scipy.integrate import solve_ivp

    rhs = _lumped_rhs(case, torque_nm, band_rad_s=band_rad_s)
    sol = solve_ivp(rhs, (0.0, duration_s), [0.0, 0.0, 0.0], method="RK45", rtol=1e-6,
                    t_eval=t_eval)
    return sol.y, sol.nfev


def vs_solve_ivp_smooth() -> None:
    """Frictionless (W_ob = 0) damped spin-up from rest, 60 s: a smooth ODE for both."""
    from drill_twin.case import load_case
    from drill_twin.physics import simulate

    case, torque, duration = load_case("case2").with_changes(weight_on_bit_n=0.0), 9250.0, 60.0
    t_eval = np.arange(0.0, duration + 1e-9, 0.01)
    ref = _reference(case, torque, duration, t_eval)
    scale = np.abs(ref[:2]).max()

    def error(w_rt, w_b):
        return max(np.abs(w_rt - ref[0]).max(), np.abs(w_b - ref[1]).max()) / scale

    (y, nfev) = _rk45(case, torque, duration, t_eval)
    t_ivp = _median_time(lambda: _rk45(case, torque, duration, t_eval))
    e_ivp = error(y[0], y[1])
    print(f"  smooth: solve_ivp RK45 rtol 1e-6: {t_ivp * 1e3:7.2f} ms ({nfev} RHS calls), "
          f"max speed error {e_ivp:.1e} of the peak")
    best = None
    for dt in (1e-3, 2e-3, 2.5e-3, 5e-3, 1e-2):
        def ours():
            return simulate(case, model="lumped", table_torque_nm=torque, duration_s=duration,
                            dt_s=dt, output_dt_s=0.01)
        res = ours()
        e = error(res.table_speed_rad_s, res.bit_speed_rad_s)
        t = _median_time(ours)
        print(f"          lumped Heun dt = {dt * 1e3:4.1f} ms: {t * 1e3:7.2f} ms, error {e:.1e}, "
              f"{t_ivp / t:5.1f}x faster")
        if e <= e_ivp:
            best = (dt, t)
    if best:
        print(f"          at matched accuracy (largest dt with error <= RK45's, {best[0] * 1e3:.1f} "
              f"ms): {t_ivp / best[1]:.1f}x faster (target 50x: "
              f"{'met' if t_ivp / best[1] >= 50 else 'MISSED'})")


def vs_solve_ivp_stick_slip() -> None:
    """Case 2 at 9250 N m (stick-slip, 50 rpm), 60 s: the paper's experiment."""
    from drill_twin.case import load_case
    from drill_twin.metrics import summarize
    from drill_twin.physics import simulate

    case, torque, duration = load_case("case2"), 9250.0, 60.0
    t_eval = np.arange(0.0, duration + 1e-9, 1e-3)
    ref = summarize(t_eval, *_reference(case, torque, duration, t_eval)[:2])

    def errors(s):
        return (abs(s.stick_fraction / ref.stick_fraction - 1),
                abs(s.bit_speed_max_rad_s / ref.bit_speed_max_rad_s - 1))

    print(f"  stick-slip reference (events located): stick fraction {ref.stick_fraction:.4f}, "
          f"peak bit speed {ref.bit_speed_max_rad_s * RPM:.2f} rpm")
    timings = {}
    for band in (1.0e-6 / RPM, 1e-4, 1e-3):
        repeats = 1 if band < 1e-6 else 3
        y, nfev = _rk45(case, torque, duration, t_eval, band_rad_s=band)
        t = _median_time(lambda: _rk45(case, torque, duration, t_eval, band_rad_s=band), repeats)
        e_sf, e_pk = errors(summarize(t_eval, y[0], y[1]))
        timings[band] = (t, e_sf, e_pk)
        print(f"          RK45 rtol 1e-6, Karnopp band {band:.1e} rad/s: {t:7.3f} s "
              f"({nfev} RHS calls), stick-fraction error {e_sf:.1e}, peak error {e_pk:.1e}")
    loose_t, loose_sf, loose_pk = timings[1e-4]
    matched = None
    for dt in (1e-3, 5e-3, 1e-2):
        def ours():
            return simulate(case, model="lumped", table_torque_nm=torque, duration_s=duration,
                            dt_s=dt)
        res = ours()
        e_sf, e_pk = errors(summarize(res.time_s, res.table_speed_rad_s, res.bit_speed_rad_s))
        t = _median_time(ours)
        ratios = ", ".join(f"{v[0] / t:.0f}x vs band {b:.0e}" for b, v in timings.items())
        print(f"          lumped Heun dt = {dt * 1e3:2.0f} ms: {t * 1e3:6.2f} ms, stick-fraction "
              f"error {e_sf:.1e}, peak error {e_pk:.1e}: {ratios}")
        if e_sf <= loose_sf and e_pk <= loose_pk:
            matched = (dt, t)
    if matched:
        print(f"          at matched accuracy with the 1e-4 band (largest dt with both errors no "
              f"larger, "
              f"{matched[0] * 1e3:.0f} ms): {loose_t / matched[1]:.0f}x faster; with the paper's "
              f"band (1e-6 rpm), {timings[1.0e-6 / RPM][0] / matched[1]:.0f}x")


def main() -> None:
    print(f"machine: {_machine()}")
    print("numba compile (subprocess):")
    compile_times()
    print("steady state:")
    steps_per_second()
    print("one hour of case 3, distributed-lumped, dt = 1 ms, output every 0.1 s:")
    one_hour_case3()
    print("lumped model vs scipy.integrate.solve_ivp:")
    vs_solve_ivp_smooth()
    vs_solve_ivp_stick_slip()


if __name__ == "__main__":
    main()
