"""The rig's isolation, shared by the one-process and the processes rig: its rclpy context on
the run's domain with the discovery range of :mod:`drill_twin.live.isolation`, its nodes in
the run's namespace, and the :class:`~drill_twin.ros.graph_guard.GraphGuard` that stops the
run when another rig or a stray node publishes on its topics."""

from __future__ import annotations

import os
import threading

from drill_twin.live import isolation

_ENV_LOCK = threading.Lock()       # two rigs of one process: one rclpy.init at a time

# topics of the contract that others may publish on by design (an outside set-point, say):
# the guard leaves them alone; every other topic of topics.RIG_TOPICS is the rig's own
OPEN_INPUTS: tuple = ()


def guarded_topics() -> list:
    from drill_twin.live import topics

    return [t for t, _ in topics.RIG_TOPICS if t not in OPEN_INPUTS]


# what each node of the rig publishes on the rig's topics (the processes rig cannot count
# its children's publishers; a topic missing here is checked by node name only)
def expected_publishers(cfg) -> dict:
    """{contract topic: publishers the rig's own nodes have on it} for ``cfg``."""
    from drill_twin.live import topics

    counts = {topics.JOINT_STATES: 1, topics.MOTOR_TORQUE_CMD: 1,
              topics.CLOCK: 1 if cfg.clock == "lockstep" else 0,
              topics.DIAGNOSTICS: 1 + int(bool(cfg.observer)),
              topics.BIT_ESTIMATE: int(bool(cfg.observer)),
              topics.SPEED_SETPOINT: 1, topics.SURFACE_MEASUREMENTS: 1,   # the simulator's
              topics.DOWNHOLE_MEASUREMENTS: 1,
              topics.MOTOR_TORQUE_CMD_STAMPED: 0}      # the built-in controller: plain
    return counts


def init_context(context, cfg) -> None:
    """``rclpy.init`` of the rig's context on ``cfg.domain_id`` (None: ROS_DOMAIN_ID) with
    the rig's discovery range (the participant reads it from the environment here)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from drill_twin.live import fastdds

    with _ENV_LOCK, isolation.applied(cfg.network):
        # kept after the init: Fast DDS reads it when the context's first node creates the
        # participant, once per process (a process-wide setting, as the file is)
        os.environ.update(fastdds.changes())
        rclpy.init(args=[], context=context, domain_id=cfg.domain_id,
                   signal_handler_options=SignalHandlerOptions.NO)


def node_kwargs(cfg) -> dict:
    """Keyword arguments that put an in-process node in the run's namespace (with /clock)."""
    args = isolation.node_arguments(cfg.namespace)
    return {"cli_args": args} if args else {}


def where(cfg) -> str:
    ns = isolation.check_namespace(cfg.namespace) or "/"
    return f"ROS domain {isolation.effective_domain(cfg.domain_id)}, namespace {ns}"


def make_guard(monitor, cfg, on_conflict, own_nodes=None, node_names=()):
    """The run's guard on ``monitor`` (a node in the rig's namespace): the rig's topics,
    its nodes (``own_nodes`` here, or the ``node_names`` of its processes), the writers its
    readers here matched (``matched_writers``), started."""
    from drill_twin.ros.graph_guard import GraphGuard

    witnesses = [n.matched_writers for n in (own_nodes or [monitor])
                 if isinstance(getattr(n, "matched_writers", None), dict)]

    if own_nodes is not None:
        ours = {(n.get_namespace(), n.get_name()) for n in own_nodes}
        guard = GraphGuard(monitor, guarded_topics(), ours, own_nodes=own_nodes,
                           where=where(cfg), on_conflict=on_conflict, witnesses=witnesses)
    else:
        ns = monitor.get_namespace()
        ours = {(ns, name) for name in (*node_names, monitor.get_name())}
        guard = GraphGuard(monitor, guarded_topics(), ours,
                           expected=expected_publishers(cfg), where=where(cfg),
                           on_conflict=on_conflict, witnesses=witnesses)
    guard.start()
    return guard


def foreign_traffic(cfg, monitor, counts: dict, commands_sent: int | None = None,
                    setpoints: tuple[int, int] | None = None,
                    states_taken: int | None = None) -> str | None:
    """Why the run's streams were not the rig's alone, from what arrived (None: they were).

    Exact, whatever the graph showed and when: the built-in controller answers each state
    once, so a command the simulator counts as beyond one per state (``extra``, ``dropped``)
    or more commands than the rig's controller sent (``commands_sent``, known in one
    process) came from elsewhere, as do more set-points than the simulator published
    (``setpoints``: published, received by the controller; in one process), and the
    controller takes no more ticks than the simulator published states (``states_taken``:
    the ticks it answered, and the states it refused; in one process, where the monitor
    keeps the simulator's own states); the monitor's states come from one simulator, their stamps
    strictly increasing (not so if another simulator's interleave, as the processes rig's
    monitor reads them off the topic), and its commands one per state at most."""
    import numpy as np

    received = int(counts.get("received", 0))
    beyond = int(counts.get("extra", 0)) + int(counts.get("dropped", 0))
    if commands_sent is not None and received > commands_sent:
        return (f"the simulator received {received} motor torque commands where this rig's "
                f"controller sent {commands_sent}")
    if setpoints is not None and setpoints[1] > setpoints[0]:
        return (f"the controller received {setpoints[1]} speed set-points where this rig's "
                f"simulator published {setpoints[0]}")
    published = len(monitor.stamps_ns)
    if states_taken is not None and states_taken > published:
        return (f"the controller answered or refused {states_taken} states where this "
                f"rig's simulator published {published}")
    if beyond:
        return (f"{beyond} motor torque command(s) answered no state of this simulator "
                f"(more than one answer per state)")
    stamps = np.frombuffer(monitor.stamps_ns, dtype=np.int64)
    back = np.flatnonzero(np.diff(stamps) <= 0)
    if back.size:
        k = int(back[0]) + 1
        return (f"the monitor's state {k} is stamped {stamps[k] * 1e-9:.6f} s after one of "
                f"{stamps[k - 1] * 1e-9:.6f} s (another simulator's states)")
    if len(monitor.commands_nm) > stamps.size:
        return (f"the monitor received {len(monitor.commands_nm)} motor torque commands for "
                f"{stamps.size} states")
    return None


def foreign_error(cfg, why: str) -> str:
    return (f"another rig or a stray node on {where(cfg)} reached this rig: {why}; stopped "
            f"rather than report a mixed run (keep rigs apart with --domain-id N or "
            f"--namespace NS)")
