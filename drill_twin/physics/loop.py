"""The chunked offline loop and its output buffer: one home for every offline run.

``simulate()``, a scenario run (:mod:`drill_twin.scenario.offline`) and the prescribed-speed
replay (:mod:`drill_twin.physics.prescribed`) all run the plant through :func:`run_chunk`, the
compiled loop over the one :func:`~drill_twin.physics.dispatch.plant_step`, into an
:class:`OutputBuffer` whose rows have the columns :data:`~drill_twin.physics.result.COLUMNS`.
Runs go in chunks of at most :data:`CHUNK_STEPS`, so that long runs show progress, stop on
Ctrl-C between chunks and keep only every ``out_every``-th sample in memory.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from drill_twin.compiled import njit
from drill_twin.control.kernel import G_GEAR, N_CSTATE, N_GAINS, control_step
import drill_twin.physics.dispatch as dispatch
from drill_twin.physics.models.contract import IX_TH_B, IX_TH_RT, IX_W_B, IX_W_RT
from drill_twin.physics.result import (COL_T, COL_T_AB, COL_T_RT, COL_T_SURF, COL_TH_B,
                                       COL_TH_RT, COL_W_B, COL_W_RT, COLUMNS)

CHUNK_STEPS = 250_000
MEMORY_ADVICE = "keep fewer samples (a larger output_dt_s) or simulate a shorter duration_s"


@njit
def write_row(out, i, model, x, hist, p, t, table_torque, idx):
    """Row ``i`` of ``out`` (columns ``COL_*``) at time ``t``; ``idx``: the state layout."""
    surface, bit = dispatch.plant_outputs(model, x, hist, p)
    out[i, COL_T] = t
    out[i, COL_W_RT] = x[idx[IX_W_RT]]
    out[i, COL_W_B] = x[idx[IX_W_B]]
    out[i, COL_T_AB] = bit
    out[i, COL_T_SURF] = surface
    out[i, COL_T_RT] = table_torque
    out[i, COL_TH_RT] = x[idx[IX_TH_RT]]
    out[i, COL_TH_B] = x[idx[IX_TH_B]]


@njit
def write_extra(extra, i, model, x, hist, p):
    """Row ``i`` of ``extra``: the model's extra outputs (its contract's ``extra_outputs``;
    ``extra`` has no columns for a model without any)."""
    if extra.shape[1] > 0:
        dispatch.plant_extra(model, x, hist, p, extra[i])


@njit
def run_chunk(model, x, hist, p, u, idx, dt_s, k0, n_steps, drive, hoist, ctrl_kind, cstate,
              gains, setpoint_rad_s, ctrl_every, held, out_every, out, row, extra):
    """Advance ``n_steps`` steps from global step ``k0``; return the next output row.

    ``u``: the plant's drive inputs (:attr:`~drill_twin.physics.plant.Plant.inputs`; the loop
    sets ``u[0]``, and ``u[1]`` from ``hoist``: empty, the hoist speed stays as it is; one
    element, held from the first step; else step j uses ``hoist[j]``, the block speed [m/s]
    over that step); ``idx``: the plant's state layout
    (:meth:`~drill_twin.physics.models.contract.StateLayout.as_array`); ``extra``: the rows of
    the model's extra outputs, written beside ``out``.
    Open loop (``ctrl_kind < 0``): step j uses ``drive[j]`` (or ``drive[0]`` if it has one
    element) as the top input: the table torque, or the table speed at the end of the step
    when the plant's table speed is prescribed (:mod:`drill_twin.physics.prescribed`). Closed
    loop: every ``ctrl_every`` steps the law reads the state and the held table torque
    ``held[0]`` is updated (zero-order hold), as the lockstep rig does.
    """
    # countdowns instead of k % every: integer division is a large part of a step's cost
    to_ctrl = (-k0) % ctrl_every
    to_out = (-k0) % out_every
    constant = drive.shape[0] == 1
    v = drive[0]
    n_hoist = hoist.shape[0]
    if n_hoist == 1:
        u[1] = hoist[0]
    for j in range(n_steps):
        if ctrl_kind >= 0:
            if to_ctrl == 0:
                surface, _ = dispatch.plant_outputs(model, x, hist, p)
                motor = control_step(ctrl_kind, cstate, gains, setpoint_rad_s, x[idx[IX_W_RT]],
                                     surface, ctrl_every * dt_s)
                held[0] = gains[G_GEAR] * motor
                to_ctrl = ctrl_every
            to_ctrl -= 1
            v = held[0]
        elif not constant:
            v = drive[j]
        if to_out == 0:
            write_row(out, row, model, x, hist, p, (k0 + j) * dt_s, v, idx)
            write_extra(extra, row, model, x, hist, p)
            row += 1
            to_out = out_every
        to_out -= 1
        u[0] = v
        if n_hoist > 1:
            u[1] = hoist[j]
        dispatch.plant_step(model, x, hist, p, u, dt_s)
    return row


def is_number(value) -> bool:
    """A real, finite number (numpy scalars included, booleans not)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)) \
        and math.isfinite(value)


