"""``drill-twin rig``: the ROS 2 rig (simulator + controller [+ recorder]) and its summary."""

from __future__ import annotations

import argparse
import sys

from drill_twin.cli.common import BadInput, HelpFormatter, Progress, bad_input_from, output_path
from drill_twin.ros.spin import rt_priority_arg

LAW_NAMES = ("open_loop", "pi", "soft_torque", "ztorque")
GAIN_OPTIONS = (("kp", "kp_nm_s_rad", "N m s/rad", "proportional gain, table side"),
                ("ki", "ki_nm_rad", "N m/rad", "integral gain, table side"),
                ("impedance", "impedance_nm_s_rad", "N m s/rad", "ztorque: torque scaling xi"),
                ("torque-filter", "torque_filter_s", "s", "ztorque: high-pass time constant"))


def add_parser(sub) -> None:
    p = sub.add_parser(
        "rig", help="run the live ROS 2 rig: simulator and controller nodes, summary in rpm",
        description="Start the drill_simulator and drill_controller nodes (and the recorder "
                    "with --record) on one executor in this process, or each as its own OS "
                    "process with --processes, run for --duration seconds of simulated time "
                    "and print the stick-slip summary of the states the rig saw. Topics: "
                    "/drill/joint_states, /drill/motor_torque_cmd, /clock (lockstep). "
                    "Gains default to values derived from the case (see the README).",
        formatter_class=HelpFormatter)
    p.add_argument("--case", default="case2", help="shipped case (case1, case2, case3) or a "
                   "case YAML path (the nodes read it as their parameter file)")
    p.add_argument("--model", default="distributed", choices=("lumped", "distributed"),
                   help="drill-string model")
    p.add_argument("--controller", default="pi", choices=LAW_NAMES, help="control law")
    p.add_argument("--setpoint-rpm", type=float, default=50.0, metavar="RPM",
                   help="table speed set-point [rpm]")
    p.add_argument("--table-torque", type=float, default=None, metavar="N_M",
                   help="open_loop: table torque [N m] (default: the steady torque for the "
                   "set-point)")
    for flag, _name, unit, text in GAIN_OPTIONS:
        p.add_argument(f"--{flag}", type=float, default=None, metavar="X",
                       help=f"{text} [{unit}] (default: derived from the case)")
    p.add_argument("--duration", type=float, default=60.0, metavar="S",
                   help="simulated time [s]")
    p.add_argument("--clock", default="lockstep", choices=("lockstep", "realtime"),
                   help="lockstep: the simulator owns time (deterministic, as fast as "
                   "possible); realtime: wall-clock timer")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ",
                   help="state publish and control rate [Hz]")
    p.add_argument("--dt", type=float, default=1e-3, metavar="S", help="physics time step [s]")
    p.add_argument("--command-timeout", type=float, default=2.0, metavar="S",
                   help="command timeout [s]: the timeout policy (realtime) or the lockstep "
                   "watchdog")
    p.add_argument("--timeout-policy", default="hold", choices=("hold", "zero"),
                   help="realtime: on command timeout hold the last command or apply zero")
    p.add_argument("--executor", default=None, choices=("events", "single"),
                   help="rclpy executor (default: events, chosen on benchmark numbers)")
    p.add_argument("--processes", action="store_true",
                   help="start each node as its own OS process")
    p.add_argument("--record", metavar="MCAP", default=None,
                   help="record the rig's topics to this MCAP file")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --record file")
    p.add_argument("--foxglove", metavar="[HOST:]PORT", default=None,
                   help="serve the rig's topics live over the Foxglove WebSocket protocol on "
                   "this port (ros2msg schemas, CDR, sim time); bound to 127.0.0.1 unless a "
                   "HOST is given (0.0.0.0: every interface). In Foxglove: Open connection -> "
                   "Foxglove WebSocket -> ws://localhost:PORT")
    p.add_argument("--rt-priority", type=rt_priority_arg, default=None, metavar="N",
                   help="run the executor threads (and with --processes each node process) "
                   "under SCHED_FIFO at priority N (1..99), memory locked; if the system "
                   "refuses, it says so and runs at normal priority")
    p.add_argument("--transient", type=float, default=None, metavar="S",
                   help="summary ignores the first S seconds (default: half the run)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def config_from_args(args):
    from drill_twin.rig import RigConfig

    gains = {name: getattr(args, flag.replace("-", "_")) for flag, name, _u, _t in GAIN_OPTIONS
             if getattr(args, flag.replace("-", "_")) is not None}
    return RigConfig(case=args.case, model=args.model, controller=args.controller,
                     setpoint_rpm=args.setpoint_rpm, duration_s=args.duration, clock=args.clock,
                     dt_s=args.dt, publish_rate_hz=args.rate, table_torque_nm=args.table_torque,
                     gains=gains, command_timeout_s=args.command_timeout,
                     command_timeout_policy=args.timeout_policy, executor=args.executor,
                     processes=args.processes, record=args.record, overwrite=args.overwrite,
                     foxglove=args.foxglove, rt_priority=args.rt_priority)


def run(args) -> int:
    from drill_twin.case import CaseError
    from drill_twin.physics import DtError
    from drill_twin.rig import RigError, run_rig
    from drill_twin.ros.foxglove_address import FoxgloveError

    cfg = config_from_args(args)
    if cfg.record is not None:
        cfg.record = str(output_path(cfg.record, overwrite=cfg.overwrite))
    with bad_input_from(CaseError, DtError, ValueError):
        cfg.check()
    if args.transient is not None and not 0 <= args.transient < cfg.duration_s:
        raise BadInput(f"--transient must be in [0, --duration), got {args.transient:g}")
    progress = Progress("rig", enabled=not args.quiet)
    try:
        res = run_rig(cfg, progress=progress)
    except FoxgloveError as exc:       # address in use, unknown host: the user's option
        raise BadInput(str(exc)) from None
    except RigError as exc:
        print(f"drill-twin rig: failed: {exc}", file=sys.stderr)
        return 1
    lines = res.lines()
    if args.transient is not None:
        lines = lines[:-len(res.summary().lines())] + res.summary(args.transient).lines()
    print("\n".join(lines))
    if cfg.record:
        print(f"wrote {cfg.record}")
    return 0
