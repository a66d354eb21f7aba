"""The rig in one process: simulator, controller, monitor (and recorder) on one executor.

The simulator is built with ``autostart`` off; the rig starts it only after every
publisher has matched the readers it must reach (writer-side counts, the ones that decide
whether a reliable, volatile sample is delivered), so nothing is lost at the start.
"""

from __future__ import annotations

import time
from collections import Counter

from drill_twin.errors import RecordingStopped, RigError
from drill_twin.rig.config import RigConfig, RigResult

DRAIN_S = 0.3      # after the last state: let the recorder take what is still queued
SETTLE_S = 1.0     # after the last state: at most this for the controller's last take


def parameter_list(params: dict) -> list:
    """rclpy Parameters from {name: value} (a node's ``parameter_overrides``)."""
    from rclpy.parameter import Parameter

    return [Parameter(k, value=v) for k, v in params.items()]


def make_recorder(context, cfg: RigConfig):
    """The recorder developer's node (imported lazily); a clear error if it is not there."""
    from drill_twin.rig.context import node_kwargs
    try:
        from drill_twin.ros.nodes.recorder_node import RecorderNode
    except ImportError as exc:
        raise RigError(f"--record needs drill_twin.ros.nodes.recorder_node.RecorderNode, which is "
                       f"not available ({exc})") from None
    try:
        return RecorderNode(context=context, output_path=cfg.record, topics=None,
                            overwrite=cfg.overwrite, **node_kwargs(cfg))
    except (OSError, ValueError) as exc:     # the recorder's OutputPathError is a ValueError
        raise RigError(f"cannot record to {cfg.record}: {exc}") from None


def _recorder_topics(recorder) -> set:
    from drill_twin.live import topics

    names = getattr(recorder, "topics", None)
    return set(names) if names else {t for t, _ in topics.RIG_TOPICS}


def _wait_matched(executor, checks, timeout_s: float, signals=None, guard=None) -> None:
    """Spin until every (what, publisher, count) check holds; RigError naming the laggards,
    or the ``guard``'s conflict; KeyboardInterrupt if ``signals`` caught one."""
    deadline = time.monotonic() + timeout_s
    while True:
        if signals is not None:
            signals.raise_if_stopped()
        if guard is not None and guard.check():
            raise RigError(guard.conflict)
        missing = [f"{what} ({pub.get_subscription_count()}/{n} subscribers)"
                   for what, pub, n in checks if pub.get_subscription_count() < n]
        if not missing:
            if guard is not None and guard.check():      # matched: before the first state
                raise RigError(guard.conflict)
            return
        if time.monotonic() > deadline:
            raise RigError(f"endpoints did not match within {timeout_s:g} s: "
                           + ", ".join(missing))
        executor.spin_once(timeout_sec=0.05)


