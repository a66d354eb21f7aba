"""The offline driver: a compiled loop over the one plant step, open or closed loop.

``simulate()`` runs in chunks so that long runs show progress, stop on Ctrl-C between
chunks and keep only every ``output_dt_s`` sample in memory.
"""

from __future__ import annotations

import math
import numbers
from typing import Callable

import numpy as np

from drill_twin.compiled import njit
from drill_twin.control.kernel import G_GEAR, N_CSTATE, N_GAINS, control_step
from drill_twin.physics.budget import check_run_memory, format_number
from drill_twin.physics.layout import IX_TH_B, IX_TH_RT, IX_W_B, IX_W_RT
from drill_twin.physics.plant import DEFAULT_DT_S, Plant, check_dt, plant_outputs, plant_step
from drill_twin.physics.result import (COL_T, COL_T_AB, COL_T_RT, COL_T_SURF, COL_TH_B,
                                       COL_TH_RT, COL_W_B, COL_W_RT, COLUMNS, SimResult)

CHUNK_STEPS = 250_000
MEMORY_ADVICE = "keep fewer samples (a larger output_dt_s) or simulate a shorter duration_s"


@njit
def _write_row(out, i, model, x, hist, p, t, table_torque, idx):
    """Row ``i`` of ``out`` (columns ``COL_*``) at time ``t``; ``idx``: the state layout."""
    surface, bit = plant_outputs(model, x, hist, p)
    out[i, COL_T] = t
    out[i, COL_W_RT] = x[idx[IX_W_RT]]
    out[i, COL_W_B] = x[idx[IX_W_B]]
    out[i, COL_T_AB] = bit
    out[i, COL_T_SURF] = surface
    out[i, COL_T_RT] = table_torque
    out[i, COL_TH_RT] = x[idx[IX_TH_RT]]
    out[i, COL_TH_B] = x[idx[IX_TH_B]]


@njit
def run_chunk(model, x, hist, p, idx, dt_s, k0, n_steps, torque, ctrl_kind, cstate, gains,
              setpoint_rad_s, ctrl_every, held, out_every, out, row):
    """Advance ``n_steps`` steps from global step ``k0``; return the next output row.

    ``idx``: the plant's state layout (:meth:`~drill_twin.physics.layout.StateLayout.as_array`).
    Open loop (``ctrl_kind < 0``): step j uses ``torque[j]`` (or ``torque[0]`` if it has one
    element) as the drive input: the table torque, or the table speed at the end of the step
    when the plant's table speed is prescribed (:mod:`drill_twin.physics.replay`). Closed
    loop: every ``ctrl_every`` steps the law reads the state and the held table torque
    ``held[0]`` is updated (zero-order hold), as the lockstep rig does.
    """
    # countdowns instead of k % every: integer division is a large part of a step's cost
    to_ctrl = (-k0) % ctrl_every
    to_out = (-k0) % out_every
    constant = torque.shape[0] == 1
    u = torque[0]
    for j in range(n_steps):
        if ctrl_kind >= 0:
            if to_ctrl == 0:
                surface, _ = plant_outputs(model, x, hist, p)
                motor = control_step(ctrl_kind, cstate, gains, setpoint_rad_s, x[idx[IX_W_RT]],
                                     surface, ctrl_every * dt_s)
                held[0] = gains[G_GEAR] * motor
                to_ctrl = ctrl_every
            to_ctrl -= 1
            u = held[0]
        elif not constant:
            u = torque[j]
        if to_out == 0:
            _write_row(out, row, model, x, hist, p, (k0 + j) * dt_s, u, idx)
            row += 1
            to_out = out_every
        to_out -= 1
        plant_step(model, x, hist, p, u, dt_s)
    return row


