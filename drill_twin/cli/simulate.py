"""``drill-twin simulate``: one offline run of the paper's open-loop experiment."""

from __future__ import annotations

import argparse
import math

from drill_twin.cli.common import (BadInput, HelpFormatter, Progress, bad_input_from,
                                   distinct_outputs, memory_advice, output_path, plot_path)

LONG_RUN_STEPS = 2_000_000   # show a progress bar beyond this many steps


def add_parser(sub) -> None:
    p = sub.add_parser(
        "simulate", help="run one offline simulation from rest at a constant table torque",
        description="Run one case from rest with a constant rotary-table torque (the paper's "
                    "open-loop experiment), write the time series as CSV, print the steady-state "
                    "stick-slip summary in rpm, and optionally plot it.",
        formatter_class=HelpFormatter)
    add_run_options(p)
    p.add_argument("--table-torque", type=float, required=True, metavar="N_M",
                   help="rotary-table torque T_rt = n * T_m [N m]")
    p.add_argument("--out", metavar="CSV", help="write time_s,table_speed_rad_s,"
                   "bit_speed_rad_s,bit_torque_nm to this CSV file")
    p.add_argument("--plot", metavar="PNG", help="write speed and torque plots to this PNG")
    p.add_argument("--mcap", metavar="MCAP", help="also write the run as a ROS 2 MCAP log "
                   "(same layout as a live recording)")
    p.add_argument("--overwrite", action="store_true", help="replace existing output files "
                   "(--out, --plot, --mcap); without it an existing one is refused")
    p.set_defaults(func=run)


def add_run_options(p) -> None:
    """Options shared by the commands that run the plant."""
    p.add_argument("--case", default="case2", help="shipped case (case1, case2, case3) or a "
                   "path to a case YAML file")
    p.add_argument("--model", default="distributed", choices=("lumped", "distributed"),
                   help="drill-string model")
    p.add_argument("--duration", type=float, default=60.0, metavar="S",
                   help="simulated time [s]")
    p.add_argument("--dt", type=float, default=1e-3, metavar="S", help="physics time step [s]")
    p.add_argument("--output-dt", type=float, default=None, metavar="S",
                   help="keep one sample per this interval [s] (default: every step)")
    p.add_argument("--transient", type=float, default=None, metavar="S",
                   help="summary ignores the first S seconds (default: half the run)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args) -> int:
    from drill_twin.case import CaseError, load_case
    from drill_twin.physics import DtError, check_dt, simulate

    csv = output_path(args.out, overwrite=args.overwrite)
    png = plot_path(args.plot, overwrite=args.overwrite)
    mcap = output_path(args.mcap, overwrite=args.overwrite)
    distinct_outputs(out=csv, plot=png, mcap=mcap)
    with bad_input_from(CaseError, DtError, ValueError), \
            memory_advice("use a larger --output-dt or a shorter --duration"):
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
    return 0
