"""``drill-twin demo``: the main job on the default case (what ``make demo`` runs).

The case-2 rig (simulator and stiff PI controller, lockstep clock) runs for 60 s of simulated
time at a 50 rpm set-point, where the 2000 m string stick-slips; the recorder writes
``run.mcap`` and the run report goes to ``report/`` beside it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drill_twin.cli.common import HelpFormatter, Progress, output_dir
from drill_twin.run.exits import EXIT_FAILED, EXIT_OK

DEMO = dict(case="case2", model="distributed", controller="pi", setpoint_rpm=50.0,
            duration_s=60.0, clock="lockstep")


def add_parser(sub) -> None:
    p = sub.add_parser(
        "demo", help="run the case-2 rig for 60 s, record run.mcap and write its report",
        description="Run the ROS 2 rig on case 2 (2000 m, distributed-lumped model) with the "
                    "driller's stiff PI speed controller at 50 rpm for 60 s of simulated time "
                    "on the lockstep clock, record its topics to <out>/run.mcap, print the "
                    "stick-slip summary in rpm, and write the run report (figures and "
                    "report.md) into <out>/report/. Existing demo outputs are replaced.",
        formatter_class=HelpFormatter)
    p.add_argument("--out", default="out/demo", help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def run(args) -> int:
    from drill_twin.report.run_report import write_report
    from drill_twin.rig import RigConfig, RigError, run_rig

    out = output_dir(args.out)
    mcap = out / "run.mcap"
    cfg = RigConfig(**DEMO, record=str(mcap), overwrite=True)
    try:
        res = run_rig(cfg, progress=Progress("rig", enabled=not args.quiet))
    except RigError as exc:
        print(f"drill-twin demo: the rig failed: {exc}", file=sys.stderr)
        return EXIT_FAILED
    print("\n".join(res.lines()))
    print(f"wrote {mcap}")
    report_dir = output_dir(Path(out, "report"))
    md = write_report(mcap, report_dir, progress=Progress("report", enabled=not args.quiet))
    print(f"wrote {md} and its figures in {report_dir}")
    return EXIT_OK
