"""A scenario offline: the compiled loop of :mod:`drill_twin.physics.loop`, in segments.

The run is the sequence the lockstep rig performs, period by period: before period k apply
``timeline.change(k)`` (``Plant.set_case`` for a new case, the new set-point for the
controller: :class:`~drill_twin.scenario.driver.PeriodDriver`, the simulator node's), sample
the state (and the sensors), let the controller answer, step the plant
``steps_per_period`` steps with that table torque held.

* Truth feedback and no sensors: between two changes nothing but the plant and the law runs,
  so each stretch is one call of the compiled closed loop
  (:meth:`~drill_twin.physics.loop.OutputBuffer.run`: the same kernel and control law the node
  and ``simulate()`` run).
* Sensors, or sensed or downhole feedback, or an autodriller: the sensors sample once per
  period in Python
  (:class:`~drill_twin.sensors.SensorBank`, the object the simulator node uses), the law
  is the same compiled ``control_step`` called once per period (on sensed feedback the
  surface channels, on downhole feedback the downhole ones: the bit speed is its speed), and
  the plant steps in the compiled loop with the torque held, as the node's ``Plant.step``.
  The scenario's autodriller (:class:`~drill_twin.control.Autodriller`) reads the same
  state at the period's start (the hook load and the weight on bit) and its block speed is
  held over the period (``u[1]``, the hoist), beside the torque.

Either way there is one plant step: ``plant_step``, called inside the loop's ``run_chunk``.
Importing this module makes ``simulate(scenario=...)`` hand over to :func:`run_scenario`.
"""

from __future__ import annotations

import numpy as np

from drill_twin.control.kernel import G_GEAR, N_CSTATE, N_GAINS, control_step
from drill_twin.physics.budget import check_run_memory, format_number
import drill_twin.physics.dispatch as dispatch
from drill_twin.physics.loop import (CHUNK_STEPS, MEMORY_ADVICE, OutputBuffer, torque_samples,
                                     whole_steps)
from drill_twin.physics.plant import Plant
from drill_twin.physics.result import COLUMNS, SimResult
from drill_twin.physics.simulate import register_scenario_runner
from drill_twin.scenario.driver import PeriodDriver
from drill_twin.scenario.loader import load_scenario
from drill_twin.scenario.model import Scenario
from drill_twin.scenario.trace import ScenarioTrace

#: a scenario's controller.feedback -> the sensor location the law reads (None: the truth)
FEEDBACK_LOCATION = {"truth": None, "sensed": "surface", "downhole": "downhole"}


def run_scenario(scenario, case=None, model=None, duration_s=None, dt_s: float = 1e-3,
                 output_dt_s=None, controller=None, table_torque_nm=None,
                 control_period_s=None, feedback: str | None = None,
                 progress=None) -> SimResult:
    """Run ``scenario`` (a :class:`~drill_twin.scenario.Scenario`, a path or a shipped name)
    offline; the arguments override the scenario's case (its ``case_overrides`` still
    apply), model, duration and controller hints. Without ``controller`` and ``table_torque_nm`` the scenario's ``controller.law``
    runs. Every controller gets the scenario's set-points. Returns a SimResult with
    ``scenario`` (a :class:`~drill_twin.scenario.trace.ScenarioTrace`) and ``sensed`` set."""
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if isinstance(case, (str, bytes)) or hasattr(case, "__fspath__"):
        from drill_twin.case import load_case
        case = load_case(case)
    model = sc.model if model is None else model
    plant_case = sc.case if case is None else sc.with_overrides(case)
    if controller is not None and table_torque_nm is not None:
        raise ValueError("give at most one of table_torque_nm and controller")
    if controller is None and table_torque_nm is None:
        controller = sc.make_controller(plant_case)
    timeline = sc.timeline(plant_case, control_period_s, duration_s, model, dt_s)
    plant = Plant(timeline.initial_case, model, dt_s)
    dt = plant.dt_s
    every = whole_steps(timeline.control_period_s, dt, "control_period_s")
    n_steps = timeline.n_periods * every
    out_every = 1 if output_dt_s is None else whole_steps(output_dt_s, dt, "output_dt_s")
    longest = timeline.case(timeline.n_periods - 1)      # drilling ahead only lengthens
    check_run_memory(longest, model, dt, n_steps // out_every + 1, len(COLUMNS),
                     what=f"simulating {format_number(timeline.duration_s)} s of scenario "
                          f"{sc.name} with an output step of {format_number(out_every * dt)} s",
                     advice=MEMORY_ADVICE)
    feedback = sc.controller.feedback if feedback is None else feedback
    if feedback not in FEEDBACK_LOCATION:
        raise ValueError(f"feedback must be one of {', '.join(FEEDBACK_LOCATION)}, got "
                         f"{feedback!r}")
    location = FEEDBACK_LOCATION[feedback]
    if location is not None and hasattr(controller, "inputs"):
        from drill_twin.sensors.channels import check_feedback, measurement_topic

        check_feedback(controller.name, controller.inputs, location,
                       measurement_topic(location))
    run = _Run(plant, timeline, every, out_every, controller, table_torque_nm, n_steps)
    run.autodriller = sc.make_autodriller(timeline.initial_case)
    if run.autodriller is not None:
        plant.require_axial("the scenario's autodriller")
    if sc.sensors is None and feedback == "truth" and run.autodriller is None:
        run.segments(progress)
        sensed = None
    else:
        from drill_twin.sensors import SensorLog, SensorModel

        sensors = sc.sensors or SensorModel()
        sensed = run.periods(sensors.bind(timeline.control_period_s),
                             SensorLog(timeline.control_period_s), location, progress)
        if sc.sensors is None and feedback == "truth":
            sensed = None                # period by period for the autodriller alone
    data = run.finish()
    trace = ScenarioTrace(sc.name, sc.source, timeline, dt, every, feedback, sc.score_from_s,
                          hoist_log=tuple(run.driver.hoist_log),
                          length_log=tuple(run.driver.length_log),
                          wob_setpoint_n=sc.wob_setpoint_n)
    extras = run.buffer.extras()
    if run.autodriller is not None:
        extras["hoist_speed_m_s"] = run.hoist_column(data[:, 0])
    meta = {} if run.autodriller is None else {"autodriller": run.autodriller.describe()}
    return SimResult.from_rows(data, case=timeline.initial_case, model=model, dt_s=dt,
                               controller=None if controller is None else controller.describe(),
                               scenario=trace, sensed=sensed, extras=extras or None, meta=meta)