def run_inprocess(cfg: RigConfig, progress=None, node_hook=None,
                  start_hook=None) -> RigResult:
    """Run ``cfg`` on one executor in this process; returns what the monitor saw.

    ``node_hook(sim, ctl, monitor, executor)`` (tests, benchmarks) is called once the nodes
    exist, before their endpoints match; ``start_hook()`` once they have matched, just before
    the start (tests that start two rigs together). Ctrl-C propagates as KeyboardInterrupt after a clean teardown.
    A recorder that fails (disk full) stops recording and the run goes on to the end; then
    :class:`RecordingStopped` says when and why.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from drill_twin.ros.nodes.controller_node import ControllerNode
    from drill_twin.ros.nodes.monitor_node import MonitorNode
    from drill_twin.ros.nodes.simulator_node import SimulatorNode

    from drill_twin.rig.context import (foreign_error, foreign_traffic, init_context,
                                        make_guard, node_kwargs)
    from drill_twin.rig.estimates import (EstimateCollector, drain_estimates, make_observer,
                                          observer_checks, with_estimates)
    from drill_twin.rig.live_view import drain_bridge, enable_rt, make_bridge, restore_rt
    from drill_twin.ros.spin import (DEFAULT_EXECUTOR, StopSignals, make_executor, spin_for,
                                     spin_until_complete)

    rt = enable_rt(cfg)          # before rclpy.init: the middleware's threads inherit it
    context = rclpy.Context()
    try:
        init_context(context, cfg)     # the run's domain and discovery range
    except BaseException:
        restore_rt(rt)
        raise
    nodes, executor, recorder = [], None, None
    ns = node_kwargs(cfg)                   # the run's namespace, /clock under it
    stopped_at_s: list[float] = []          # sim time when the recorder stopped, if it did
    lockstep = cfg.clock == "lockstep"
    signals = StopSignals().__enter__()       # Ctrl-C / SIGTERM: finish cleanly, then raise
    try:
        recorder = make_recorder(context, cfg) if cfg.record else None
        if recorder is not None:
            nodes.append(recorder)
        rec_topics = _recorder_topics(recorder) if recorder is not None else set()
        sim = SimulatorNode(context=context, **ns,
                            parameter_overrides=parameter_list(cfg.simulator_parameters(
                                autostart=False)))
        nodes.append(sim)
        ctl = ControllerNode(context=context, **ns,
                             parameter_overrides=parameter_list(cfg.controller_parameters()))
        nodes.append(ctl)
        # the monitor takes the commands the simulator's subscription takes (the same topic,
        # QoS and samples) and the states and axial states the simulator publishes (their
        # bytes as they go out): two DDS deliveries fewer per control period. Another
        # simulator's states would reach the controller, not the monitor: foreign_traffic
        # counts the controller's answers against the states published
        monitor = MonitorNode(cfg.expected_states, wait_for_commands=lockstep,
                              progress=progress, expect_axial=sim.axial_pub is not None,
                              read_commands=False, read_states=False, context=context, **ns)
        sim.command_tap = monitor.take_command
        sim.state_tap, sim.axial_tap = monitor.take_own_state, monitor.take_axial
        nodes.append(monitor)
        bridge = make_bridge(context, cfg)
        if bridge is not None:
            nodes.append(bridge)
        observer = collector = None
        if cfg.observer:                 # the rig's start waits for its readers (below)
            collector = EstimateCollector(monitor)
            observer = make_observer(context, cfg, min_estimate_subscribers=0)
            nodes.append(observer)
        if recorder is not None:
            recorder.stop_future.add_done_callback(
                lambda _f: stopped_at_s.append(monitor.sim_time_s))
        executor = make_executor(cfg.executor or DEFAULT_EXECUTOR, context)
        for node in nodes:
            executor.add_node(node)
        if node_hook is not None:
            node_hook(sim, ctl, monitor, executor)
        readers = Counter(rec_topics) + Counter(_bridge_topics(bridge))
        checks = _checks(sim, ctl, readers, lockstep)
        if observer is not None:
            checks = observer_checks(checks, sim, observer, readers)
        guard = make_guard(monitor, cfg, lambda _why: monitor.done.done()
                           or monitor.done.set_result("conflict"), own_nodes=nodes)
        _wait_matched(executor, checks, cfg.match_timeout_s, signals, guard)
        sim.stop_future.add_done_callback(
            lambda f: monitor.done.done() or monitor.done.set_result("stalled"))
        if start_hook is not None:
            start_hook()
        start = time.monotonic()
        sim.start()
        spin_until_complete(executor, monitor.done, stop=signals)
        signals.raise_if_stopped()
        wall = time.monotonic() - start
        if guard.check(final=True):    # during the run, or still there at its end
            raise RigError(guard.conflict)
        if sim.failure:
            raise RigError(sim.failure)
        if lockstep:
            _settle(executor, sim, ctl, signals)
        why = foreign_traffic(cfg, monitor, sim.gate.counts(), ctl.updates,
                              (sim.setpoints_published, ctl.setpoints), _states_taken(ctl))
        if why:                        # whatever the graph showed: what arrived says so
            raise RigError(foreign_error(cfg, why))
        if observer is not None:
            drain_estimates(executor, collector, monitor, observer.live.delay_ns)
        if recorder is not None:
            spin_for(executor, DRAIN_S)
        drain_bridge(executor, bridge, monitor)
        counts = {**sim.gate.counts(), "timeouts": sim.timeouts, "bad_states": ctl.bad_states}
        result = RigResult.from_monitor(cfg, monitor, wall, counts)
        if observer is not None:
            result = with_estimates(result, collector, observer.live.line.travel_time_s,
                                    observer.counts)
    except ExternalShutdownException:
        raise KeyboardInterrupt from None
    finally:
        try:
            teardown(context, executor, nodes)     # closes the recorder: its last chunk
        finally:
            signals.__exit__()       # after the teardown: a second Ctrl-C cannot cut it short
            restore_rt(rt)
    signals.raise_if_stopped()   # caught after the monitor was done (drains, teardown): a stop
    if recorder is not None and recorder.failed:
        end_s = float(result.time_s[-1]) if len(result.time_s) else 0.0
        raise RecordingStopped(result, stopped_at_s[0] if stopped_at_s else end_s,
                               recorder.failed)
    return result


def _settle(executor, sim, ctl, signals, timeout_s: float = SETTLE_S) -> None:
    """Lockstep, once the monitor is done: spin until the controller took the simulator's
    last state and the simulator has the answer to it, so that the counts
    :func:`foreign_traffic` compares are final (a stray state or command counts once more;
    the monitor, done at as many commands as states, may be done one answer early then). A
    run of the rig's own streams is settled at once. At most ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while not (sim.last_answered and ctl.last_stamp_ns == sim.state_stamp_ns):
        signals.raise_if_stopped()
        if time.monotonic() > deadline:
            return
        executor.spin_once(timeout_sec=0.01)


