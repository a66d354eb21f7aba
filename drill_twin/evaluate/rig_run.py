"""One evaluation run on the lockstep rig, in the worker process (imports rclpy).

* A built-in law: :func:`drill_twin.rig.inprocess.run_inprocess` with the scenario's
  :class:`~drill_twin.rig.RigConfig` (simulator, controller node, monitor and recorder on one
  executor), as ``drill-twin rig --scenario FILE --record`` runs it.
* A user's command: the simulator, the monitor and the recorder here, the controller as its
  own process (:class:`~drill_twin.evaluate.external.ControllerProcess`). The simulator
  starts once the controller's endpoints are matched: its command publisher by every reader
  of commands here, its subscriptions to the set-point and to the states or the surface
  measurements by those publishers (and any other of our topics the graph shows it reading).
  While the run goes on the controller is watched: a process that exits fails the run at
  once; one that stops answering is caught by the simulator's lockstep watchdog
  (``command_timeout_s``), and a run whose states stop coming for as long while the
  simulator waits for nothing fails too (never a hang); NaN or infinite commands, which the
  simulator's gate rejects (keeping the last valid command), and plain commands beyond one
  answer per state (the pairing may be off) fail the run at its end. A publisher of
  another node on the simulator's own topics (``/clock``, the states, the set-point, the
  measurements) fails the run with its node's name (the graph guard).

Either way the table torque of each period is the simulator's own record of what its plant
stepped with (``SimulatorNode.keep_applied_torque``), so the scorecard sees what was applied,
whoever sent what.
"""

from __future__ import annotations

import time

import numpy as np

from drill_twin.evaluate.outcome import RunOutcome
from drill_twin.live import topics

DRAIN_S = 0.3
WATCH_S = 0.2


class Taps:
    """What the node hook keeps: the nodes, and the table torque of every control period
    (the simulator's own record of what its plant stepped with)."""

    def __init__(self):
        self.sim = self.monitor = None
        self.torques: list = []

    def hook(self, sim, _ctl, monitor, _executor) -> None:
        self.sim, self.monitor = sim, monitor
        self.torques = sim.keep_applied_torque()

    def outcome(self, controller: str, scenario: str, ok: bool, reason: str,
                wall_s: float, recording) -> RunOutcome:
        """The states the monitor saw and the torque of each period (the last state keeps the
        last period's, as ``simulate()`` writes its final row)."""
        from drill_twin.rig.config import MONITOR_COLUMNS

        m = self.monitor
        n = 0 if m is None else len(m.stamps_ns)
        if n:
            v = np.frombuffer(m.values, dtype=float).reshape(-1, len(MONITOR_COLUMNS))[:n]
            cols = dict(zip(MONITOR_COLUMNS, v.T.copy()))
            t = np.frombuffer(m.stamps_ns, dtype=np.int64)[:n] / 1e9
        else:
            cols, t = {c: np.empty(0) for c in MONITOR_COLUMNS}, np.empty(0)
        torque = np.array(self.torques, dtype=float)
        held = np.full(n, np.nan)
        k = min(n, torque.size)
        held[:k] = torque[:k]
        if n and k == n - 1 and k > 0:
            held[-1] = held[-2]
        counts = {} if self.sim is None else {**self.sim.gate.counts(),
                                              "timeouts": self.sim.timeouts}
        if ok and k < n - 1:
            ok, reason = False, f"the simulator stepped {k} periods for {n} states"
        if n:
            cols.update(_axial(m, np.frombuffer(m.stamps_ns, dtype=np.int64)[:n]))
        return RunOutcome(controller=controller, scenario=scenario, success=ok, message=reason,
                          time_s=t, **cols, table_torque_nm=held, counts=counts, wall_s=wall_s,
                          recording=recording, path="rig")