class _Run:
    """The kernel arguments of one run and the loop over its periods."""

    def __init__(self, plant, timeline, every, out_every, controller, torque, n_steps):
        self.plant, self.timeline, self.every, self.out_every = plant, timeline, every, out_every
        self.torque_nm, self.n_steps = torque, n_steps
        self.buffer = OutputBuffer(plant, n_steps, out_every)
        self.kind, self.gains, self.cstate = -1, np.zeros(N_GAINS), np.zeros(N_CSTATE)
        if controller is not None:
            self.kind = controller.kind
            self.gains = controller.gains_vector(timeline.initial_case)
            self.cstate = controller.new_state()
        self.driver = PeriodDriver(timeline, plant)      # the simulator node's, too
        self.held = self.buffer.held
        self.autodriller = None          # the hoist's loop (drill_twin.control.Autodriller)
        self.hoist_m_s = np.zeros(0)     # its command per period

    def _torque(self, k0: int, n: int) -> np.ndarray:
        if self.kind >= 0:
            return np.zeros(1)
        return torque_samples(self.torque_nm, (k0 + np.arange(n) + 0.5) * self.plant.dt_s)

    def _chunk(self, k0, n, kind, torque, hoist=None) -> None:
        self.buffer.run(self.plant, k0, n, torque, kind, self.cstate, self.gains,
                        self.driver.setpoint_rad_s, self.every, hoist=hoist)

    def _hoist(self, k: int, period_s: float):
        """The autodriller's block speed for period k (None: no autodriller, held), from the
        state at the period's start, as the torque law reads it."""
        ad = self.autodriller
        if ad is None:
            return None
        p = self.plant
        if k == 0:
            self.hoist_m_s[0] = p.hoist_speed_m_s
        v = ad.update(p.hook_load_n, p.weight_on_bit_n, period_s)
        self.hoist_m_s[k + 1] = v
        return np.array([v])

    def hoist_column(self, time_s) -> np.ndarray:
        """The block speed in force at each output row, as ``/drill/axial_states`` gives it:
        the one held over the period that ends there (at t = 0 the case's)."""
        steps = np.rint(np.asarray(time_s) / self.plant.dt_s).astype(np.int64)
        return self.hoist_m_s[np.minimum(-(-steps // self.every), self.timeline.n_periods)]

    def segments(self, progress) -> None:
        """Closed loop on the truth: one compiled call per stretch without changes."""
        tl, k = self.timeline, 0
        while k < tl.n_periods:
            self.driver.apply(k)
            end = min(self.driver.next_change, tl.n_periods)
            step, stop = k * self.every, end * self.every
            while step < stop:
                n = min(CHUNK_STEPS, stop - step)
                self._chunk(step, n, self.kind, self._torque(step, n))
                step += n
                if progress is not None:
                    progress(step / self.n_steps)
            k = end
        self.last_u = self.held[0] if self.kind >= 0 else None

    def periods(self, bank, log, location: str | None, progress):
        """One period at a time: sensors, then the law (on the truth, or on the channels of
        ``location``), then the plant with the torque held."""
        p, tl, every = self.plant, self.timeline, self.every
        period_s = every * p.dt_s
        report = max(1, CHUNK_STEPS // every)
        w_rt = p.layout.table_speed_rad_s
        u = 0.0
        self.hoist_m_s = np.zeros(tl.n_periods + 1)
        for k in range(tl.n_periods):
            self.driver.apply(k)
            log.add(bank.observe(k, p))          # each channel reads its plant signal
            hoist = self._hoist(k, period_s)
            if self.kind >= 0:
                if location is None:
                    surface, _ = dispatch.plant_outputs(*p.kernel_args())
                    speed, torque = p.state[w_rt], surface
                else:
                    speed, torque = bank.feedback_at(location)
                motor = control_step(self.kind, self.cstate, self.gains,
                                     self.driver.setpoint_rad_s,
                                     speed, torque, period_s)
                u = self.gains[G_GEAR] * motor
                table = np.array([u])
            else:
                table = self._torque(k * every, every)
            self._chunk(k * every, every, -1, table, hoist)
            if progress is not None and (k + 1) % report == 0:
                progress((k + 1) / tl.n_periods)
        if progress is not None:
            progress(1.0)
        self.last_u = u if self.kind >= 0 else None
        return log.record()

    def finish(self) -> np.ndarray:
        """The final row (state after the last step), as ``simulate()`` writes it."""
        p = self.plant
        last_u = self.last_u if self.last_u is not None else float(torque_samples(
            self.torque_nm, np.array([(self.n_steps + 0.5) * p.dt_s]))[-1])
        return self.buffer.finish(p, last_u)


register_scenario_runner(run_scenario)
