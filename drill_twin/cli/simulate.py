"""``drill-twin simulate``: one offline run of the paper's open-loop experiment, or a field
replay driven by a recorded table speed (``--table-speed-from``)."""

from __future__ import annotations

import argparse
import math

from drill_twin.cli.common import BadInput, HelpFormatter, Progress, bad_input_from, output_path
from drill_twin.cli.surface_input import RUN_HELP, add_mcap_options

LONG_RUN_STEPS = 2_000_000   # show a progress bar beyond this many steps


def add_parser(sub) -> None:
    p = sub.add_parser(
        "simulate", help="run one offline simulation from rest at a constant table torque, "
                         "or replay a recorded table speed",
        description="Run one case from rest with a constant rotary-table torque (the paper's "
                    "open-loop experiment), write the time series as CSV, print the steady-state "
                    "stick-slip summary in rpm, and optionally plot it. With --table-speed-from "
                    "RUN instead, drive the top of the string with the RUN's recorded table "
                    "speed, predict the surface pipe torque, and print its RMS residual against "
                    "the recorded one (--plot draws recorded vs predicted and the residual); "
                    "the replay lasts as long as the RUN and starts in the steady state of its "
                    "first sample (at rest for a run recorded from rest).",
        formatter_class=HelpFormatter)
    add_run_options(p)
    drive = p.add_mutually_exclusive_group(required=True)
    drive.add_argument("--table-torque", type=float, metavar="N_M",
                       help="rotary-table torque T_rt = n * T_m [N m]")
    drive.add_argument("--table-speed-from", metavar="RUN", help="replay: prescribe the table "
                       "speed recorded in RUN, " + RUN_HELP)
    add_mcap_options(p)
    p.add_argument("--out", metavar="CSV", help="write time_s,table_speed_rad_s,"
                   "bit_speed_rad_s,bit_torque_nm,surface_torque_nm to this CSV file (a valid "
                   "RUN for observe, identify and --table-speed-from)")
    p.add_argument("--plot", metavar="PNG", help="write speed and torque plots to this PNG "
                   "(a replay: recorded vs predicted surface torque and the residual)")
    p.add_argument("--mcap", metavar="MCAP", help="also write the run as a ROS 2 MCAP log "
                   "(same layout as a live recording)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --mcap file")
    p.set_defaults(func=run)


def add_run_options(p) -> None:
    """Options shared by the commands that run the plant."""
    p.add_argument("--case", default="case2", help="shipped case (case1, case2, case3) or a "
                   "path to a case YAML file")
    p.add_argument("--model", default="distributed", choices=("lumped", "distributed"),
                   help="drill-string model")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="simulated time [s] (default: 60 s; a replay lasts as long as its RUN)")
    p.add_argument("--dt", type=float, default=1e-3, metavar="S", help="physics time step [s]")
    p.add_argument("--output-dt", type=float, default=None, metavar="S",
                   help="keep one sample per this interval [s] (default: every step)")
    p.add_argument("--transient", type=float, default=None, metavar="S",
                   help="summary ignores the first S seconds (default: half the run)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args) -> int:
    from drill_twin.case import CaseError, load_case
    from drill_twin.physics import DtError, check_dt, simulate

    csv = output_path(args.out)
    png = output_path(args.plot)
    mcap = output_path(args.mcap, overwrite=args.overwrite)
    if args.table_speed_from is not None:
        if args.duration is not None:
            raise BadInput("--duration: a replay lasts as long as its RUN (--table-speed-from)")
        from drill_twin.cli.speed_replay import run_replay

        return run_replay(args, csv, png, mcap)
    if args.duration is None:
        args.duration = 60.0
    with bad_input_from(CaseError, DtError, ValueError):
        case = load_case(args.case)
        dt = check_dt(case, args.model, args.dt)
        long_run = math.isfinite(args.duration) and args.duration / dt > LONG_RUN_STEPS
        res = simulate(case, model=args.model, table_torque_nm=args.table_torque,
                       duration_s=args.duration, dt_s=dt, output_dt_s=args.output_dt,
                       progress=Progress("simulate", enabled=not args.quiet and long_run))
        summary = res.summary(args.transient)
    print(f"case {case.case_name}, {args.model} model, T_rt = {args.table_torque:.1f} N m, "
          f"{args.duration:g} s at dt = {args.dt:g} s")
    print("\n".join(summary.lines()))
    write_outputs(res, csv, png, mcap)
    return 0


def write_outputs(res, csv, png, mcap) -> None:
    """The run's CSV, plot (when ``png``) and MCAP, each only if asked for."""
    if csv:
        res.to_csv(csv)
        print(f"wrote {csv}")
    if png:
        res.plot(png)
        print(f"wrote {png}")
    if mcap:
        try:
            from drill_twin.recording.offline import write_result_mcap
        except ImportError:
            raise BadInput("MCAP output needs the recorder module (not installed)") from None
        write_result_mcap(res, mcap)
        print(f"wrote {mcap}")