# the monitor's /drill/axial_states values (drill_twin.rig.config.AXIAL_COLUMNS) the outcome
# keeps, by their index in a message's six: velocity [block, bit], effort [hook load, WOB]
_AXIAL = {"hoist_speed_m_s": 2, "bit_axial_velocity_m_s": 3, "hook_load_n": 4,
          "weight_on_bit_n": 5}


def _axial(monitor, stamps) -> dict:
    """The axial states the monitor saw, at the stamps of its joint states ({} without
    them; NaN at a state without its axial state)."""
    got = np.frombuffer(getattr(monitor, "axial_stamps_ns", b""), dtype=np.int64)
    if not got.size:
        return {}
    a = np.frombuffer(monitor.axial_values, dtype=float).reshape(-1, 6)
    at = {int(s): i for i, s in enumerate(got)}
    rows = np.full((len(stamps), 6), np.nan)
    for i, s in enumerate(stamps.tolist()):
        if s in at:
            rows[i] = a[at[s]]
    return {name: rows[:, j].copy() for name, j in _AXIAL.items()}


def garbage_reason(counts: dict) -> str:
    """Why a run whose controller sent non-finite commands or plain commands beyond one per
    state failed ('' if it did not)."""
    from drill_twin.live.command_gate import answer_problem

    bad = int(counts.get("rejected", 0))
    if not bad:
        return answer_problem(counts)
    return (f"{bad} of {counts.get('received', 0)} motor torque commands were not finite "
            f"(NaN or inf); the simulator rejected them and held the last valid command")


def run_builtin(cfg, label: str, scenario: str) -> RunOutcome:
    """A built-in law on the rig (``cfg``: a checked RigConfig with its scenario)."""
    from drill_twin.errors import RigError
    from drill_twin.rig.inprocess import run_inprocess

    taps = Taps()
    start = time.monotonic()
    try:
        run_inprocess(cfg, None, node_hook=taps.hook)
    except RigError as exc:
        return taps.outcome(label, scenario, False, str(exc), time.monotonic() - start,
                            cfg.record)
    wall = time.monotonic() - start
    out = taps.outcome(label, scenario, True, "", wall, cfg.record)
    reason = garbage_reason(out.counts)
    return out.failing(reason) if reason and out.success else out


# --- a user's controller -------------------------------------------------------------
def _count_text(counts: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in counts.items())


class _Watch:
    """What ends a user controller's run before its last state, checked every ``WATCH_S``:
    plain answers beyond one per state (the run cannot count any more), the controller
    process gone (after one more period for the states on their way), no new state for
    ``command_timeout_s`` while the simulator waits for no answer (its own watchdog reports
    a stall). ``reason`` is set once."""

    def __init__(self, sim, monitor, child, cfg):
        self.sim, self.monitor, self.child, self.cfg = sim, monitor, child, cfg
        self.reason = ""
        self._exited = False
        self._n, self._since = -1, time.monotonic()

    def check(self) -> bool:
        from drill_twin.live.command_gate import answer_problem

        sim, cfg = self.sim, self.cfg
        self.reason = answer_problem(sim.gate.counts())
        if self.reason:
            return True
        code = self.child.returncode
        if code is not None:
            if self._exited:
                t_s = sim.tick / cfg.publish_rate_hz
                self.reason = (f"{self.child.exit_reason(code)} at t = {t_s:.2f} s, before "
                               f"the run finished")
                return True
            self._exited = True
        n = len(self.monitor.stamps_ns)
        if n != self._n or sim.stalled or sim.pacing.awaiting:
            # a state waiting for its answer is the simulator's own watchdog's to report
            self._n, self._since = n, time.monotonic()
        elif time.monotonic() - self._since > cfg.command_timeout_s:
            self.reason = (f"no new state for {cfg.command_timeout_s:g} s after {n} of "
                           f"{cfg.expected_states} states, while the simulator waited for no "
                           f"answer (at step {sim.tick}; {_count_text(sim.gate.counts())})")
            return True
        return False


