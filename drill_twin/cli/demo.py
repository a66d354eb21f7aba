"""``drill-twin demo``: the main job on the default case (what ``make demo`` runs)."""

from __future__ import annotations

import argparse
from pathlib import Path

from drill_twin.cli.common import output_dir

DEMO_CASE, DEMO_MODEL, DEMO_TORQUE_NM, DEMO_DURATION_S = "case2", "distributed", 9250.0, 60.0


def add_parser(sub) -> None:
    p = sub.add_parser(
        "demo", help="run case 2 (2000 m) with the distributed-lumped model and plot it",
        description="Run case 2 offline with the distributed-lumped model at a table torque "
                    "that gives stick-slip, print its summary in rpm, and write run.csv and "
                    "run.png into the output folder.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--out", default="out/demo", help="output folder")
    p.set_defaults(func=run)


def run(args) -> int:
    from drill_twin.cli import simulate as sim_cmd

    out = output_dir(args.out)
    ns = argparse.Namespace(case=DEMO_CASE, model=DEMO_MODEL, duration=DEMO_DURATION_S,
                            dt=1e-3, output_dt=None, transient=None, quiet=False,
                            table_torque=DEMO_TORQUE_NM, out=str(Path(out, "run.csv")),
                            plot=str(Path(out, "run.png")), mcap=None, overwrite=True)
    return sim_cmd.run(ns)
