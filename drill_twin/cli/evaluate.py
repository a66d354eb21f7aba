"""``drill-twin evaluate``: score controllers over a battery of scenarios on the lockstep rig."""

from __future__ import annotations

import sys

from drill_twin.cli.common import BadInput, HelpFormatter, interrupt_on_signals
from drill_twin.cli.rig import GAIN_OPTIONS as RIG_GAINS
from drill_twin.run.exits import EXIT_FAILED, EXIT_OK

# the rig's gain options (drill-twin rig --kp ...) and its open-loop torque, as (flag, unit,
# text); each applies to every --controller law that has the gain
GAIN_OPTIONS = tuple((flag, unit, text) for flag, _name, unit, text in RIG_GAINS) + \
    (("table-torque", "N m", "open_loop: table torque"),)


START_TIMEOUT_MAX_S = 3600.0     # --start-timeout: an hour, not a hang


def add_parser(sub) -> None:
    from drill_twin.run.schema import param

    p = sub.add_parser(
        "evaluate", help="score controllers (built-in laws offline or on the rig, your own "
                         "ROS 2 node on the lockstep rig) over a set of scenarios: "
                         "scorecard.md/.csv, figures, MCAP",
        description="Run every controller through every scenario and write the scorecard: "
                    "the built-in laws through the offline core (which the lockstep rig "
                    "equals bit for bit; --on-rig runs them on the rig), your own controller "
                    "on the lockstep rig, each of its runs recorded to MCAP. A run that misses "
                    "its scenario's objective 'did not drill' and ranks below every run that "
                    "did (docs/scorecard.md). Outputs: scorecard.md, "
                    "scorecard.csv (one row per controller and scenario; the same inputs "
                    "give the same file, byte for byte), figures/<scenario>.png (the "
                    "controllers' bit speed overlaid with the set-point) and comparison.png. "
                    "A controller of your own is any program that speaks the topic contract "
                    "(reads /drill/speed_setpoint and /drill/joint_states, "
                    "/drill/surface_measurements or /drill/downhole_measurements, publishes "
                    "/drill/motor_torque_cmd); it is "
                    "started with '--ros-args -p use_sim_time:=true' on the run's own ROS "
                    "domain, and a run in which it crashes, stops answering or sends NaN/inf "
                    "is reported as failed, with the reason. Exit code 1 if any run failed "
                    "(the scorecard is still written). Metrics and ranking: docs/scorecard.md.",
        formatter_class=HelpFormatter)
    p.add_argument("--controller", action="append", default=[], metavar="LAW[:GAIN=X,...]",
                   help="a built-in law (open_loop, pi, soft_torque, ztorque), optionally "
                        "with gains (kp, ki, impedance, torque-filter, table-torque; SI, as "
                        "the rig's options): 'pi:kp=6000'; repeatable (default: the four laws "
                        "when no --controller-cmd is given either)")
    p.add_argument("--controller-cmd", action="append", default=[], metavar="[NAME=]CMD",
                   help="a command that starts your controller node, 'python3 my_ctl.py' "
                        "(split as a shell would, not run by one); named NAME, else after "
                        "its .py file or program; repeatable")
    for flag, unit, text in GAIN_OPTIONS:
        p.add_argument(f"--{flag}", type=float, default=None, metavar="X",
                       help=f"{text} [{unit}] for every --controller law that has it "
                            f"(default: derived from the case)")
    p.add_argument("--scenarios", nargs="+", default=None, metavar="DIR|FILE",
                   help="scenario files, folders of them (*.yaml) or shipped names "
                        "(standard/steady_60rpm) (default: the standard battery, "
                        "scenarios/standard)")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output folder (must be empty or new, unless --overwrite)")
    p.add_argument("--overwrite", action="store_true",
                   help="write into a non-empty --out, replacing an earlier scorecard")
    p.add_argument("--on-rig", action="store_true",
                   help="run the built-in laws on the lockstep rig too, each run recorded to "
                        "MCAP (default: through the offline core, which the rig equals bit "
                        "for bit; a --controller-cmd always runs on the rig)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="runs in parallel, each rig run on its own ROS domain (default: "
                        "chosen from this machine's cores, see docs/scorecard.md)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="run the runs on this Dask cluster instead of here (each rig run in "
                        "its own process and ROS domain on its worker; needs Dask "
                        "distributed); --workers is then ignored")
    timeout = param("command_timeout_s")
    p.add_argument("--command-timeout", type=float, default=5.0, metavar="S",
                   help="the lockstep watchdog: a controller that leaves a state unanswered "
                        f"this long fails the run [s]; {timeout.constraint(with_unit=False)}")
    p.add_argument("--start-timeout", type=float, default=60.0, metavar="S",
                   help="a controller must connect (its endpoints matched) within this "
                        f"time of its start [s]; at most {START_TIMEOUT_MAX_S:g}")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=run)


def _plan(args):
    from drill_twin.case import CaseError
    from drill_twin.cli.common import bad_input_from
    from drill_twin.control import LAWS
    from drill_twin.evaluate.plan import (GAIN_FLAGS, PlanError, controllers, default_workers,
                                          scenario_files)
    from drill_twin.evaluate.session import prepare
    from drill_twin.physics import DtError
    from drill_twin.run.schema import ParamError, param
    from drill_twin.scenario import ScenarioError, shipped_scenarios

    with bad_input_from(ParamError):
        param("command_timeout_s").check(args.command_timeout)
    if not 0 < args.start_timeout <= START_TIMEOUT_MAX_S:    # also NaN; never a hang
        raise BadInput(f"--start-timeout must be in (0, {START_TIMEOUT_MAX_S:g}] s, got "
                       f"{args.start_timeout:g}")
    shared = {GAIN_FLAGS[flag]: getattr(args, flag.replace("-", "_"))
              for flag, *_ in GAIN_OPTIONS if getattr(args, flag.replace("-", "_")) is not None}
    laws = args.controller
    if not laws and not args.controller_cmd:        # the four built-in laws
        laws = list(LAWS)
    with bad_input_from(PlanError, ScenarioError, ParamError, CaseError, DtError, ValueError):
        specs = controllers(laws, args.controller_cmd, shared)
        files = scenario_files(args.scenarios) if args.scenarios else shipped_scenarios()
        if not files:
            raise PlanError("no scenarios: the standard battery is not installed; give "
                            "--scenarios")
        offline = 0 if args.on_rig else sum(not s.external for s in specs) * len(files)
        rig = len(specs) * len(files) - offline
        workers, offline_workers = (args.workers, args.workers) if args.workers is not None \
            else (default_workers("rig", rig), default_workers("offline", offline + len(files)))
        if not args.scheduler and offline and not rig and offline_workers > 1:
            from drill_twin.sweep.executor import start_local_pool

            start_local_pool()      # it loads the compiled core while the runs are checked
        if args.scheduler:          # reachable before any output is written
            from drill_twin.sweep.executor import SchedulerError, connect

            with bad_input_from(SchedulerError):
                connect(args.scheduler).close()
        return prepare(specs, files, args.out, args.overwrite, workers, args.command_timeout,
                       args.start_timeout, on_rig=args.on_rig, scheduler=args.scheduler,
                       offline_workers=offline_workers)


def run(args) -> int:
    import time

    from drill_twin.evaluate.session import (discard, execute, publish, ranking_lines,
                                             scorecards, write_outputs)

    ev = _plan(args)
    quiet = args.quiet
    n = len(ev.jobs)
    start = time.monotonic()
    if not quiet:
        count = {p: sum(j["path"] == p for j in ev.jobs) for p in ("offline", "rig")}
        if ev.scheduler:
            where = f"on the Dask cluster {ev.scheduler}"
        elif count["rig"]:          # the offline runs then share the rig's workers
            where = (f"{count['offline']} offline and " if count["offline"] else "") + \
                f"{count['rig']} rig on {ev.workers} worker(s)"
        else:
            where = f"{count['offline']} offline on {ev.offline_workers} worker(s)"
        print(f"evaluate: {n} run(s), {len(ev.specs)} controller(s) x {len(ev.scenarios)} "
              f"scenario(s), {where}; output in {ev.final}",
              file=sys.stderr, flush=True)

    def report(i, total, o):
        if quiet:
            return
        state = "ok" if o.success else f"FAILED: {o.message}"
        print(f"[{i:{len(str(total))}d}/{total}] {o.controller} on {o.scenario}: {state} "
              f"({o.path}, {o.wall_s:.1f} s, {o.cpu_s:.1f} s CPU)", file=sys.stderr, flush=True)

    try:
        with interrupt_on_signals():
            outcomes = execute(ev, report)
            cards = scorecards(ev, outcomes)
            write_outputs(ev, outcomes, cards)
            publish(ev)            # the folder: the old evaluation until here, then this one
    finally:
        discard(ev)                # interrupted or failed: the staged outputs go
    failed = [outcomes[(c, s)] for c in ev.labels for s in ev.names
              if not outcomes[(c, s)].success]
    recorded = sum(1 for o in outcomes.values() if o.recording)
    print("\n".join(ranking_lines(ev, outcomes, cards)))
    print(f"wrote {ev.out / 'scorecard.md'}, scorecard.csv, {len(ev.scenarios)} figure(s) and "
          f"comparison.png; {recorded} recording(s) in {ev.out / 'runs'}"
          + ("" if quiet else f" ({time.monotonic() - start:.1f} s)"))
    if failed:
        print(f"drill-twin evaluate: {len(failed)} of {n} run(s) failed (see scorecard.md)",
              file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