def _guard(monitor, nodes, domain_id: int, on_conflict):
    """The graph guard on the topics only the simulator publishes: another node's publisher
    there (the controller's own, or anything it started) fails the run, named. Its
    witnesses: every reader here (the monitor's, the recorder's, the simulator's)."""
    from drill_twin.ros.graph_guard import GraphGuard

    own = [topics.JOINT_STATES, topics.CLOCK, topics.SPEED_SETPOINT,
           topics.SURFACE_MEASUREMENTS]
    ours = {(n.get_namespace(), n.get_name()) for n in nodes}
    guard = GraphGuard(monitor, own, ours, own_nodes=nodes, where=f"ROS domain {domain_id}",
                       on_conflict=on_conflict,
                       witnesses=[n.matched_writers for n in nodes
                                  if isinstance(getattr(n, "matched_writers", None), dict)],
                       advice="only the simulator publishes there; the controller reads it")
    guard.start()
    return guard


def _ours(nodes, topic: str) -> int:
    return sum(1 for n in nodes for s in n.subscriptions if s.topic_name == topic)


def _publisher(node, topic: str):
    return next((p for p in node.publishers if p.topic_name == topic), None)


def _connected(sim, nodes) -> list[str]:
    """What the controller has not matched yet (empty: it may start)."""
    missing = []
    plain = [s for n in nodes for s in n.subscriptions if s.topic_name == topics.MOTOR_TORQUE_CMD]
    stamped = [s for n in nodes for s in n.subscriptions
               if s.topic_name == topics.MOTOR_TORQUE_CMD_STAMPED]
    if not any(readers and all(s.get_publisher_count() >= 1 for s in readers)
               for readers in (plain, stamped)):
        missing.append(f"a publisher on {topics.MOTOR_TORQUE_CMD} or "
                       f"{topics.MOTOR_TORQUE_CMD_STAMPED}")

    def reads(topic):
        pub = _publisher(sim, topic)
        return pub is not None and pub.get_subscription_count() >= _ours(nodes, topic) + 1

    feedback = (topics.JOINT_STATES, topics.SURFACE_MEASUREMENTS,
                topics.DOWNHOLE_MEASUREMENTS)
    if not any(reads(t) for t in feedback):
        missing.append("a subscription to " + " or ".join(feedback))
    if not reads(topics.SPEED_SETPOINT):
        missing.append(f"a subscription to {topics.SPEED_SETPOINT}")
    if not missing:        # anything else of ours the graph shows it reading: matched too
        for topic in (*feedback, topics.CLOCK):
            pub = _publisher(sim, topic)
            if pub is not None and pub.get_subscription_count() < sim.count_subscribers(topic):
                missing.append(f"its subscription to {topic}")
    return missing


