"""The offline driver: ``simulate()``, a run of the compiled loop (:mod:`drill_twin.physics.loop`)
over the one plant step, open or closed loop.

It runs in chunks so that long runs show progress, stop on Ctrl-C between chunks and keep
only every ``output_dt_s`` sample in memory.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from drill_twin.case import load_case
from drill_twin.physics.budget import check_run_memory, format_number
from drill_twin.physics.loop import (CHUNK_STEPS, MEMORY_ADVICE, OutputBuffer, hoist_samples,
                                     is_number, torque_samples, whole_steps)
from drill_twin.physics.plant import DEFAULT_DT_S, Plant, check_dt
from drill_twin.physics.result import COLUMNS, SimResult

# The scenario runner: set by drill_twin.scenario.offline when it is imported (the scenario
# layer sits above physics, which never imports it); simulate(scenario=...) hands over to it.
SCENARIO_RUNNER: list = []


def register_scenario_runner(runner) -> None:
    """Make ``simulate(scenario=...)`` call ``runner(scenario, case, model, duration_s,
    dt_s, output_dt_s, controller, table_torque_nm, control_period_s, progress=...)``."""
    SCENARIO_RUNNER[:] = [runner]


class _ScenarioOr:
    """A default that a scenario replaces (``simulate(scenario=...)``); shown as such."""

    def __init__(self, value):
        self.value = value

    def __repr__(self):
        return f"{self.value!r} (or the scenario's)"


def _given(value):
    """The argument, or None when it was left at its scenario-replaceable default."""
    return None if isinstance(value, _ScenarioOr) else value


def _value(value):
    return value.value if isinstance(value, _ScenarioOr) else value


def simulate(case=None, model: str = _ScenarioOr("distributed"),
             table_torque_nm: float | Callable | None = None,
             duration_s: float = _ScenarioOr(60.0), dt_s: float = DEFAULT_DT_S,
             output_dt_s: float | None = None, controller=None,
             control_period_s: float = _ScenarioOr(0.01),
             progress: Callable[[float], None] | None = None, scenario=None,
             hoist_speed_m_s: float | Callable | None = None, autodriller=None) -> SimResult:
    """Run one case from rest and return a :class:`SimResult` (SI arrays).

    ``case``: a :class:`~drill_twin.case.Case` or a shipped name / YAML path.
    ``model``: ``"lumped"`` or ``"distributed"``.
    ``table_torque_nm``: the rotary-table torque T_rt = n T_m [N m], a number or a function of
    time, sampled at the middle of each step, ``T(t_k + dt/2)``, and held over the step (so a
    smooth T(t) keeps the step second-order; ``table_torque_nm`` in the result is that held
    value, on the row of the step's start). Give it, or a ``controller`` (a law from
    :mod:`drill_twin.control`) updated every ``control_period_s`` from the table speed and the
    surface pipe torque.
    ``hoist_speed_m_s``: with axial dynamics, the hoist's block speed [m/s, down positive],
    a number or a function of time sampled and held like the table torque (a series:
    ``lambda t: np.interp(t, times_s, speeds_m_s)``); None holds the case's
    ``block_speed_m_s``, and so does giving that very number, bit for bit. A ValueError for a
    run without axial dynamics.
    ``autodriller``: with axial dynamics, the hoist's loop (a
    :class:`~drill_twin.control.Autodriller`) instead of ``hoist_speed_m_s``: every
    ``control_period_s`` it reads the hook load and the weight on bit and its block speed is
    held over the period (:mod:`drill_twin.physics.hoist_loop`); the result's extras add its
    command, ``hoist_speed_m_s``.
    ``output_dt_s``: keep one sample per this interval (a multiple of ``dt_s``; default every
    step). ``progress`` is called with the fraction done after each chunk.
    ``scenario``: a :class:`~drill_twin.scenario.Scenario`, a scenario file or a shipped name;
    its case, model, duration, control period and controller law replace the defaults (not
    the arguments given), and its events change the run
    (``drill_twin.scenario.offline.run_scenario``, which registers itself here).
    """
    if scenario is not None:
        if autodriller is not None:
            raise ValueError("simulate(scenario=...) takes the autodriller from the scenario "
                             "file (its autodriller block)")
        if hoist_speed_m_s is not None:
            raise ValueError("simulate(scenario=...) takes the hoist from the scenario's events "
                             "(hoist_speed_m_s is for a run without a scenario)")
        if not SCENARIO_RUNNER:
            raise ValueError("simulate(scenario=...) needs drill_twin.scenario: load the "
                             "scenario with drill_twin.scenario.load_scenario()")
        return SCENARIO_RUNNER[0](scenario, case, _given(model), _given(duration_s), dt_s,
                                  output_dt_s, controller, table_torque_nm,
                                  _given(control_period_s), progress=progress)
    if case is None:
        raise ValueError("give a case (or a scenario)")
    model, duration_s, control_period_s = _value(model), _value(duration_s), \
        _value(control_period_s)
    if isinstance(case, (str, bytes)) or hasattr(case, "__fspath__"):
        case = load_case(case)
    if (table_torque_nm is None) == (controller is None):
        raise ValueError("give exactly one of table_torque_nm and controller")
    if table_torque_nm is not None and not callable(table_torque_nm):
        if not is_number(table_torque_nm):
            raise ValueError(f"table_torque_nm must be a finite number [N m], "
                             f"got {table_torque_nm!r}")
    dt = check_dt(case, model, dt_s)
    n_steps = whole_steps(duration_s, dt, "duration_s")
    out_every = 1 if output_dt_s is None else whole_steps(output_dt_s, dt, "output_dt_s")
    if autodriller is not None and hoist_speed_m_s is not None:
        raise ValueError("give at most one of hoist_speed_m_s and autodriller")
    ctrl_every = whole_steps(control_period_s, dt, "control_period_s") \
        if controller or autodriller else 1
    check_run_memory(case, model, dt, n_steps // out_every + 1, len(COLUMNS),
                     what=f"simulating {format_number(duration_s)} s of {case.case_name} "
                          f"with an output step of {format_number(out_every * dt)} s",
                     advice=MEMORY_ADVICE)
    plant = Plant(case, model, dt)
    if hoist_speed_m_s is not None:
        plant.require_axial("hoist_speed_m_s")
        hoist_samples(hoist_speed_m_s, np.array([0.5 * dt]))   # a bad one fails before the run
    buf = OutputBuffer(plant, n_steps, out_every)
    kind, gains, cstate, setpoint = -1, None, None, 0.0
    if controller is not None:
        kind, gains, cstate = controller.kind, controller.gains_vector(case), controller.new_state()
        setpoint = controller.setpoint_rad_s
    if autodriller is not None:
        from drill_twin.physics.hoist_loop import run_with_autodriller

        return run_with_autodriller(plant, buf, autodriller, n_steps, ctrl_every,
                                    table_torque_nm, (kind, cstate, gains, setpoint), progress,
                                    controller=None if controller is None
                                    else controller.describe())
    k = 0
    while k < n_steps:
        n = min(CHUNK_STEPS, n_steps - k)
        torque = np.zeros(1) if controller is not None else \
            torque_samples(table_torque_nm, (k + np.arange(n) + 0.5) * dt)
        hoist = hoist_samples(hoist_speed_m_s, (k + np.arange(n) + 0.5) * dt) \
            if callable(hoist_speed_m_s) or k == 0 else None
        buf.run(plant, k, n, torque, kind, cstate, gains, setpoint, ctrl_every, hoist)
        k += n
        if progress is not None:
            progress(k / n_steps)
    last_u = buf.held[0] if controller is not None else float(
        torque_samples(table_torque_nm, np.array([(n_steps + 0.5) * dt]))[-1])
    return SimResult.from_rows(buf.finish(plant, last_u), case=case, model=model, dt_s=dt,
                               controller=None if controller is None else controller.describe(),
                               extras=buf.extras() or None)
