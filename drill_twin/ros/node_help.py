"""``--help`` for the node console scripts: every ROS parameter with its default, unit and
range, read from a throwaway instance of the node (so the text cannot drift from the code)."""

from __future__ import annotations

USAGE = ("Set parameters with --ros-args --params-file config/case2_2000m.yaml (the case file, "
         "whose /** entry reaches every node) and -p name:=value (doubles as 1.0).")

ISOLATION = ("Isolation (README, Isolation): ROS_DOMAIN_ID=N puts the node on domain N; "
             "--ros-args -r __ns:=/NS -r /clock:=/NS/clock puts its topics under /NS "
             "(/NS/drill/joint_states, ...) and /clock at /NS/clock, as drill-twin rig "
             "--namespace does for every node; ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST keeps "
             "discovery on this host (the rig sets it unless --network or the environment "
             "says otherwise). A node run by hand takes commands from any publisher it "
             "discovers: the guard against another rig is drill-twin rig's.")


def _value_text(value) -> str:
    if value is None:
        return "unset (the default)"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(str(v) for v in value) + "]"
    return repr(value) if isinstance(value, str) else str(value)


def _range_text(desc) -> str:
    for rng in list(desc.floating_point_range) + list(desc.integer_range):
        lo, hi = rng.from_value, rng.to_value
        if abs(lo) < 1e300 and abs(hi) < 1e300:
            return f" (range {lo:g} to {hi:g})"
        if abs(lo) < 1e300:
            return f" (>= {lo:g})"
    return f" ({desc.additional_constraints})" if desc.additional_constraints else ""


def _quietly(node_class, context):
    """Build the node with stderr (fd 2, where rcutils logs) muted: --help prints no log."""
    import os
    import sys

    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        return node_class(context=context)
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


def _value_or_none(node, name):
    """The parameter's value; None for one declared typed but unset (an empty array key)."""
    from rclpy.exceptions import ParameterUninitializedException

    try:
        return node.get_parameter(name).value
    except ParameterUninitializedException:
        return None


def parameter_help(node_class) -> str:
    """The parameter table of ``node_class`` as an argparse epilog."""
    import rclpy
    from rcl_interfaces.srv import ListParameters
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.Context()
    rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = _quietly(node_class, context)
        listed = node.list_parameters([], ListParameters.Request.DEPTH_RECURSIVE).names
        names = sorted(n for n in listed if n != "use_sim_time")
        lines = [USAGE, "", "ROS parameters (name = default: description):"]
        for name, desc in zip(names, node.describe_parameters(names)):
            value = _value_text(_value_or_none(node, name))
            ro = "; read-only after start" if desc.read_only else ""
            lines.append(f"  {name} = {value}: {desc.description or '-'}{_range_text(desc)}{ro}")
        return "\n".join(lines)
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.shutdown(context=context)
