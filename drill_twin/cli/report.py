"""``drill-twin report``: figures and a Markdown summary of a recorded run."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drill_twin.cli.common import BadInput, HelpFormatter, Progress, output_dir
from drill_twin.run.exits import EXIT_FAILED, EXIT_OK


def add_parser(sub) -> None:
    p = sub.add_parser(
        "report", help="PNG figures and a Markdown stick-slip summary of an MCAP recording",
        description="Read a JointState topic of an MCAP recording (ours, or any rosbag2 MCAP) "
                    "chunk by chunk and write into --out: speeds.png (table and bit speed "
                    "[rpm] vs time), bit_torque.png, torque_vs_speed.png (torque on bit vs "
                    "bit speed, as the paper's Figs 12-13), phase.png (bit speed vs twist) "
                    "and report.md with the stick-slip severity, stick time fraction, number "
                    "and period of stick-slip cycles and peak bit speed over mean table "
                    "speed. The torque on bit is the bit joint's effort. A damaged chunk "
                    "(CRC or decompression) is skipped and reported as a warning; exit 1 if "
                    "nothing usable remains. A recording with /drill/axial_states (axial "
                    "dynamics) adds axial.png (bit axial velocity and block speed, weight on "
                    "bit and hook load) and its metrics. Given an offline run's CSV instead "
                    "(simulate --out run.csv): the same figures and metrics, with the depth of "
                    "cut in axial.png when the run has axial dynamics. Given a prediction CSV "
                    "(simulate --table-speed-from RUN --out pred.csv): bit_speed.png "
                    "(predicted against measured bit speed), torque_on_bit_loop.png (torque on "
                    "bit against bit speed, both) and report.md with the comparison.",
        formatter_class=HelpFormatter)
    p.add_argument("mcap", help="the recording (.mcap); a cut-off one is read up to its last "
                   "whole chunk; or a prediction CSV")
    p.add_argument("--out", default="report", help="output folder")
    p.add_argument("--topic", default="/drill/joint_states", help="sensor_msgs/JointState "
                   "topic to analyse")
    p.add_argument("--start", type=float, default=None, metavar="S",
                   help="metrics window starts S seconds after the first sample [s] "
                        "(default: the second half of the run)")
    p.add_argument("--table-joint", default="rotary_table", help="joint name of the rotary "
                   "table")
    p.add_argument("--bit-joint", default="bit", help="joint name of the bit")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args) -> int:
    from drill_twin.report.run_report import NothingUsable, ReportError, build_report

    path = Path(args.mcap)
    if not path.is_file():
        raise BadInput(f"recording {path} not found")
    if args.start is not None and not 0 <= args.start < float("inf"):   # also NaN
        raise BadInput(f"--start must be a finite number >= 0 [s], got {args.start:g}")
    out = output_dir(args.out)
    if path.suffix.lower() == ".csv":
        from drill_twin.report.csv_report import CsvReportError, csv_report, is_run_csv
        from drill_twin.report.twin_figures import TwinReportError, twin_report

        if is_run_csv(path):
            try:
                report_path = csv_report(path, out, start_s=args.start)
            except CsvReportError as exc:
                raise BadInput(str(exc)) from None
            print(f"wrote {report_path} and its figures in {out}")
            return EXIT_OK

        try:
            report_path = twin_report(path, out)
        except TwinReportError as exc:
            raise BadInput(str(exc)) from None
        print(f"wrote {report_path} and its figures in {out}")
        return EXIT_OK
    progress = Progress("report", enabled=not args.quiet and path.stat().st_size > 20e6)
    try:
        report = build_report(path, out, topic=args.topic, progress=progress,
                              start_s=args.start, table_joint=args.table_joint,
                              bit_joint=args.bit_joint)
    except NothingUsable as exc:
        print(f"drill-twin report: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except ReportError as exc:
        raise BadInput(str(exc)) from None
    if report.damage:
        print(f"drill-twin report: warning: {report.damage.text()}", file=sys.stderr)
    print(f"wrote {report.path} and its figures in {out}")
    return EXIT_OK


if __name__ == "__main__":
    from drill_twin.cli.main import main

    sys.exit(main(["report", *sys.argv[1:]]))
