"""The cost of drilling ahead on the multi_section string, per control period.

The standard battery's hour of drilling ahead (``standard/drill_ahead_1h_case4``: case 4,
30 m/h, 5 Hz control, 18 000 periods) hands the plant a longer string every period
(``Plant.set_case``: the timeline's new case, its sub-line layout and parameter vector, the
incremental growth of the waves). This measures, on the scenario's own cases from t = 200 s:

* the timeline's change of a period (``Timeline.change``: the new case);
* ``Plant.set_case`` of that case (the model's drilling-ahead shortcut,
  drill_twin/physics/models/multi_section_drill.py) and, alternating with it, the general
  change (a copy of the plant whose contract has no ``grow``; each on cases of its own, so
  neither finds the other's layout cached); the general change's parts: the layout and
  parameters, the check;
* beside them, in the same run, the plant's own period: 200 steps of 1 ms (the kernel), the
  baseline: the case change costs that many periods of physics;
* the scenario's whole hour with the stiff PI through ``simulate`` (the offline evaluation
  of one law), its CPU time per period.

Medians of ``BENCH_REPEATS`` (default 5) rounds of 400 periods, CPU time (the machine is
shared). ``BENCH_QUICK=1`` skips the hour. ``python -m benchmarks bench_drill_ahead``.
"""

from __future__ import annotations

import os
import statistics
import time
from dataclasses import replace

REPEATS = int(os.environ.get("BENCH_REPEATS", "5"))
QUICK = os.environ.get("BENCH_QUICK", "") not in ("", "0")
PERIODS = 400
FIRST = 1000                    # period 1000 = 200 s: drilling ahead since 60 s


def _per_period(fn, rounds) -> float:
    """Median over the rounds of the CPU time per period [us]; ``fn(i)`` runs round i."""
    times = []
    for i in range(rounds):
        t = time.process_time()
        fn(i)
        times.append((time.process_time() - t) / PERIODS * 1e6)
    return statistics.median(times)


def main() -> None:
    from drill_twin.physics import Plant, simulate
    from drill_twin.physics.models import multi_section
    from drill_twin.physics.plant import parameters
    from drill_twin.scenario import load_scenario

    sc = load_scenario("standard/drill_ahead_1h_case4")
    dt = 1e-3
    tl = sc.timeline(model="multi_section", dt_s=dt)
    every = round(sc.controller.control_period_s / dt)
    rounds = 3 * REPEATS + 2        # each round of set_case needs cases it has not seen

    def cases(i):
        start = FIRST + i * PERIODS
        return [tl.case(k) for k in range(start, start + PERIODS)]

    plant = Plant(tl.initial_case, "multi_section", dt)
    plant.load_kernels()
    plant.step(2.0e4, every)
    batches = [cases(i) for i in range(rounds)]
    for c in batches[-1]:
        c.sections                                  # the case's sections, built once
    print(f"{sc.name}: {tl.n_periods} control periods of {every} steps, "
          f"{multi_section.lines_of(tl.initial_case, dt).n_lines} sub-lines; load average "
          f"{os.getloadavg()[0]:.1f} at the start", flush=True)
    change = _per_period(lambda i: [tl.change(k) for k in range(FIRST + i * PERIODS,
                                                                FIRST + (i + 1) * PERIODS)],
                         REPEATS)
    fresh = iter(batches[:-1])
    general = plant.copy()                  # the same plant through the general change
    general.spec = replace(general.spec, grow=None)
    set_case, general_case = [], []
    for i in range(REPEATS):                # alternating: both see the same machine, each
        mine, theirs = next(fresh), next(fresh)      # its own cases (nothing cached for it)
        general_case.append(_per_period(lambda _i: [general.set_case(c) for c in theirs], 1))
        set_case.append(_per_period(lambda _i: [plant.set_case(c) for c in mine], 1))
    set_case, general_case = statistics.median(set_case), statistics.median(general_case)
    params = _per_period(lambda i: [parameters(c, "multi_section", dt)
                                    for c in next(fresh)], REPEATS)
    check = _per_period(lambda i: [plant.check_case(c) for c in batches[-1]], REPEATS)
    kernel = _per_period(lambda i: [plant.step(2.0e4, every) for _ in range(PERIODS)],
                         REPEATS)
    print(f"  per period (median of {REPEATS} x {PERIODS}, CPU):")
    for what, us in (("Timeline.change (the new case)", change),
                     ("Plant.set_case (the drilling-ahead shortcut)", set_case),
                     ("Plant.set_case, the general change", general_case),
                     ("  of which the layout and parameters", params),
                     ("  of which the check", check),
                     (f"the plant's period ({every} steps): baseline", kernel)):
        print(f"    {what:<44} {us:7.1f} us")
    print(f"  set_case / the plant's period: {set_case / kernel:.2f}; change + set_case per "
          f"period over the hour: {(change + set_case) * tl.n_periods / 1e6:.1f} s of CPU")
    if QUICK:
        return
    t = time.process_time()
    simulate(scenario=sc, dt_s=dt, output_dt_s=sc.controller.control_period_s)
    cpu = time.process_time() - t
    print(f"  the hour with {sc.controller.law} (simulate, offline): {cpu:.1f} s CPU, "
          f"{cpu / tl.n_periods * 1e6:.0f} us per period ({kernel:.0f} of them the plant's "
          f"steps); load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
