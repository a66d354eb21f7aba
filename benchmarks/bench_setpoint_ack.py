"""A ramped set-point on the rig with its nodes in their own processes: the rig's Fast DDS
profile (drill_twin/live/fastdds.py: a reliable reader acknowledges at once) against Fast DDS's
defaults (a reader answers a heartbeat after 5 ms), in the same run.

The lockstep simulator waits, before each state that a new set-point applies to, until every
reader of the set-point has acknowledged it; during a ramp that is every control period. The
scenario: case 2, the stiff PI, 30 s at 100 Hz with a 20 s ramp from 150 to 30 rpm (the
standard battery's ``setpoint_ramp_down``, shortened), ``drill-twin rig --scenario FILE
--processes`` in a fresh process. The baseline points ``FASTRTPS_DEFAULT_PROFILES_FILE`` at a
profile file that sets nothing (Fast DDS's defaults; the rig keeps a profile the environment
names). The two runs must print the same figures (the same trajectory).

Medians of ``BENCH_REPEATS`` (default 3) rounds, alternating; wall time (the waits are not
CPU): the closed loop's own time as the rig reports it, and the whole process (start-up
of the node processes included). ``python -m benchmarks bench_setpoint_ack``.
"""

from __future__ import annotations

import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPEATS = int(os.environ.get("BENCH_REPEATS", "3"))
SCENARIO = """name: ramp_30s
description: a 20 s set-point ramp from 150 to 30 rpm, case 2
case: case2
model: distributed
duration_s: 30.0
speed_setpoint_rpm: 150.0
controller: {law: pi, control_period_s: 0.01}
events:
  - {at_s: 5.0, ramp: {speed_setpoint_rpm: 30.0}, over_s: 20.0}
"""
EMPTY_PROFILE = ('<?xml version="1.0" encoding="UTF-8" ?>\n'
                 '<dds xmlns="http://www.eprosima.com"><profiles/></dds>\n')


def _run(scenario: Path, profile: Path | None) -> tuple[float, float, str]:
    """(the closed loop's own wall time, the process's, the run's figures)."""
    env = dict(os.environ)
    env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
    if profile is not None:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    argv = [sys.executable, "-m", "drill_twin.cli.main", "rig", "--scenario", str(scenario),
            "--processes", "--quiet"]
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    loop = re.search(r"closed-loop steps \(.*\) in (\d+\.\d+) s wall", proc.stdout)
    if proc.returncode != 0 or loop is None:
        raise RuntimeError(f"the rig failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    lines = proc.stdout.splitlines()     # the physics from the window on (the command
    start = next(i for i, line in enumerate(lines) if line.startswith("window:"))
    return float(loop.group(1)), wall, "\n".join(lines[start:])   # counts may differ by one


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        scenario, empty = Path(tmp) / "ramp_30s.yaml", Path(tmp) / "defaults.xml"
        scenario.write_text(SCENARIO)
        empty.write_text(EMPTY_PROFILE)
        print(f"load average {os.getloadavg()[0]:.1f} at the start; 3000 control periods, "
              f"2000 of them with a new set-point", flush=True)
        loops = {"rig profile": [], "Fast DDS defaults": []}
        walls = {name: [] for name in loops}
        figures = set()
        for _ in range(REPEATS):
            for name, profile in (("rig profile", None), ("Fast DDS defaults", empty)):
                loop, wall, text = _run(scenario, profile)
                loops[name].append(loop)
                walls[name].append(wall)
                figures.add(text)
        for name in loops:
            print(f"  {name:18s} the closed loop: median {statistics.median(loops[name]):6.2f} s"
                  f" ({', '.join(f'{v:.2f}' for v in loops[name])}); the process: "
                  f"{statistics.median(walls[name]):.2f} s")
        fast, slow = (statistics.median(loops[k]) for k in loops)
        print(f"  the profile: the loop {slow / fast:.1f}x faster; the same figures in every "
              f"run: {'yes' if len(figures) == 1 else 'NO'}; load average "
              f"{os.getloadavg()[0]:.1f} at the end")
