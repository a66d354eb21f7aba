"""The RUN options of ``observe``, ``identify`` and ``simulate --table-speed-from``."""

from __future__ import annotations

from drill_twin.cli.common import BadInput, Progress

RUN_HELP = ("a CSV with the columns time_s,table_speed_rad_s,surface_torque_nm (others are "
            "ignored; 'drill-twin simulate --out' writes one) or an MCAP recording with a "
            "sensor_msgs/JointState topic (see --topic, --table-joint); uniformly sampled, "
            "no gaps")


def add_mcap_options(p) -> None:
    p.add_argument("--topic", default="/drill/joint_states",
                   help="JointState topic of an MCAP RUN")
    p.add_argument("--table-joint", default="rotary_table",
                   help="joint of an MCAP RUN whose velocity is the table speed and whose "
                        "effort is the surface pipe torque")


def load_run(path, args):
    """The checked RUN, or BadInput with its one-line reason."""
    from drill_twin.observer.runs import RunError, load_surface_run

    big = False
    try:
        from pathlib import Path
        big = Path(path).stat().st_size > 20e6
    except OSError:
        pass
    progress = Progress("read", enabled=big and not getattr(args, "quiet", False))
    try:
        return load_surface_run(path, topic=args.topic, table_joint=args.table_joint,
                                progress=progress)
    except RunError as exc:
        raise BadInput(str(exc)) from None
