"""``drill-twin map``: stick-slip map of weight on bit (or, for the axial string, block speed)
against the surface rpm set-point."""

from __future__ import annotations

import argparse

from drill_twin.cli.common import (BadInput, HelpFormatter, Progress, bad_input_from,
                                   interrupt_on_signals)
from drill_twin.cli.options import add_options, check_options
from drill_twin.cli.sweep import (GRID_OPTIONS, SweepFailed, add_grid_options, check_outputs,
                                  reported_failures, run_settings, scheduler_from)
from drill_twin.run.exits import EXIT_FAILED, EXIT_OK


def add_parser(sub) -> None:
    p = sub.add_parser(
        "map", help="stick-slip map: WOB (or block speed) against surface rpm set-point, "
                    "speed loop closed",
        description="For every (weight on bit, set-point) cell, run the case from rest with "
                    "the speed controller closed and judge the steady state. Writes one CSV "
                    "row per cell: wob_n,setpoint_rpm,mean_table_speed_rpm,regime,ssi,"
                    "stick_fraction,peak_bit_speed_rpm, and optionally a heat map of the "
                    "stick-slip severity with the smooth/stick-slip boundary (the safe "
                    "operating window). For the axial string (axial_dynamics 1.0, "
                    "--model lumped_axial) --block-speed-range maps the hoist's block speed "
                    "instead of the weight on bit, which then comes out of the cutting law: "
                    "the rows start block_speed_m_h and end mean_rop_m_h,mean_wob_n,"
                    "wob_range_n. Cells run in parallel over all cores, or on a Dask cluster.",
        formatter_class=HelpFormatter)
    add_options(p, ("case", "model"))
    first = p.add_mutually_exclusive_group()
    first.add_argument("--wob-range", default=None, metavar="START:STOP:STEP",
                       help="weight on bit W_ob [N], STOP included (default "
                            f"{DEFAULT_WOB_RANGE})")
    first.add_argument("--block-speed-range", default=None, metavar="START:STOP:STEP",
                       help="the axial string: the hoist's block speed, down positive [m/h], "
                            "STOP included (e.g. 10:60:10)")
    p.add_argument("--rpm-range", default="20:200:5", metavar="START:STOP:STEP",
                   help="surface speed set-point [rpm], STOP included")
    add_options(p, ("controller",), {"controller": {"help": "speed control law "
                                                            "(drill_twin.control)"}})
    p.add_argument("--gain", action="append", default=[], metavar="NAME=VALUE",
                   help="override a controller gain, e.g. kp_nm_s_rad=3000 (SI; repeatable)")
    add_grid_options(p)
    p.set_defaults(func=run)


DEFAULT_WOB_RANGE = "40000:120000:2000"


def parse_gains(items) -> dict:
    gains = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            gains[name.strip()] = float(value)
        except ValueError:
            raise BadInput(f"--gain expects NAME=NUMBER, got {item!r}") from None
    return gains


def run(args) -> int:
    from drill_twin.case import CaseError, load_case
    from drill_twin.control import make_controller
    from drill_twin.physics import DtError, check_dt
    from drill_twin.sweep import RangeError, TableError, parse_range
    from drill_twin.sweep.stick_map import map_cells, run_map

    csv, png = check_outputs(args)
    check_options(args, GRID_OPTIONS + ("model", "controller"))
    gains = parse_gains(args.gain)
    axis = "wob" if args.block_speed_range is None else "block_speed"
    with bad_input_from(CaseError, DtError, RangeError, ValueError):
        case = load_case(args.case)
        if axis == "wob":
            wobs = parse_range(args.wob_range or DEFAULT_WOB_RANGE, "--wob-range", "N")
        else:
            wobs = parse_range(args.block_speed_range, "--block-speed-range", "m/h")
        rpms = parse_range(args.rpm_range, "--rpm-range", "rpm")
        check_dt(case, args.model, args.dt)
        map_cells(case, args.model, args.controller, wobs, rpms[:1], axis=axis)  # all validate
        make_controller(args.controller, case, setpoint_rpm=rpms[0], **gains)
    settings = run_settings(args, case, (args.model,), len(wobs) * len(rpms))
    what = "WOB" if axis == "wob" else "block speed"
    print(f"case {case.case_name}, {args.model} model, {args.controller} control: "
          f"{len(wobs)} x {len(rpms)} cells ({what} x rpm) of {settings.duration_s:g} s from "
          f"rest, steady state over t >= {settings.window_start_s:g} s", flush=True)
    try:
        with interrupt_on_signals(), scheduler_from(args) as client, \
                bad_input_from(TableError), reported_failures("map", csv):
            res = run_map(case, args.model, args.controller, wobs, rpms, settings,
                          overrides=gains, out=csv, resume=args.resume, workers=args.workers,
                          scheduler=client, progress=Progress("map", enabled=not args.quiet),
                          axis=axis)
    except SweepFailed:
        return EXIT_FAILED
    counts = res.counts()
    print(f"cells: {counts['smooth']} smooth, {counts['stick_slip']} stick-slip, "
          f"{counts['stopped']} stopped")
    print(f"wrote {csv}")
    if png:
        from drill_twin.sweep.plots import plot_map

        plot_map(res, png)
        print(f"wrote {png}")
    return EXIT_OK
