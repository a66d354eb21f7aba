"""``drill-twin rig``: the ROS 2 rig (simulator + controller [+ recorder]) and its summary."""

from __future__ import annotations

import sys

from drill_twin.cli.common import BadInput, HelpFormatter, Progress, bad_input_from, output_path
from drill_twin.cli.options import add_options, option_values
from drill_twin.run.exits import EXIT_FAILED, EXIT_OK
from drill_twin.run.schema import param

# the run rows of drill_twin.run.schema this command sets (RigConfig fields of those names)
RUN_OPTIONS = ("case", "model", "controller", "speed_setpoint_rpm", "duration_s",
               "clock_mode", "publish_rate_hz", "dt_s", "command_timeout_s",
               "command_timeout_policy", "executor", "foxglove", "rt_priority", "observer",
               "surface_topic", "feedback_topic", "scenario", "domain_id", "namespace",
               "network")
# what a scenario sets: None = not given (then the scenario's, or without one the run default)
SCENARIO_SET = ("case", "model", "speed_setpoint_rpm", "duration_s", "publish_rate_hz")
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
                    "/drill/joint_states, /drill/motor_torque_cmd, /clock (lockstep), "
                    "/drill/speed_setpoint, /drill/surface_measurements, "
                    "/drill/downhole_measurements, with axial dynamics (--model "
                    "lumped_axial, axial_dynamics: 1.0) /drill/axial_states and "
                    "/drill/hoist_speed_cmd. With --scenario FILE the simulator runs "
                    "the scenario's events, surface sensors and downhole telemetry. "
                    "Gains default to values derived from the case (see the README). "
                    "Isolation: the rig's nodes run on --domain-id (default ROS_DOMAIN_ID) "
                    "under --namespace (topics and /clock), discovery stays on this host "
                    "unless --network or the ROS_AUTOMATIC_DISCOVERY_RANGE / "
                    "ROS_LOCALHOST_ONLY / ROS_STATIC_PEERS environment says otherwise, and a "
                    "publisher on the rig's topics that is not the rig's own (another rig, a "
                    "stray command source) stops the run with exit 1.",
        formatter_class=HelpFormatter)
    add_options(p, RUN_OPTIONS[:4], _unset(RUN_OPTIONS[:4]), ros_names=True)
    p.add_argument("--table-torque", type=float, default=None, metavar="N_M",
                   help="open_loop: table torque [N m] (default: the steady torque for the "
                   "set-point)")
    for flag, _name, unit, text in GAIN_OPTIONS:
        p.add_argument(f"--{flag}", type=float, default=None, metavar="X",
                       help=f"{text} [{unit}] (default: derived from the case)")
    unset = _unset(RUN_OPTIONS[4:])
    unset["duration_s"]["help"] = ("simulated time [s], a whole number of control periods "
                                   "(default: the scenario's, else 60); ROS parameter "
                                   "duration_s")
    unset["feedback_topic"] = {"default": None, "help": param("feedback_topic").help() +
                               " (default: the scenario's controller.feedback, else "
                               "/drill/joint_states); ROS parameter feedback_topic"}
    unset["scenario"] = {"help": "run this scenario file (or a shipped one, "
                         "standard/steady_60rpm): its timeline and surface sensors in the "
                         "simulator, the set-point on /drill/speed_setpoint; it sets --case, "
                         "--model, --duration, --setpoint-rpm and --rate (given as well, "
                         "they must agree), and the default --controller and "
                         "--feedback-topic; ROS parameter scenario"}
    add_options(p, RUN_OPTIONS[4:], unset, ros_names=True)
    p.add_argument("--processes", action="store_true",
                   help="start each node as its own OS process")
    p.add_argument("--record", metavar="MCAP", default=None,
                   help="record the rig's topics to this MCAP file")
    p.add_argument("--overwrite", action="store_true", help="replace an existing --record file")
    p.add_argument("--transient", type=float, default=None, metavar="S",
                   help="summary ignores the first S seconds (default: half the run)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _unset(names) -> dict:
    """argparse defaults of None for the options a scenario sets (see SCENARIO_SET)."""
    text = {"case": "(default: the scenario's, else case2)",
            "controller": "(default: the scenario's controller.law, else pi)",
            "model": "(default: the scenario's, else distributed)",
            "speed_setpoint_rpm": "(default: the scenario's, else 50)",
            "publish_rate_hz": "(default: 1 / the scenario's control period, else 100)"}
    out = {}
    for name in names:
        if name in SCENARIO_SET + ("controller",):
            row = param(name)
            extra = "" if row.choices or row.kind is str else \
                f"; {row.constraint(with_unit=False)}"
            out[name] = {"default": None,
                         "help": f"{row.help()}{extra} {text.get(name, '')}".rstrip()
                         + f"; ROS parameter {row.name}"}
    return out


def config_from_args(args):
    from drill_twin.rig import RigConfig
    from drill_twin.run.schema import run_default

    gains = {name: getattr(args, flag.replace("-", "_")) for flag, name, _u, _t in GAIN_OPTIONS
             if getattr(args, flag.replace("-", "_")) is not None}
    values = option_values(args, RUN_OPTIONS)
    rest = dict(table_torque_nm=args.table_torque, gains=gains, processes=args.processes,
                record=args.record, overwrite=args.overwrite)
    if values["scenario"] is not None:
        return RigConfig.from_scenario(values.pop("scenario"), **values, **rest)
    for name in SCENARIO_SET + ("controller", "feedback_topic"):
        attr = param(name).attr
        if values[attr] is None:
            values[attr] = run_default(name)
    return RigConfig(**values, **rest)


def run(args) -> int:
    from drill_twin.case import CaseError
    from drill_twin.live.foxglove_address import FoxgloveError
    from drill_twin.physics import DtError
    from drill_twin.rig import RecordingStopped, RigError, run_rig
    from drill_twin.run.schema import run_default

    with bad_input_from(CaseError, DtError, ValueError):
        cfg = config_from_args(args)
    if not cfg.observer and cfg.observer_topic != run_default("surface_topic"):
        raise BadInput("--observer-topic chooses what the observer reads; add --observer")
    if cfg.record is not None:
        cfg.record = str(output_path(cfg.record, overwrite=cfg.overwrite))
    with bad_input_from(CaseError, DtError, ValueError):
        cfg.check()
    if args.transient is not None and not 0 <= args.transient < cfg.duration_s:
        raise BadInput(f"--transient must be in [0, --duration), got {args.transient:g}")
    from drill_twin.live.isolation import describe

    print(f"drill-twin rig: {describe(cfg.domain_id, cfg.namespace, cfg.network)}",
          file=sys.stderr, flush=True)
    progress = Progress("rig", enabled=not args.quiet)
    try:
        res = run_rig(cfg, progress=progress, check=False)
    except FoxgloveError as exc:       # address in use, unknown host: the user's option
        raise BadInput(str(exc)) from None
    except RecordingStopped as exc:      # the run is whole: show it, then say what is missing
        _print_summary(exc.result, args.transient)
        print(f"drill-twin rig: failed: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except RigError as exc:
        print(f"drill-twin rig: failed: {exc}", file=sys.stderr)
        return EXIT_FAILED
    _print_summary(res, args.transient)
    if cfg.record:
        print(f"wrote {cfg.record}")
    return EXIT_OK


def _print_summary(res, transient_s) -> None:
    from drill_twin.live.command_gate import answer_problem

    lines = res.lines()
    if transient_s is not None:
        lines = lines[:-len(res.summary().lines())] + res.summary(transient_s).lines()
    print("\n".join(lines), flush=True)
    problem = answer_problem(res.counts)
    if problem:
        print(f"drill-twin rig: warning: {problem}", file=sys.stderr, flush=True)
    dropped = int(res.counts.get("dropped", 0))
    if dropped:
        print(f"drill-twin rig: warning: {dropped} stamped motor torque command(s) carried "
              f"another state's stamp and were dropped (the pairing stayed exact)",
              file=sys.stderr, flush=True)
