"""Timing helpers of ``bench_rig``: tick statistics against a timer's grid, round-trip
percentiles, the machine's floor (a plain sleep loop, no ROS) and the VM's CPU steal."""

from __future__ import annotations

import time

import numpy as np


def tick_stats(ticks_ns: np.ndarray, created_ns: int, rate_hz: float) -> dict:
    """Rate, lateness against each tick's own slot, missed slots and interval jitter.

    rcl timers keep a fixed grid from their creation (slot j at ``created + (j + 1) T``); a
    tick more than a period late makes the timer skip the slots already past. This replays
    that rule to find each tick's slot.
    """
    if len(ticks_ns) < 2:
        raise ValueError(f"tick statistics need at least 2 ticks, got {len(ticks_ns)}")
    period = int(round(1e9 / rate_hz))
    lateness = np.empty(len(ticks_ns), dtype=np.int64)
    slot, missed = created_ns + period, 0
    for k, t in enumerate(ticks_ns.tolist()):
        lateness[k] = t - slot
        slot += period
        if slot < t:
            skip = (t - slot - 1) // period + 1
            slot, missed = slot + skip * period, missed + skip
    interval = np.diff(ticks_ns)
    jitter = np.abs(interval - period)
    span = ticks_ns[-1] - ticks_ns[0]
    return {"ticks": len(ticks_ns), "rate_hz": (len(ticks_ns) - 1) / span * 1e9,
            "missed_slots": missed,
            "late_half": float(np.mean(lateness > period // 2)),
            "late_full": float(np.mean(lateness > period)),
            "lateness_p50_us": np.percentile(lateness, 50) / 1e3,
            "lateness_p99_us": np.percentile(lateness, 99) / 1e3,
            "jitter_p50_us": np.percentile(jitter, 50) / 1e3,
            "jitter_p99_us": np.percentile(jitter, 99) / 1e3,
            "interval_max_ms": interval.max() / 1e6,
            "lag_ms": (ticks_ns[-1] - created_ns - len(ticks_ns) * period) / 1e6}


def latency_stats(sent_ns: np.ndarray, received_ns: np.ndarray) -> dict:
    n = min(len(sent_ns), len(received_ns))
    rt = (received_ns[:n] - sent_ns[:n]) / 1e3
    return {"round_trips": n, "rt_p50_us": np.percentile(rt, 50),
            "rt_p99_us": np.percentile(rt, 99), "rt_max_us": rt.max()}


def sleep_loop(duration_s: float, rate_hz: float) -> dict:
    """The machine's floor, no ROS: a Python loop sleeping to each slot of a fixed grid and
    skipping the slots already past (the rcl timer rule). Tick times [ns, steady clock]."""
    period = int(round(1e9 / rate_hz))
    n = int(round(duration_s * rate_hz))
    ticks = np.zeros(n, dtype=np.int64)
    created = time.monotonic_ns()
    slot = created + period
    for k in range(n):
        wait = slot - time.monotonic_ns()
        if wait > 0:
            time.sleep(wait / 1e9)
        ticks[k] = now = time.monotonic_ns()
        slot += period
        if slot < now:
            slot += ((now - slot - 1) // period + 1) * period
    return {"ticks_ns": ticks, "created_ns": created}


def cpu_steal() -> tuple[int, int]:
    """(steal, total) jiffies of all CPUs from /proc/stat: the time the VM's host ran something
    else while this machine wanted to run."""
    with open("/proc/stat") as f:
        fields = [int(x) for x in f.readline().split()[1:]]
    return fields[7], sum(fields[:8])
