"""The rig as OS processes, as on a real rig: one process per node, plus the monitor here.

Each node is started through its console-script module (``python -m
drill_twin.ros.nodes.simulator_node --ros-args --params-file <case YAML> -p key:=value ...``). The
simulator autostarts once its state and clock publishers see every reader (controller,
monitor, recorder), and the controller joins the states only once its command publisher
sees the simulator, the monitor and the recorder, so nothing is lost at the start. At the
end the rig sends SIGINT to the controller and the simulator, then to the recorder (which
finishes its file), and waits for each. A recorder that exits early (a full disk, a crash)
does not stop the run: it goes on to the end, then :class:`RecordingStopped` says when and
why; a simulator or controller that exits early fails the run.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from drill_twin.errors import RecordingStopped, RigError
from drill_twin.live import topics
from drill_twin.live.isolation import ros_arguments
from drill_twin.live.parent import child_environment
from drill_twin.rig.config import RigConfig, RigResult
from drill_twin.ros.spin import spin_for, spin_until_complete

STOP_TIMEOUT_S = 15.0
NODE_NAMES = {"simulator": topics.SIMULATOR_NODE, "controller": topics.CONTROLLER_NODE,
              "observer": topics.OBSERVER_NODE, "recorder": "drill_recorder"}
GOOD_EXITS = (0, -signal.SIGINT, 130)     # a node script stopped by the rig's SIGINT


def _ros_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def node_command(module: str, params: dict, case_file: Path, executor: str | None,
                 rt_priority: int | None = None, namespace: str = "") -> list:
    """argv that starts one node module with the case YAML and its own parameters, in
    ``namespace`` (with /clock under it)."""
    argv = [sys.executable, "-m", module]
    if executor:
        argv += ["--executor", executor]
    if rt_priority is not None:
        argv += ["--rt-priority", str(rt_priority)]
    argv += ["--ros-args", *ros_arguments(namespace), "--params-file", str(case_file)]
    for key, value in params.items():
        argv += ["-p", f"{key}:={_ros_value(value)}"]
    return argv


class _Child:
    def __init__(self, name: str, argv: list, log_dir: Path, env: dict | None = None):
        self.name, self.log = name, log_dir / f"{name}.log"
        self._log_file = open(self.log, "w")
        # the child stops when this process dies (drill_twin.live.parent)
        self.proc = subprocess.Popen(argv, stdout=self._log_file, stderr=subprocess.STDOUT,
                                     env=child_environment(env))

    def stop(self, timeout_s: float = STOP_TIMEOUT_S) -> int:
        """SIGINT, wait; SIGTERM then SIGKILL if it does not stop. Returns the exit code."""
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if self.proc.poll() is not None:
                break
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                continue
        self._log_file.close()
        return self.proc.wait()

    def failure(self, code: int) -> str:
        """Why this node script stopped: its own ``error:`` line, or how it exited."""
        lines = self.log.read_text(errors="replace").splitlines()
        said = [line.split(" error: ", 1)[1] for line in lines if " error: " in line
                and line.startswith(f"{self.name}_node:")]
        if said:
            return said[-1]
        if code < 0:
            return f"the {self.name} process was killed by {signal.Signals(-code).name}"
        return f"the {self.name} process exited with code {code}"

    def tail(self, lines: int = 8) -> str:
        self._log_file.flush()
        text = self.log.read_text(errors="replace").strip().splitlines()
        return "\n".join(f"  [{self.name}] {line}" for line in text[-lines:])


def run_processes(cfg: RigConfig, progress=None) -> RigResult:
    """Run ``cfg`` with each node as its own OS process; the monitor spins here."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from drill_twin.case import case_path, load_case
    from drill_twin.live.isolation import environment
    from drill_twin.rig.context import init_context, make_guard, node_kwargs
    from drill_twin.rig.estimates import (EstimateCollector, drain_estimates, observer_counts,
                                         observer_line, with_estimates)
    from drill_twin.rig.live_view import drain_bridge, enable_rt, make_bridge, restore_rt
    from drill_twin.ros.nodes.monitor_node import MonitorNode
    from drill_twin.ros.spin import DEFAULT_EXECUTOR, StopSignals, make_executor
    from drill_twin.rig.context import (foreign_error, foreign_traffic, init_context,
                                        make_guard, node_kwargs)

    case_file = case_path(cfg.case).resolve()
    log_dir = Path(tempfile.mkdtemp(prefix="drill_twin_rig_"))
    # extra readers that must see the start: the recorder, the Foxglove bridge (here)
    lockstep = cfg.clock == "lockstep"
    rec = (1 if cfg.record else 0) + (1 if cfg.foxglove else 0)
    children: list[_Child] = []
    rt = enable_rt(cfg)          # this process (monitor, bridge); each child gets the option
    context = rclpy.Context()
    try:
        init_context(context, cfg)     # the run's domain and discovery range
    except BaseException:
        restore_rt(rt)
        raise
    monitor = executor = bridge = None
    env = environment(cfg.domain_id, cfg.network)     # the children's domain and discovery
    ns = cfg.namespace
    signals = StopSignals().__enter__()       # Ctrl-C / SIGTERM: stop the children, exit 130
    try:
        from drill_twin.physics.plant import has_axial_dynamics

        expect_axial = has_axial_dynamics(cfg.check(), cfg.model)
        monitor = MonitorNode(cfg.expected_states, wait_for_commands=lockstep,
                              progress=progress, context=context, **node_kwargs(cfg),
                              expect_axial=expect_axial)
        executor = make_executor(cfg.executor or DEFAULT_EXECUTOR, context)
        executor.add_node(monitor)
        bridge = make_bridge(context, cfg)
        if bridge is not None:
            executor.add_node(bridge)
        # the guard's readers (the monitor's) exist before any child: what a child could
        # match, they match too
        names = [n for n, wanted in (("recorder", cfg.record), ("controller", True),
                                     ("observer", cfg.observer), ("simulator", True)) if wanted]
        guard = make_guard(monitor, cfg, lambda _why: monitor.done.done()
                           or monitor.done.set_result("conflict"),
                           node_names=[NODE_NAMES[n] for n in names]
                           + ([bridge.get_name()] if bridge is not None else []))
        if cfg.record:
            argv = [sys.executable, "-m", "drill_twin.ros.nodes.recorder_node", "--output",
                    str(Path(cfg.record).resolve())] + (["--overwrite"] if cfg.overwrite else [])
            if cfg.rt_priority is not None:
                argv += ["--rt-priority", str(cfg.rt_priority)]
            if ros_arguments(ns):
                argv += ["--ros-args", *ros_arguments(ns)]
            children.append(_Child("recorder", argv, log_dir, env))
        collector = EstimateCollector(monitor) if cfg.observer else None
        reads_states = cfg.observer and cfg.observer_topic == topics.JOINT_STATES
        reads_sensors = cfg.observer and not reads_states
        sensed = cfg.feedback_topic == topics.SURFACE_MEASUREMENTS   # the controller's input
        downhole = cfg.feedback_topic == topics.DOWNHOLE_MEASUREMENTS
        sim_params = cfg.simulator_parameters(wait_for_subscribers=2 - sensed - downhole + rec
                                              + reads_states,
                                              wait_for_clock_subscribers=rec if lockstep
                                              else 0)
        sim_params["wait_for_setpoint_subscribers"] = 1 + rec
        sim_params["wait_for_measurement_subscribers"] = sensed + reads_sensors + rec
        sim_params["wait_for_downhole_subscribers"] = downhole + rec
        sim_params["wait_for_axial_subscribers"] = axial_readers(
            expect_axial, bool(sim_params.get("hoist_answers")), rec)
        sim_params["case"] = str(case_file)
        ctl_params = cfg.controller_parameters(min_command_subscribers=2 + rec)
        ctl_params["case"] = str(case_file)
        children.append(_Child("controller", node_command(
            "drill_twin.ros.nodes.controller_node", ctl_params, case_file, cfg.executor,
            cfg.rt_priority, ns), log_dir, env))
        if cfg.observer:                  # it joins the states once its estimates are read
            obs_params = cfg.observer_parameters(min_estimate_subscribers=1 + rec)
            obs_params["case"] = str(case_file)
            children.append(_Child("observer", node_command(
                "drill_twin.ros.nodes.observer_node", obs_params, case_file, cfg.executor,
                cfg.rt_priority, ns), log_dir, env))
        children.append(_Child("simulator", node_command(
            "drill_twin.ros.nodes.simulator_node", sim_params, case_file, cfg.executor,
            cfg.rt_priority, ns), log_dir, env))
        recorder_stop_s = _spin_until_done(executor, monitor, children, cfg, signals, guard)
        if collector is not None:
            delay_s = observer_line(cfg, load_case(case_file)).travel_time_s
            drain_estimates(executor, collector, monitor, round(delay_s * 1e9))
        drain_bridge(executor, bridge, monitor)
        why = foreign_traffic(cfg, monitor, _counts(monitor))
        if why:                        # whatever the graph showed: what arrived says so
            raise RigError(foreign_error(cfg, why))
        result = RigResult.from_monitor(cfg, monitor, monitor.span_s, _counts(monitor))
        if collector is not None:
            result = with_estimates(result, collector, delay_s, observer_counts(monitor))
    except ExternalShutdownException:
        raise KeyboardInterrupt from None
    finally:
        codes = _stop_all(children)
        signals.__exit__()           # after the children stopped: a second Ctrl-C cannot cut it
        if executor is not None:
            executor.shutdown()
        if bridge is not None:
            bridge.destroy_node()
        if monitor is not None:
            monitor.destroy_node()
        if context.ok():
            rclpy.shutdown(context=context)
        restore_rt(rt)
    signals.raise_if_stopped()   # caught after the monitor was done (drains, stops): a stop
    return _verdict(result, children, codes, recorder_stop_s, log_dir)