def _is_number(value) -> bool:
    """A real, finite number (numpy scalars included, booleans not)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)) \
        and math.isfinite(value)


def _steps(value_s: float, dt_s: float, what: str) -> int:
    if not (_is_number(value_s) and value_s > 0):
        raise ValueError(f"{what} must be a positive number of seconds, got {value_s!r}")
    if not math.isfinite(value_s / dt_s):
        raise ValueError(f"{what}={value_s:g} s is too many steps of dt_s={dt_s:g} s")
    n = int(round(value_s / dt_s))
    if n < 1 or abs(n * dt_s - value_s) > 1e-6 * max(value_s, dt_s):
        raise ValueError(f"{what}={value_s:g} s must be a whole number of steps of dt_s={dt_s:g} s")
    return n


def _torque_samples(torque, t: np.ndarray) -> np.ndarray:
    if callable(torque):
        try:
            vals = np.asarray(torque(t), dtype=float)
            if vals.shape != t.shape:
                raise ValueError
        except (TypeError, ValueError):
            try:
                vals = np.array([float(torque(float(ti))) for ti in t])
            except (TypeError, ValueError) as exc:
                raise ValueError(f"table_torque_nm(t) must return a number of N m for a time "
                                 f"in s: {exc}") from None
    else:
        vals = np.array([float(torque)])
    if not np.all(np.isfinite(vals)):
        raise ValueError("table_torque_nm produced a non-finite value")
    return vals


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
             progress: Callable[[float], None] | None = None, scenario=None) -> SimResult:
    """Run one case from rest and return a :class:`SimResult` (SI arrays).

    ``case``: a :class:`~drill_twin.case.Case` or a shipped name / YAML path.
    ``model``: ``"lumped"`` or ``"distributed"``.
    ``table_torque_nm``: the rotary-table torque T_rt = n T_m [N m], a number or a function of
    time, sampled at the middle of each step, ``T(t_k + dt/2)``, and held over the step (so a
    smooth T(t) keeps the step second-order; ``table_torque_nm`` in the result is that held
    value, on the row of the step's start). Give it, or a ``controller`` (a law from
    :mod:`drill_twin.control`) updated every ``control_period_s`` from the table speed and the
    surface pipe torque.
    ``output_dt_s``: keep one sample per this interval (a multiple of ``dt_s``; default every
    step). ``progress`` is called with the fraction done after each chunk.
    ``scenario``: a :class:`~drill_twin.scenario.Scenario`, a scenario file or a shipped name;
    its case, model, duration, control period and controller law replace the defaults (not
    the arguments given), and its events change the run
    (:func:`drill_twin.scenario.offline.run_scenario`).
    """
    if scenario is not None:
        from drill_twin.scenario.offline import run_scenario

        return run_scenario(scenario, case, _given(model), _given(duration_s), dt_s,
                            output_dt_s, controller, table_torque_nm, _given(control_period_s),
                            progress=progress)
    if case is None:
        raise ValueError("give a case (or a scenario)")
    model, duration_s, control_period_s = _value(model), _value(duration_s), \
        _value(control_period_s)
    if isinstance(case, (str, bytes)) or hasattr(case, "__fspath__"):
        from drill_twin.case import load_case
        case = load_case(case)
    if (table_torque_nm is None) == (controller is None):
        raise ValueError("give exactly one of table_torque_nm and controller")
    if table_torque_nm is not None and not callable(table_torque_nm):
        if not _is_number(table_torque_nm):
            raise ValueError(f"table_torque_nm must be a finite number [N m], "
                             f"got {table_torque_nm!r}")
    dt = check_dt(case, model, dt_s)
    n_steps = _steps(duration_s, dt, "duration_s")
    out_every = 1 if output_dt_s is None else _steps(output_dt_s, dt, "output_dt_s")
    ctrl_every = _steps(control_period_s, dt, "control_period_s") if controller else 1
    check_run_memory(case, model, dt, n_steps // out_every + 1, len(COLUMNS),
                     what=f"simulating {format_number(duration_s)} s of {case.case_name} "
                          f"with an output step of {format_number(out_every * dt)} s",
                     advice=MEMORY_ADVICE)
    plant = Plant(case, model, dt)
    out = np.empty((n_steps // out_every + 1, len(COLUMNS)))
    idx = plant.layout.as_array()
    kind, gains, cstate, setpoint = -1, np.zeros(N_GAINS), np.zeros(N_CSTATE), 0.0
    if controller is not None:
        kind, gains, cstate = controller.kind, controller.gains_vector(case), controller.new_state()
        setpoint = controller.setpoint_rad_s
    held = np.zeros(1)
    row, k = 0, 0
    while k < n_steps:
        n = min(CHUNK_STEPS, n_steps - k)
        torque = np.zeros(1) if controller is not None else \
            _torque_samples(table_torque_nm, (k + np.arange(n) + 0.5) * dt)
        row = run_chunk(*plant.kernel_args(), idx, dt, k, n, torque, kind, cstate, gains,
                        setpoint, ctrl_every, held, out_every, out, row)
        plant.count_steps(n)
        k += n
        if progress is not None:
            progress(k / n_steps)
    last_u = held[0] if controller is not None else float(
        _torque_samples(table_torque_nm, np.array([(n_steps + 0.5) * dt]))[-1])
    if n_steps % out_every == 0:
        _write_row(out, row, *plant.kernel_args(), n_steps * dt, last_u, idx)
        row += 1
    return SimResult.from_rows(out[:row], case=case, model=model, dt_s=dt,
                               controller=None if controller is None else controller.describe())