def whole_steps(value_s: float, dt_s: float, what: str) -> int:
    """``value_s`` as a whole number of steps of ``dt_s``; ValueError naming ``what``."""
    if not (is_number(value_s) and value_s > 0):
        raise ValueError(f"{what} must be a positive number of seconds, got {value_s!r}")
    if not math.isfinite(value_s / dt_s):
        raise ValueError(f"{what}={value_s:g} s is too many steps of dt_s={dt_s:g} s")
    n = int(round(value_s / dt_s))
    if n < 1 or abs(n * dt_s - value_s) > 1e-6 * max(value_s, dt_s):
        raise ValueError(f"{what}={value_s:g} s must be a whole number of steps of dt_s={dt_s:g} s")
    return n


def torque_samples(torque, t: np.ndarray) -> np.ndarray:
    """A table torque (a number, or a function of time in s) sampled at the times ``t``
    (one value for a number); ValueError for a function that does not give finite N m."""
    return input_samples(torque, t, "table_torque_nm", "N m")


def hoist_samples(hoist, t: np.ndarray) -> np.ndarray:
    """A hoist speed (None: held as it is; a number; a function of time in s) sampled at
    the times ``t``, as :func:`run_chunk` reads ``hoist`` (empty for None)."""
    if hoist is None:
        return np.zeros(0)
    return input_samples(hoist, t, "hoist_speed_m_s", "m/s")


def input_samples(value, t: np.ndarray, name: str, unit: str) -> np.ndarray:
    """A drive input ``name`` (a number, or a function of time in s) sampled at the times
    ``t`` (one value for a number); ValueError for a function that does not give finite
    ``unit``."""
    if callable(value):
        try:
            vals = np.asarray(value(t), dtype=float)
            if vals.shape != t.shape:
                raise ValueError
        except (TypeError, ValueError):
            try:
                vals = np.array([float(value(float(ti))) for ti in t])
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{name}(t) must return a number of {unit} for a time "
                                 f"in s: {exc}") from None
    else:
        try:
            vals = np.array([float(value)])
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a number of {unit} or a function of time in s, "
                             f"got {value!r}") from None
    if not np.all(np.isfinite(vals)):
        raise ValueError(f"{name} produced a non-finite value")
    return vals


class OutputBuffer:
    """The rows of one offline run (columns :data:`COLUMNS`), one every ``out_every`` steps
    of ``n_steps``, and the chunks of :func:`run_chunk` that fill them from a plant.

    Closed loop: give the law's ``kind`` (>= 0), ``gains``, state ``cstate`` and
    ``ctrl_every`` (steps per control period) to :meth:`run`; the held table torque is
    :attr:`held` ``[0]``.
    """

    def __init__(self, plant, n_steps: int, out_every: int = 1):
        self.n_steps, self.out_every = int(n_steps), int(out_every)
        self.out = np.empty((self.n_steps // self.out_every + 1, len(COLUMNS)))
        self.extra_names = plant.spec.extra_outputs
        self.extra = np.empty((self.out.shape[0], len(self.extra_names)))
        self.idx = plant.layout.as_array()
        self.held = np.zeros(1)
        self.row = 0

    def run(self, plant, k0: int, n: int, drive: np.ndarray, kind: int = -1, cstate=None,
            gains=None, setpoint_rad_s: float = 0.0, ctrl_every: int = 1,
            hoist: np.ndarray | None = None) -> None:
        """Steps ``k0 .. k0 + n`` of ``plant`` (open loop on ``drive``, or closed loop;
        ``hoist``: the block speeds, as :func:`run_chunk` reads them, None: held)."""
        cstate = np.zeros(N_CSTATE) if cstate is None else cstate
        gains = np.zeros(N_GAINS) if gains is None else gains
        hoist = np.zeros(0) if hoist is None else np.asarray(hoist, dtype=np.float64)
        if hoist.size and not plant.axial:
            plant.require_axial("a hoist speed")
        self.row = run_chunk(*plant.kernel_args(), plant.inputs, self.idx, plant.dt_s, k0, n,
                             drive, hoist, kind, cstate, gains, setpoint_rad_s, ctrl_every,
                             self.held, self.out_every, self.out, self.row, self.extra)
        plant.count_steps(n, plant.dt_s * float(hoist.sum()) if hoist.size > 1 else None)

    def finish(self, plant, last_drive: float) -> np.ndarray:
        """The rows, with the final one (the state after the last step, ``last_drive`` in its
        drive column) if the last step is on the output grid."""
        if self.n_steps % self.out_every == 0:
            write_row(self.out, self.row, *plant.kernel_args(), self.n_steps * plant.dt_s,
                      last_drive, self.idx)
            write_extra(self.extra, self.row, *plant.kernel_args())
            self.row += 1
        return self.out[:self.row]

    def extras(self) -> dict[str, np.ndarray]:
        """The model's extra outputs by name, one value per row (after :meth:`finish`); an
        output that is NaN throughout (not computed in this run, say the axial ones with
        the axial side off) is left out."""
        cols = {name: self.extra[:self.row, i] for i, name in enumerate(self.extra_names)}
        return {name: c for name, c in cols.items() if not np.all(np.isnan(c))}