def _verdict(result, children, codes, recorder_stop_s, log_dir) -> RigResult:
    """After a whole run: the result, RigError if a node exited badly, RecordingStopped if
    the recorder stopped early or could not finish its file (the logs are kept then)."""
    bad = {c.name: code for c, code in zip(children, codes)
           if c.name != "recorder" and code not in GOOD_EXITS}
    if bad:
        raise RigError(f"node process(es) exited badly: {bad}; logs in {log_dir}")
    for child, code in zip(children, codes):
        if child.name == "recorder" and (recorder_stop_s is not None or code not in GOOD_EXITS):
            end_s = float(result.time_s[-1]) if len(result.time_s) else 0.0
            raise RecordingStopped(result, end_s if recorder_stop_s is None else recorder_stop_s,
                                   f"{child.failure(code)}; logs in {log_dir}")
    for c in children:
        c.log.unlink(missing_ok=True)
    os.rmdir(log_dir)
    return result


def axial_readers(expect_axial: bool, controller_reads: bool, recorded: int) -> int:
    """The readers of ``/drill/axial_states`` the simulator waits for before its first state
    (volatile: a reader matched later misses the states before it): the monitor's, which
    waits for every axial state of a run with axial dynamics; the controller's when it
    answers the hoist (the scenario's autodriller reads them); the recorder's."""
    if not expect_axial:
        return 0        # no axial states are published
    return 1 + int(controller_reads) + int(recorded)


