"""The ROS 2 rig's speed: real-time mode at 1 kHz and lockstep throughput.

``python -m benchmarks bench_rig`` (``make bench``); for development ``python -m
benchmarks.bench_rig --realtime-s 10 --runs 3`` (or ``DRILL_TWIN_BENCH_RIG_S=10``). The real
node classes run in this process on one executor (:func:`drill_twin.rig.inprocess.run_inprocess`,
the ``node_hook`` wraps the simulator's state publish and command callback to time them),
each figure beside a bare rclpy baseline (:mod:`benchmarks._rig_bare`) measured in the same
run on the same executor, since the machine is shared.

* real time (case 2, PI at 50 rpm, ``publish_rate_hz`` 1000, dt 1 ms, one physics step per
  tick): achieved tick rate; each tick's lateness against its own slot on the timer's grid
  (rcl timers keep slot j at ``created + (j + 1) T`` and skip the slots already past after a
  tick more than T late; those are the **missed slots**); a tick is **late** if it starts
  more than T/2 after its slot (also given: more than T); jitter = ``|interval - T|`` between
  consecutive tick starts, p50/p99; how far sim time is behind wall time at the end; round
  trip = the simulator's ``write_state`` call for state j -> its command callback
  entered for the j-th command (the controller answers each state once, in order; checked),
  p50/p99; CPU of this process (all nodes) from the start to the last state; the VM's CPU
  steal meanwhile. Baselines: a bare 1 kHz timer pinging an echo node (same executor, same
  QoS), and the machine's floor, a plain Python sleep loop on the same grid rule
  (:mod:`benchmarks._rig_timing`). All three in four cells (:mod:`benchmarks._rig_rt`):
  normal priority and ``--rt-priority N`` (SCHED_FIFO for the executor thread and the
  middleware threads it starts, memory locked: ``RigConfig.rt_priority``), each quiet and
  under a CPU load on every core (busy processes at normal priority, started and stopped
  here), against the targets with ``--rt-priority`` under load: < 0.5 % late ticks and a
  round trip p99 < 1 ms. The other executor: quiet, normal priority.
* lockstep (control at 100 Hz, dt 1 ms, so 10 physics steps per closed-loop step): closed-loop
  steps per second from the simulator's start to the last answered state, median of several
  runs (and whether the runs are bit-identical), and the start-up (nodes built and matched)
  apart. Baseline: event-driven bare ping-pong round trips per second. Then ``drill-twin rig
  --duration 10`` in fresh processes, as a user sees it (compiled physics loaded at start).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

from benchmarks._rig_timing import cpu_steal, latency_stats, tick_stats

from drill_twin.live.domains import reserve_domain_id  # noqa: E402  (before rclpy)

if "ROS_DOMAIN_ID" not in os.environ:       # not the tests' 1..101; held until exit
    _DOMAIN = reserve_domain_id(120, 219)
    os.environ["ROS_DOMAIN_ID"] = str(_DOMAIN.domain_id)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

RATE_HZ = 1000.0
EXECUTORS = ("events", "single")


def _rig_config(**kw):
    from drill_twin.rig import RigConfig

    return RigConfig(case="case2", model="distributed", controller="pi", setpoint_rpm=50.0,
                     dt_s=1e-3, **kw)


def rig_realtime(duration_s: float, executor: str, rt_priority: int | None = None) -> dict:
    """The rig in real-time mode at 1 kHz; tick and round-trip figures. ``rt_priority``:
    ``RigConfig.rt_priority`` (what ``drill-twin rig --rt-priority`` sets)."""
    from drill_twin.rig.inprocess import run_inprocess

    cfg = _rig_config(clock="realtime", publish_rate_hz=RATE_HZ, duration_s=duration_s,
                      executor=executor, rt_priority=rt_priority)
    n = cfg.expected_states + 10
    sent, received = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    seen = {"sent": 0, "received": 0}
    nodes, created, cpu = {}, [], []

    def hook(sim, ctl, monitor, _executor):
        sim.enable_timing(n)
        start, publish, on_command = sim.start, sim.write_state, sim.command_sub.callback

        def timed_start():                  # the tick timer is created at its end
            start()
            created.append(time.monotonic_ns())
            cpu.append(time.process_time())

        def timed_publish(msg):
            sent[seen["sent"]] = time.monotonic_ns()
            seen["sent"] += 1
            publish(msg)

        def timed_command(msg):
            received[seen["received"]] = time.monotonic_ns()
            seen["received"] += 1
            on_command(msg)

        sim.start = timed_start
        monitor.done.add_done_callback(lambda _f: cpu.append(time.process_time()))
        sim.write_state, sim.command_sub.callback = timed_publish, timed_command
        nodes.update(sim=sim, ctl=ctl)

    res = run_inprocess(cfg, node_hook=hook)
    sim, ctl = nodes["sim"], nodes["ctl"]
    if ctl.bad_states or ctl.updates < seen["received"]:
        raise RuntimeError(f"commands do not pair with states: {ctl.updates} updates, "
                           f"{ctl.bad_states} bad states, {seen['received']} commands")
    out = tick_stats(sim.tick_wall_ns[:sim.tick], created[0], RATE_HZ)
    out.update(latency_stats(sent[:seen["sent"]], received[:seen["received"]]))
    out["states"], out["counts"] = len(res.time_s), res.counts
    out["cpu"] = (cpu[1] - cpu[0]) / res.wall_time_s     # this process, start to last state
    return out


def _sleep_loop(duration_s: float, rt_priority: int | None = None) -> dict:
    from benchmarks._rig_timing import sleep_loop
    from drill_twin.live.rt_priority import rt_priority as scheduled

    with scheduled(rt_priority, warn=_quiet):
        r = sleep_loop(duration_s, RATE_HZ)
    return tick_stats(r["ticks_ns"], r["created_ns"], RATE_HZ)


def bare_realtime(duration_s: float, executor: str, rt_priority: int | None = None) -> dict:
    """The bare timer + echo; with ``rt_priority`` set before its context exists (its
    middleware threads inherit it, as in the rig)."""
    from benchmarks._rig_bare import bare_realtime as run
    from drill_twin.live.rt_priority import rt_priority as scheduled

    with scheduled(rt_priority, warn=_quiet):
        r = run(duration_s, RATE_HZ, executor)
    return {**tick_stats(r["ticks_ns"], r["created_ns"], RATE_HZ),
            **latency_stats(r["sent_ns"], r["received_ns"]), "cpu": r["cpu"]}


def _quiet(line: str) -> None:
    if "refused" in line or "not locked" in line:
        print(f"  {line}")


def rig_lockstep(duration_s: float, executor: str) -> dict:
    """One lockstep run at 100 Hz control; steps/s and the arrays (for the identity check)."""
    from drill_twin.rig.inprocess import run_inprocess

    cfg = _rig_config(clock="lockstep", publish_rate_hz=100.0, duration_s=duration_s,
                      executor=executor)
    t0 = time.perf_counter()
    res = run_inprocess(cfg)
    total = time.perf_counter() - t0
    arrays = np.concatenate([res.time_s, res.table_speed_rad_s, res.bit_speed_rad_s,
                             res.surface_torque_nm, res.bit_torque_nm, res.motor_torque_cmd_nm])
    return {"steps_s": res.steps / res.wall_time_s, "steps": res.steps,
            "startup_s": total - res.wall_time_s, "arrays": arrays}


def cli_cold(duration_s: float) -> float:
    """``drill-twin rig --duration S`` in a fresh process: the steps/s it reports."""
    import re
    import subprocess

    out = subprocess.run([sys.executable, "-c", "import sys; from drill_twin.cli.main import "
                          "main; sys.exit(main())", "rig", "--duration", f"{duration_s:g}",
                          "--quiet"], capture_output=True, text=True, check=True).stdout
    return float(re.search(r"\((\d+) steps/s\)", out).group(1))


def _print_realtime(title: str, r: dict) -> None:
    print(f"  {title}: {r['ticks']} ticks at {r['rate_hz']:.1f} Hz ({r['missed_slots']} grid "
          f"slots missed), late > T/2 {100 * r['late_half']:.3f} %, > T "
          f"{100 * r['late_full']:.3f} %, lateness p50/p99 {r['lateness_p50_us']:.0f}/"
          f"{r['lateness_p99_us']:.0f} us, jitter p50/p99 {r['jitter_p50_us']:.1f}/"
          f"{r['jitter_p99_us']:.0f} us, longest interval {r['interval_max_ms']:.1f} ms, "
          f"behind wall time at the end {r['lag_ms']:.0f} ms")
    print(f"  {'':{len(title)}}  round trip p50/p99 {r['rt_p50_us']:.0f}/{r['rt_p99_us']:.0f} "
          f"us, max {r['rt_max_us'] / 1e3:.1f} ms ({r['round_trips']} pairs); CPU "
          f"{100 * r['cpu']:.0f} % of one core")


def _ratio_line(rig: dict, bare: dict) -> str:
    return (f"  rig / bare: round trip p50 {rig['rt_p50_us'] / bare['rt_p50_us']:.1f}x, p99 "
            f"{rig['rt_p99_us'] / bare['rt_p99_us']:.1f}x; jitter p99 "
            f"{rig['jitter_p99_us'] / max(bare['jitter_p99_us'], 1e-9):.1f}x")


def _machine() -> str:
    import platform

    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    return (f"{time.strftime('%Y-%m-%d %H:%M %Z')}, {platform.platform()}, "
            f"{len(os.sched_getaffinity(0))} cores, load average {load}, "
            f"ROS_DOMAIN_ID {os.environ['ROS_DOMAIN_ID']}")


def main(argv=()) -> int:
    default_s = float(os.environ.get("DRILL_TWIN_BENCH_RIG_S", 60.0))
    parser = argparse.ArgumentParser(prog="bench_rig", description=__doc__.split("\n")[0])
    parser.add_argument("--realtime-s", type=float, default=default_s, metavar="S",
                        help="real-time run length with the default executor (issue: 60; "
                        "0 skips the real-time part)")
    parser.add_argument("--side-s", type=float, default=min(20.0, default_s), metavar="S",
                        help="real-time run length of the other executor (0 skips it)")
    parser.add_argument("--lockstep-s", type=float, default=60.0, metavar="S",
                        help="simulated length of each lockstep run")
    parser.add_argument("--runs", type=int, default=5, help="lockstep runs per executor")
    parser.add_argument("--rt-priority", type=int, default=80, metavar="N",
                        help="SCHED_FIFO priority of the real-time matrix (normal / N x quiet "
                        "/ CPU load on every core); 0 skips the matrix")
    args = parser.parse_args(list(argv))
    from drill_twin.ros.spin import DEFAULT_EXECUTOR

    print(f"machine: {_machine()}")
    order = sorted(EXECUTORS, key=lambda e: e != DEFAULT_EXECUTOR)
    floor_s, realtime = realtime_runs(args.realtime_s, args.side_s, DEFAULT_EXECUTOR)
    if realtime:
        _realtime(args, realtime, floor_s)
    print(f"lockstep, 100 Hz control, dt 1 ms ({args.lockstep_s:g} s simulated per run, "
          f"{args.runs} runs, each after its bare ping-pong; medians):")
    for executor in order:
        bares, runs = [], []
        for _ in range(args.runs):
            bares.append(bare_pingpong(executor))
            runs.append(rig_lockstep(args.lockstep_s, executor))
        steps, bare = (statistics.median(x) for x in ([r["steps_s"] for r in runs], bares))
        ratio = statistics.median(r["steps_s"] / b for r, b in zip(runs, bares))
        same = all(np.array_equal(r["arrays"], runs[0]["arrays"]) for r in runs)
        each = ", ".join(f"{r['steps_s']:.0f}" for r in runs)
        startup = statistics.median(r["startup_s"] for r in runs)
        print(f"  {executor:6s}: rig {steps:6.0f} closed-loop steps/s (runs {each}; "
              f"{runs[0]['steps']} steps, bit-identical: {same}), start-up {startup:.2f} s; "
              f"bare ping-pong {bare:6.0f} round trips/s; rig / bare {ratio:.2f}")
    cold = [cli_cold(10.0) for _ in range(3)]
    print(f"  fresh process, drill-twin rig --duration 10 (lockstep, default executor): median "
          f"{statistics.median(cold):.0f} steps/s reported (runs "
          f"{', '.join(f'{c:.0f}' for c in cold)})")
    return 0


def _realtime(args, runs, base_s: float) -> None:
    """Real time at 1 kHz: the matrix (priority x load) for the default executor, then the
    other executor at normal priority, quiet; ``runs`` and ``base_s`` from
    :func:`realtime_runs`."""
    from benchmarks._rig_rt import CpuLoad, matrix, print_matrix

    (default, _), side = runs[0], runs[1:]
    print(f"real time, 1 kHz, case 2 D-L, PI at 50 rpm (late: a tick starting > T/2 after "
          f"its slot on the timer's grid, T = 1 ms); {default} executor; rig {args.realtime_s:g}"
          f" s, baselines {base_s:g} s per cell:")
    measures = {"sleep loop": lambda prio: _sleep_loop(base_s, prio),
                "bare timer + echo": lambda prio: bare_realtime(base_s, default, prio),
                "rig": lambda prio: rig_realtime(args.realtime_s, default, prio)}
    if args.rt_priority > 0:
        steal0 = cpu_steal()
        cells = matrix(measures, args.rt_priority)
        steal1 = cpu_steal()
        print_matrix(cells, args.rt_priority, CpuLoad().n)
        print(f"  CPU steal (VM host) over the matrix "
              f"{100 * (steal1[0] - steal0[0]) / max(1, steal1[1] - steal0[1]):.1f} %")
        bare, rig = (cells[("quiet", None)][k] for k in ("bare timer + echo", "rig"))
    else:
        bare, rig = (measures[k](None) for k in ("bare timer + echo", "rig"))
    print(f" {default} executor, quiet, normal priority, in detail:")
    _print_realtime("bare timer + echo", bare)
    _print_realtime("rig", rig)
    print(_ratio_line(rig, bare))
    for executor, side_s in side:
        print(f" {executor} executor, {side_s:g} s, quiet, normal priority:")
        bare = bare_realtime(side_s, executor)
        _print_realtime("bare timer + echo", bare)
        rig = rig_realtime(side_s, executor)
        _print_realtime("rig", rig)
        print(_ratio_line(rig, bare))


def realtime_runs(realtime_s: float, side_s: float, default: str):
    """(floor length [s], [(executor, run length [s]), ...]) of the real-time part: the
    default executor for ``realtime_s``, the other for ``side_s`` (0 skips a run; 0 for
    ``realtime_s`` skips the part), the sleep-loop floor as long as the shortest run."""
    if realtime_s <= 0:
        return 0.0, []
    runs = [(e, realtime_s if e == default else side_s)
            for e in sorted(EXECUTORS, key=lambda e: e != default)]
    runs = [(e, s) for e, s in runs if s > 0]
    return min(s for _, s in runs), runs


def bare_pingpong(executor: str) -> float:
    """Round trips/s over about 1 s of ping-pong (the SingleThreadedExecutor is ~15x slower)."""
    from benchmarks._rig_bare import bare_pingpong as run

    return run(50_000 if executor == "events" else 3_000, executor)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
