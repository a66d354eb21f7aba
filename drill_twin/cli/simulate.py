"""``drill-twin simulate``: one offline run of the paper's open-loop experiment, a scenario, or
a field replay driven by a recorded table speed (``--table-speed-from``)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from drill_twin.cli.common import (BadInput, HelpFormatter, Progress, bad_input_from,
                                   distinct_outputs, memory_advice, output_path, plot_path)
from drill_twin.cli.options import add_options, check_options
from drill_twin.cli.surface_input import RUN_HELP, add_mcap_options
from drill_twin.run.exits import EXIT_OK

RUN_OPTIONS = ("case", "model", "duration_s", "dt_s")   # rows of drill_twin.run.schema
CHECKED = ("case", "model", "dt_s", "controller")   # the duration: the memory budget
LONG_RUN_STEPS = 2_000_000   # show a progress bar beyond this many steps


def add_parser(sub) -> None:
    p = sub.add_parser(
        "simulate", help="run one offline simulation from rest (constant table torque or a "
                         "scenario), or replay a recorded table speed",
        description="Run one case from rest with a constant rotary-table torque (the paper's "
                    "open-loop experiment), or a scenario file (events, sensors, a controller) "
                    "through the same compiled loop; write the time series as CSV, print the "
                    "steady-state stick-slip summary in rpm (and a scenario's scorecard), and "
                    "optionally plot it. With --table-speed-from RUN instead, drive the top of "
                    "the string with the RUN's recorded table speed, predict the surface pipe "
                    "torque, and print its RMS residual against the recorded one (--plot draws "
                    "recorded vs predicted and the residual); the replay lasts as long as the "
                    "RUN and starts in the steady state of its first sample (at rest for a run "
                    "recorded from rest).",
        formatter_class=HelpFormatter)
    add_run_options(p, scenario_defaults=True)
    p.add_argument("--table-torque", type=float, metavar="N_M",
                   help="rotary-table torque T_rt = n * T_m [N m] (required without --scenario;"
                        " with it, runs the scenario open loop)")
    hoist = p.add_mutually_exclusive_group()
    hoist.add_argument("--autodriller-wob", type=float, metavar="N",
                       help="axial dynamics, without --scenario: the autodriller lowers the "
                            "block to hold this weight on bit [N] on the weight indicator "
                            "(docs/control.md; a scenario sets it in its autodriller block)")
    hoist.add_argument("--autodriller-rop", type=float, metavar="M_H",
                       help="the same in ROP mode: the block at this rate of penetration "
                            "[m/h], the weight on bit limited")
    p.add_argument("--table-speed-from", metavar="RUN", help="replay: prescribe the table "
                   "speed recorded in RUN (instead of --table-torque or --scenario), " + RUN_HELP)
    add_mcap_options(p)
    p.add_argument("--start", type=float, default=None, metavar="S",
                   help="replay: predict from S seconds after the RUN's first sample, from the "
                        "state the RUN implies there (a held-out window) [s]")
    p.add_argument("--end", type=float, default=None, metavar="S",
                   help="replay: predict up to S seconds after the RUN's first sample [s]")
    p.add_argument("--scenario", metavar="FILE", help="a scenario YAML file or a shipped one "
                   "(standard/steady_60rpm): its case, model, duration, events and sensors; "
                   "--case, --model, --duration override them")
    add_options(p, ("controller",), {"controller": {
        "default": None, "help": "control law for --scenario (default: the scenario's "
                                 "controller.law)"}})
    p.add_argument("--out", metavar="CSV", help="write time_s,table_speed_rad_s,"
                   "bit_speed_rad_s,bit_torque_nm,surface_torque_nm to this CSV file (a valid "
                   "RUN for observe, identify and --table-speed-from)")
    p.add_argument("--plot", metavar="PNG", help="write speed and torque plots to this PNG "
                   "(a replay: recorded vs predicted surface torque and the residual)")
    p.add_argument("--mcap", metavar="MCAP", help="also write the run as a ROS 2 MCAP log "
                   "(same layout as a live recording)")
    p.add_argument("--overwrite", action="store_true", help="replace existing output files "
                   "(--out, --plot, --mcap); without it an existing one is refused")
    p.set_defaults(func=run)


def add_run_options(p, scenario_defaults: bool = False) -> None:
    """Options shared by the commands that run the plant. ``scenario_defaults``: case, model
    and duration default to a scenario's (given later), else to the rows' run defaults."""
    from drill_twin.run.schema import param

    overrides = {"duration_s": {"help": "simulated time [s]"}}
    if scenario_defaults:
        for name in ("case", "model", "duration_s"):
            row = param(name)
            text = overrides.get(name, {}).get("help", row.help())
            overrides[name] = {"default": None, "help": f"{text} (default: the scenario's, "
                                                        f"else {row.rig_default})"}
    add_options(p, RUN_OPTIONS, overrides)
    p.add_argument("--output-dt", type=float, default=None, metavar="S",
                   help="keep one sample per this interval [s] (default: every step)")
    p.add_argument("--transient", type=float, default=None, metavar="S",
                   help="summary ignores the first S seconds (default: half the run)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args) -> int:
    from drill_twin.case import CaseError, load_case
    from drill_twin.physics import DtError, check_dt, simulate

    if args.table_speed_from is not None:
        return _replay(args)
    if args.scenario is None and args.table_torque is None:
        raise BadInput("give --table-torque N_M (or --scenario FILE, or --table-speed-from RUN)")
    if args.scenario is None and args.controller is not None:
        raise BadInput("--controller needs --scenario (closed-loop runs without one: "
                       "drill-twin rig)")
    if args.start is not None or args.end is not None:
        raise BadInput("--start/--end pick the window of a replay (--table-speed-from RUN)")
    wob, rop = args.autodriller_wob, args.autodriller_rop
    if args.scenario is not None and (wob is not None or rop is not None):
        raise BadInput("--autodriller-wob/--autodriller-rop: a scenario's autodriller is its "
                       "file's autodriller block")
    for value, flag, unit in ((wob, "--autodriller-wob", "N"), (rop, "--autodriller-rop", "m/h")):
        if value is not None and not (value > 0 and math.isfinite(value)):
            raise BadInput(f"{flag} must be a finite number > 0 [{unit}], got {value:g}")
    csv = output_path(args.out, overwrite=args.overwrite)
    png = plot_path(args.plot, overwrite=args.overwrite)
    mcap = output_path(args.mcap, overwrite=args.overwrite)
    distinct_outputs(out=csv, plot=png, mcap=mcap)
    check_options(args, CHECKED)
    if args.scenario is not None:
        res = _run_scenario(args)
    else:
        from drill_twin.run.schema import run_default

        with bad_input_from(CaseError, DtError, ValueError), \
                memory_advice("use a larger --output-dt or a shorter --duration"):
            case = load_case(args.case or run_default("case"))
            model = args.model or run_default("model")
            duration = run_default("duration_s") if args.duration is None else args.duration
            dt = check_dt(case, model, args.dt)
            long_run = math.isfinite(duration) and duration / dt > LONG_RUN_STEPS
            autodriller = None
            if wob is not None or rop is not None:
                from drill_twin.control import Autodriller

                autodriller = Autodriller(case, "wob" if wob is not None else "rop",
                                          wob if wob is not None else rop / 3600.0)
            res = simulate(case, model=model, table_torque_nm=args.table_torque,
                           duration_s=duration, dt_s=dt, output_dt_s=args.output_dt,
                           autodriller=autodriller,
                           progress=Progress("simulate", enabled=not args.quiet and long_run))
        hoist = "" if autodriller is None else (
            f", the autodriller at {wob / 1e3:g} kN" if wob is not None else
            f", the autodriller at {rop:g} m/h")
        print(f"case {case.case_name}, {model} model, T_rt = {args.table_torque:.1f} N m"
              f"{hoist}, {duration:g} s at dt = {args.dt:g} s")
    with bad_input_from(ValueError):
        summary = res.summary(args.transient)
    print("\n".join(summary.lines()))
    if res.scenario is not None:
        from drill_twin.metrics import score_result

        from drill_twin.metrics import verdict
        from drill_twin.scenario import load_scenario

        card = score_result(res)
        print("scorecard:")
        print("\n".join("  " + line for line in card.lines(res.scenario.event_labels)))
        v = verdict(card, load_scenario(res.scenario.source).objective)
        print(f"  verdict:                {v.state.replace('_', ' ')}"
              + (f" ({v.reason})" if v.reason else "") + " (the scenario's objective)")
    if csv:
        res.to_csv(csv)
        print(f"wrote {csv}")
    if png:
        res.plot(png)
        print(f"wrote {png}")
    if mcap:
        try:
            from drill_twin.recording.export import write_result_mcap
        except ImportError:
            raise BadInput("MCAP output needs the recorder module (not installed)") from None
        write_result_mcap(res, mcap)
        print(f"wrote {mcap}")
    return EXIT_OK


def _replay(args) -> int:
    """``--table-speed-from``: what it cannot honour is refused, then the replay runs."""
    from drill_twin.cli.speed_replay import run_replay

    for given, what in ((args.table_torque, "--table-torque"), (args.scenario, "--scenario"),
                        (args.controller, "--controller"), (args.duration, "--duration")):
        if given is not None:
            raise BadInput(f"{what}: a replay is driven by the table speed of its RUN and "
                           f"lasts as long as the RUN (--table-speed-from)")
    csv = output_path(args.out, overwrite=args.overwrite)
    png = plot_path(args.plot, overwrite=args.overwrite)
    mcap = output_path(args.mcap, overwrite=args.overwrite)
    distinct_outputs(table_speed_from=Path(args.table_speed_from), out=csv, plot=png, mcap=mcap)
    check_options(args, CHECKED)
    return run_replay(args, csv, png, mcap)


def _run_scenario(args):
    from drill_twin.case import CaseError, load_case
    from drill_twin.physics import DtError, simulate
    from drill_twin.scenario import ScenarioError, load_scenario
    from drill_twin.sensors import SensorError

    with bad_input_from(CaseError, DtError, ScenarioError, SensorError, ValueError), \
            memory_advice("use a larger --output-dt or a shorter --duration"):
        sc = load_scenario(args.scenario)
        case = sc.case if args.case is None else sc.with_overrides(load_case(args.case))
        model = sc.model if args.model is None else args.model
        duration = sc.duration_s if args.duration is None else args.duration
        if 0 < duration <= sc.score_from_s:      # (not positive: the timeline says so)
            raise BadInput(f"--duration {duration:g} s ends before the scenario is scored: "
                           f"{sc.name} is scored from score_from_s = {sc.score_from_s:g} s; "
                           f"give a --duration longer than that")
        controller = None
        if args.table_torque is None:
            controller = sc.make_controller(case, law=args.controller)
        long_run = math.isfinite(duration) and args.dt > 0 and \
            duration / args.dt > LONG_RUN_STEPS
        res = simulate(case, model=model, table_torque_nm=args.table_torque,
                       duration_s=duration, dt_s=args.dt, output_dt_s=args.output_dt,
                       controller=controller, scenario=sc,
                       progress=Progress("simulate", enabled=not args.quiet and long_run))
    drive = f"T_rt = {args.table_torque:.1f} N m" if controller is None else \
        f"{controller.name} at {sc.setpoint_rpm:g} rpm ({res.scenario.feedback} feedback)"
    print(f"scenario {sc.name} ({sc.source}): case {case.case_name}, {model} model, {drive}, "
          f"{duration:g} s at dt = {args.dt:g} s")
    for e in res.scenario.timeline.events:
        print(f"  {e.time_s:8.2f} s  {e.label}")
    return res