def _spin_until_done(executor, monitor, children, cfg, signals, guard) -> float | None:
    """Spin the monitor until it saw the whole run; the sim time [s] at which the recorder
    exited, if it did. RigError if the simulator or the controller exits or all stalls,
    KeyboardInterrupt on a caught signal (checked first: a terminal's Ctrl-C also reaches
    the children, which then exit)."""
    stall_s = cfg.command_timeout_s + cfg.match_timeout_s
    last_n, last_change = -1, time.monotonic()
    recorder_stop_s = None
    while not monitor.done.done():
        spin_until_complete(executor, monitor.done, 0.25, stop=signals)
        signals.raise_if_stopped()
        if guard.check():
            raise RigError(guard.conflict)
        for child in children:
            code = child.proc.poll()
            if code is None:
                continue
            if child.name != "recorder":        # what came in, and every node's last lines
                raise RigError(f"the {child.name} process exited with code {code} before the "
                               f"run finished ({monitor.counts_text()} in):\n"
                               + "\n".join(c.tail() for c in
                                            [child, *(c for c in children if c is not child)]))
            if recorder_stop_s is None:      # the run goes on without it
                recorder_stop_s = monitor.sim_time_s
        n = len(monitor.stamps_ns)
        if n != last_n:
            last_n, last_change = n, time.monotonic()
        elif time.monotonic() - last_change > stall_s:
            raise RigError(f"no new state for {stall_s:g} s after {n} states "
                           f"({monitor.counts_text()} in); logs:\n"
                           + "\n".join(c.tail() for c in children))
    if guard.check(final=True):      # still there at the end
        raise RigError(guard.conflict)
    if cfg.record and recorder_stop_s is None:  # a separate reader: give it the run's tail
        spin_for(executor, 0.3)
    return recorder_stop_s


def _stop_all(children) -> list:
    """Stop the controller and simulator, then the recorder (last, so it sees everything)."""
    order = [c for c in children if c.name != "recorder"] + \
        [c for c in children if c.name == "recorder"]
    codes = {c.name: c.stop() for c in order}
    return [codes[c.name] for c in children]


def _counts(monitor) -> dict:
    for name, values in monitor.diagnostics.items():
        if name.endswith("commands"):
            return {k: values[k] for k in ("received", "rejected", "clamped", "dropped",
                                                "extra", "timeouts") if k in values}
    return {}
