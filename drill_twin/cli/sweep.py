"""``drill-twin sweep``: the paper's constant-torque experiment over many torque levels."""

from __future__ import annotations

import argparse
import sys
from contextlib import contextmanager

from drill_twin.cli.common import (BadInput, HelpFormatter, Progress, bad_input_from,
                                   distinct_outputs, interrupt_on_signals, memory_advice,
                                   output_path, plot_path)
from drill_twin.cli.options import add_options, check_options
from drill_twin.run.exits import EXIT_FAILED, EXIT_OK
from drill_twin.physics.plant import MODELS

PAPER_MODELS = ("distributed", "lumped")     # --model both: the paper's two, as before

# rows of drill_twin.run.schema checked (the duration: by the memory budget, not the node's cap)
GRID_OPTIONS = ("case", "dt_s")


def add_parser(sub) -> None:
    p = sub.add_parser(
        "sweep", help="critical and minimum speed: one run from rest per table-torque level",
        description="The paper's experiment (docs/model.md, The experiment): for each rotary-table torque in "
                    "the range, run the case from rest at that constant torque, judge the "
                    "steady state after the transient (smooth, stick_slip or stopped) and "
                    "write one CSV row per level: table_torque_nm,mean_table_speed_rpm,"
                    "regime,ssi,stick_fraction,peak_bit_speed_rpm (with --model both or all, "
                    "a leading model column). Prints 'critical speed: <rpm> rpm at <torque> N·m' "
                    "(the level just above the highest torque that stick-slips) and 'minimum "
                    "speed: ...' (the level just above the highest torque at which the string "
                    "stops). Levels run in parallel over all cores, or on a Dask cluster.",
        formatter_class=HelpFormatter)
    add_options(p, ("case", "model"), {"model": {
        "choices": MODELS + ("both", "all"),
        "help": "drill-string model; 'both' runs the paper's two (distributed, lumped), "
                "'all' every model"}})
    p.add_argument("--torque-range", default="7000:16000:50", metavar="START:STOP:STEP",
                   help="rotary-table torque levels T_rt [N m], STOP included")
    add_grid_options(p)
    p.set_defaults(func=run)


def add_grid_options(p) -> None:
    """Options the sweep and the map share."""
    add_options(p, ("duration_s",), {"duration_s": {
        "default": 100.0, "help": "simulated time of each run from rest [s]"}})
    p.add_argument("--transient", type=float, default=None, metavar="S",
                   help="steady state is judged over t >= S [s] (default: the second half "
                        "of each run)")
    add_options(p, ("dt_s",))
    p.add_argument("--output-dt", type=float, default=1e-2, metavar="S",
                   help="sample interval the steady-state metrics see [s]")
    p.add_argument("--out", required=True, metavar="CSV", help="result CSV, one row per cell "
                   "(appended as cells finish)")
    p.add_argument("--plot", metavar="PNG", help="also draw the result to this PNG")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes (default: all cores; 1 runs in-process)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask distributed "
                   "scheduler (tcp://host:8786) instead of local processes; the workers "
                   "need drill_twin installed (pip install .[cluster])")
    p.add_argument("--resume", action="store_true", help="continue an interrupted run from "
                   "its partial --out CSV (finished cells are not run again)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --out CSV "
                   "(and --plot PNG)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def check_outputs(args):
    """Check --out/--plot before any work; returns (csv path, png path).

    An existing --out needs --resume (continue it) or --overwrite; a character device such
    as /dev/null is taken as it is, but cannot be resumed. An existing --plot is redrawn
    with either flag."""
    from drill_twin.recording.output import is_device

    if args.resume and args.out and is_device(args.out):
        raise BadInput(f"--resume continues a CSV file; {args.out} is a device, not a file")
    csv = output_path(args.out)
    if csv.exists() and not is_device(csv) and not (args.resume or args.overwrite):
        raise BadInput(f"{csv} exists; pass --resume to continue it or --overwrite to replace it")
    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers must be at least 1, got {args.workers}")
    png = plot_path(args.plot, overwrite=args.resume or args.overwrite)
    distinct_outputs(out=csv, plot=png)
    return csv, png


def run_settings(args, case, models, n_cells: int):
    """The checked settings of every cell, refused before any work if ``n_cells`` runs, as
    many at a time as there are workers, would exceed the memory budget."""
    from drill_twin.sweep import RunSettings, default_workers

    settings = RunSettings(duration_s=args.duration, dt_s=args.dt, output_dt_s=args.output_dt,
                           transient_s=args.transient)
    parallel = min(n_cells, args.workers or (1 if args.scheduler else default_workers()))
    with bad_input_from(ValueError), \
            memory_advice("use a larger --output-dt, a shorter --duration or fewer --workers"):
        settings.check()
        for model in models:
            settings.check_memory(case, model, max(1, parallel))
    return settings


@contextmanager
def reported_failures(command: str, csv):
    """Lost workers, failed cells and Ctrl-C keep the partial CSV and say how to go on."""
    from drill_twin.sweep import TaskFailed, WorkerLost

    hint = f"finished cells are in {csv}; rerun with --resume to complete it"
    try:
        yield
    except (TaskFailed, WorkerLost) as exc:
        print(f"drill-twin {command}: error: {exc}; {hint}", file=sys.stderr)
        raise SweepFailed() from None
    except KeyboardInterrupt:
        print(f"\ndrill-twin {command}: {hint}", file=sys.stderr)
        raise


class SweepFailed(Exception):
    """Raised by :func:`reported_failures` after it printed why; the command exits 1."""


@contextmanager
def scheduler_from(args):
    """The Dask client for --scheduler (connected before any output is written), or None."""
    if not args.scheduler:
        yield None
        return
    from drill_twin.sweep.executor import SchedulerError, connect

    with bad_input_from(SchedulerError):
        client = connect(args.scheduler)
    try:
        yield client
    finally:
        client.close()


def run(args) -> int:
    from drill_twin.case import CaseError, load_case
    from drill_twin.physics import DtError, check_dt
    from drill_twin.sweep import RangeError, TableError, parse_range, run_sweep

    csv, png = check_outputs(args)
    check_options(args, GRID_OPTIONS)
    models = {"both": PAPER_MODELS, "all": MODELS}.get(args.model, (args.model,))
    with bad_input_from(CaseError, DtError, RangeError):
        case = load_case(args.case)
        torques = parse_range(args.torque_range, "--torque-range", "N m")
        for m in models:
            check_dt(case, m, args.dt)
    n = len(models) * len(torques)
    settings = run_settings(args, case, models, n)
    print(f"case {case.case_name}, {' and '.join(models)} model{'s' * (len(models) > 1)}: "
          f"{n} runs of {settings.duration_s:g} s from rest, steady state over "
          f"t >= {settings.window_start_s:g} s", flush=True)
    try:
        with interrupt_on_signals(), scheduler_from(args) as client, \
                bad_input_from(TableError), reported_failures("sweep", csv):
            res = run_sweep(case, models, torques, settings, out=csv, resume=args.resume,
                            workers=args.workers, scheduler=client,
                            progress=Progress("sweep", enabled=not args.quiet))
    except SweepFailed:
        return EXIT_FAILED
    print("\n".join(res.lines()))
    print(f"wrote {csv}")
    if png:
        from drill_twin.sweep.plots import plot_sweep

        plot_sweep(res, png)
        print(f"wrote {png}")
    return EXIT_OK