def _states_taken(ctl) -> int:
    """The ticks the controller took: answered, and on the states also refused (each state of
    this simulator is one or the other; a tick's several measurement messages are not)."""
    from drill_twin.live import topics

    refused = ctl.bad_states if ctl.feedback_topic == topics.JOINT_STATES else 0
    return ctl.updates + refused


def _bridge_topics(bridge) -> set:
    return set() if bridge is None else {t.topic for t in bridge.topics}


def _checks(sim, ctl, readers: Counter, lockstep: bool) -> list:
    """Subscriber counts each publisher must see; ``readers``: per topic, the recorder and
    the Foxglove bridge that subscribe to it (each must see the run from its start)."""
    from drill_twin.live import topics

    def rec(topic):
        return readers[topic]

    sensed = ctl.feedback_topic == topics.SURFACE_MEASUREMENTS
    downhole = ctl.feedback_topic == topics.DOWNHOLE_MEASUREMENTS   # else it reads the states
    checks = [("/drill/joint_states", sim.state_pub,      # the monitor: the simulator's tap
               1 - sensed - downhole + rec(topics.JOINT_STATES)),
              ("/drill/motor_torque_cmd", ctl.command_pub, 1 + rec(topics.MOTOR_TORQUE_CMD)),
              (topics.SPEED_SETPOINT, sim.setpoint_pub, 1 + rec(topics.SPEED_SETPOINT))]
    if sensed or rec(topics.SURFACE_MEASUREMENTS):
        checks.append((topics.SURFACE_MEASUREMENTS, sim.measurement_pub,
                       sensed + rec(topics.SURFACE_MEASUREMENTS)))
    if downhole or rec(topics.DOWNHOLE_MEASUREMENTS):
        checks.append((topics.DOWNHOLE_MEASUREMENTS, sim.downhole_pub,
                       downhole + rec(topics.DOWNHOLE_MEASUREMENTS)))
    if sim.axial_pub is not None:     # every reader sees every axial state (volatile)
        checks.append((topics.AXIAL_STATES, sim.axial_pub,
                       (ctl.hoist_pub is not None) + rec(topics.AXIAL_STATES)))
    if lockstep and rec(topics.CLOCK):   # the controller reads no clock: its dt is the stamps'
        checks.append(("/clock", sim.clock_pub, rec(topics.CLOCK)))
    if rec(topics.DIAGNOSTICS):
        checks.append(("/diagnostics", sim.diagnostics_pub, 1 + rec(topics.DIAGNOSTICS)))
    return checks


def teardown(context, executor, nodes) -> None:
    import rclpy

    if executor is not None:
        executor.shutdown()
    for node in reversed(nodes):
        close = getattr(node, "close", None)
        if callable(close):
            close()
        node.destroy_node()
    if context.ok():
        rclpy.shutdown(context=context)