def run_external(cfg, argv, label: str, scenario: str, domain_id: int, log_path,
                 start_timeout_s: float, on_launch=None) -> RunOutcome:
    """A user's controller command on the rig (``cfg``: the scenario's checked RigConfig;
    its ``controller`` field is unused). ``on_launch(pid)``: the launcher's pid, once
    started (the pool waits for it if this worker has to be stopped)."""
    import rclpy
    from rclpy.clock import Clock, ClockType
    from rclpy.executors import ExternalShutdownException
    from rclpy.task import Future

    from drill_twin.evaluate.external import ControllerProcess
    from drill_twin.rig.inprocess import make_recorder, parameter_list, teardown
    from drill_twin.rig.context import init_context
    from drill_twin.ros.nodes.monitor_node import MonitorNode
    from drill_twin.ros.nodes.simulator_node import SimulatorNode
    from drill_twin.ros.spin import StopSignals, make_executor, spin_for, spin_until_complete

    start = time.monotonic()
    child = ControllerProcess(argv, domain_id, log_path)    # first: it starts meanwhile
    if on_launch is not None:
        on_launch(child.proc.pid)
    context = rclpy.Context()
    init_context(context, cfg)          # the worker's domain and discovery range
    taps, nodes, executor = Taps(), [], None
    signals = StopSignals().__enter__()
    ok, reason = True, ""
    try:
        if cfg.record:
            nodes.append(make_recorder(context, cfg))
        sim = SimulatorNode(context=context, parameter_overrides=parameter_list(
            cfg.simulator_parameters(autostart=False)))
        nodes.append(sim)
        # the commands as the simulator's subscription takes them and the states as the
        # simulator publishes them (as the in-process rig does): two DDS deliveries and
        # callbacks fewer per control period
        monitor = MonitorNode(cfg.expected_states, wait_for_commands=False,
                              read_commands=False, read_states=False, context=context)
        sim.command_tap = monitor.take_command
        sim.state_tap, sim.axial_tap = monitor.take_own_state, monitor.take_axial
        nodes.append(monitor)
        taps.hook(sim, None, monitor, None)
        executor = make_executor(cfg.executor, context)
        for node in nodes:
            executor.add_node(node)
        guard = _guard(monitor, nodes, domain_id, lambda _why: monitor.done.done()
                       or monitor.done.set_result("conflict"))
        deadline = time.monotonic() + start_timeout_s
        while (missing := _connected(sim, nodes)):
            signals.raise_if_stopped()
            if guard.check():
                ok, reason = False, guard.conflict
                break
            if child.returncode is not None:
                ok, reason = False, child.exit_reason(child.returncode) + " before the run began"
                break
            if time.monotonic() > deadline:
                ok, reason = False, (f"the controller did not connect within "
                                     f"{start_timeout_s:g} s; missing: " + ", ".join(missing))
                break
            executor.spin_once(timeout_sec=0.05)
        if ok:
            sim.stop_future.add_done_callback(
                lambda _f: monitor.done.done() or monitor.done.set_result("stalled"))
            sim.start()
            # watched from the executor: a lockstep run keeps it busy, so a loop here would
            # only run again at the end; an extra answer stops the run from the simulator's
            # own callback, and the simulator then publishes no more states (a flood of
            # answers starves the executor's timers and wake-ups until it ends)
            watch = _Watch(sim, monitor, child, cfg)
            end = Future()
            monitor.done.add_done_callback(lambda _f: end.done() or end.set_result(None))

            def on_drop(kind: str) -> None:
                if kind == "extra" and not end.done() and watch.check():
                    sim.halt()          # no more states: the flood stops, the executor idles
                    end.set_result(None)

            sim.on_drop = on_drop

            def tick() -> None:
                if not end.done() and watch.check():
                    end.set_result(None)

            timer = monitor.create_timer(WATCH_S, tick,
                                         clock=Clock(clock_type=ClockType.STEADY_TIME))
            spin_until_complete(executor, end, stop=signals)
            signals.raise_if_stopped()
            monitor.destroy_timer(timer)
            if watch.reason:
                ok, reason = False, watch.reason
            # the controller's answer to the last state and any beyond it are counted, and
            # the recorder takes what is still queued
            spin_for(executor, DRAIN_S)
            if guard.check(final=True) and (ok or monitor.done.result() == "conflict"):
                ok, reason = False, guard.conflict
            if ok and sim.failure:
                ok, reason = False, sim.failure
    except ExternalShutdownException:
        raise KeyboardInterrupt from None
    finally:
        try:
            child.stop()
            if child.report:          # what the launcher had to stop: in the run's log
                import sys

                print("\n".join(child.report), file=sys.stderr, flush=True)
        finally:
            teardown(context, executor, nodes)
            signals.__exit__()
    signals.raise_if_stopped()   # caught after the run (drain, stops): the worker stops
    out = taps.outcome(label, scenario, ok, reason, time.monotonic() - start, cfg.record)
    bad = garbage_reason(out.counts)
    return out.failing(bad) if bad and out.success else out
