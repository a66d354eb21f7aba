"""``drill-twin paper``: rerun the paper's three case studies and write the comparison."""

from __future__ import annotations

import argparse
import time

from drill_twin.cli.common import HelpFormatter, Progress, bad_input_from, output_dir
from drill_twin.run.exits import EXIT_OK


def add_parser(sub) -> None:
    from drill_twin.paper.experiment import PaperConfig

    d = PaperConfig()
    p = sub.add_parser(
        "paper", help="reproduce the paper: both models on all three cases, write comparison.md",
        description="Run the paper's experiment (constant table torque from rest) on case 1, 2 "
                    "and 3 with both models; find the critical, minimum and 50 rpm points; "
                    "write OUT/comparison.md (our numbers beside the paper's, its claims "
                    "judged, the torque-balance check of its quoted torques) and the figures "
                    "(speed histories, torque on bit).",
        formatter_class=HelpFormatter)
    p.add_argument("--out", default="docs/paper", help="output folder")
    p.add_argument("--cases", default=",".join(d.cases), help="comma-separated case names")
    p.add_argument("--torque-range", default=d.torque_range, metavar="START:STOP:STEP",
                   help="table torque levels [N m]")
    p.add_argument("--duration", type=float, default=d.duration_s, metavar="S",
                   help="headline run length [s]; steady state over its second half")
    p.add_argument("--long-duration", type=float, default=d.long_duration_s, metavar="S",
                   help=f"long-run check length [s], judged over its last "
                        f"{d.long_window_s:g} s; 0 skips it")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler (tcp://host:8786)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def config_from(args):
    from drill_twin.paper.experiment import PaperConfig
    from drill_twin.sweep import RangeError, parse_range

    with bad_input_from(RangeError, ValueError):
        parse_range(args.torque_range, "--torque-range", "N m")
        cases = tuple(c.strip() for c in args.cases.split(",") if c.strip())
        if not cases or any(c not in ("case1", "case2", "case3") for c in cases):
            raise ValueError(f"--cases must list case1, case2 and/or case3, got {args.cases!r}")
        long_s = args.long_duration or None
        d = PaperConfig()
        if long_s is not None and long_s <= d.long_window_s:
            raise ValueError(f"--long-duration must exceed {d.long_window_s:g} s, got {long_s:g}")
        config = PaperConfig(cases=cases, torque_range=args.torque_range,
                             duration_s=args.duration, long_duration_s=long_s)
        config.settings.check()
    return config


def run(args) -> int:
    from drill_twin.cli.sweep import scheduler_from
    from drill_twin.paper.experiment import run_case
    from drill_twin.paper.writer import write_report

    config = config_from(args)
    out = output_dir(args.out)
    if args.workers is not None and args.workers < 1:
        from drill_twin.cli.common import BadInput
        raise BadInput(f"--workers must be at least 1, got {args.workers}")
    studies = {}
    start = time.monotonic()
    with scheduler_from(args) as client:
        for name in config.cases:
            t0 = time.monotonic()
            studies[name] = run_case(name, config, workers=args.workers, scheduler=client,
                                     progress=Progress(f"{name} sweep",
                                                       enabled=not args.quiet))
            print(f"{name}: done in {time.monotonic() - t0:.1f} s", flush=True)
    path = write_report(studies, config, out)
    print(f"wrote {path} and {len(list(out.glob('*.png')))} figures "
          f"({time.monotonic() - start:.1f} s)")
    return EXIT_OK
