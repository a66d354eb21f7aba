"""Field-data replay: drive the top of the string with a recorded table speed.

The plant runs with the ``table_speed`` boundary (:mod:`drill_twin.physics.drive`) through
the same compiled loop as :func:`~drill_twin.physics.simulate` (its open-loop chunk runner
over the one :func:`~drill_twin.physics.plant.plant_step`), and predicts the pipe torque at
the surface, to be held against the recorded one.

The recorded speed is taken at the end of each step, linearly interpolated between the
samples (used as they are when the samples fall on the step grid). The string starts in the
steady state of the first sample: table and bit at the first recorded speed, the pipe
uniformly twisted to carry ``start_torque_nm`` (the first recorded surface torque), the bit
stuck if that speed is zero. A run recorded from rest therefore starts exactly as
``simulate()`` does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drill_twin.control.kernel import N_CSTATE, N_GAINS
from drill_twin.physics import distributed as dl
from drill_twin.physics import lumped as lm
from drill_twin.physics.budget import check_run_memory
from drill_twin.physics import multi_section as ms
from drill_twin.physics import string_layout as sl
from drill_twin.physics.plant import LUMPED, MULTI_SECTION, Plant, plant_outputs, plant_step
from drill_twin.physics.result import COLUMNS, SimResult
from drill_twin.physics.simulate import CHUNK_STEPS, _write_row, run_chunk

COL_DRIVE = COLUMNS.index("table_torque_nm")


@dataclass(frozen=True)
class SpeedDrive:
    """A prescribed table speed on the step grid: ``speeds[j]`` is w_rt at the end of step j
    (time ``start_s + (j + 1) dt_s``) [rad/s]; the run starts at ``start_speed_rad_s`` with the
    pipe carrying ``start_torque_nm``."""

    start_s: float
    dt_s: float
    speeds: np.ndarray
    start_speed_rad_s: float
    start_torque_nm: float

    @property
    def n_steps(self) -> int:
        return int(self.speeds.size)


def speed_drive(time_s, table_speed_rad_s, dt_s: float, start_torque_nm: float = 0.0,
                sample_period_s: float | None = None) -> SpeedDrive:
    """Put a uniformly sampled table speed on the step grid of ``dt_s`` (as many whole steps
    as the samples span)."""
    t = np.asarray(time_s, dtype=float)
    w = np.asarray(table_speed_rad_s, dtype=float)
    period = (t[-1] - t[0]) / (t.size - 1) if sample_period_s is None else sample_period_s
    n_steps = int(math.floor((t[-1] - t[0]) / dt_s * (1 + 1e-12)))
    if n_steps < 1:
        raise ValueError(f"the recorded speed spans {t[-1] - t[0]:g} s, less than one step of "
                         f"{dt_s:g} s")
    if period == dt_s:
        speeds = w[1:n_steps + 1].copy()           # samples on the step grid: as they are
    else:
        speeds = np.interp(t[0] + dt_s * np.arange(1, n_steps + 1), t, w)
    return SpeedDrive(float(t[0]), float(dt_s), speeds, float(w[0]), float(start_torque_nm))


def _start_steady(plant: Plant, speed: float, torque: float) -> None:
    """Table and bit at ``speed``, the pipe uniformly carrying ``torque``."""
    stuck = 1.0 if speed == 0.0 else 0.0
    if plant.model_id == MULTI_SECTION:
        x, hist = multi_section_steady(plant.string_layout, speed, torque)
        plant.state[:], plant.history[:] = x, hist
        return
    if plant.model_id == LUMPED:
        x = plant.state
        x[lm.W_RT] = x[lm.W_B] = speed
        x[lm.TWIST] = torque / plant.params[lm.K_DP]
        x[lm.STUCK] = stuck
    else:
        x, xi = plant.state, plant.params[dl.XI]
        x[dl.W_RT] = x[dl.W_B] = speed
        x[dl.STUCK] = stuck
        plant.history[dl.DOWN, :] = torque + xi * speed
        plant.history[dl.UP, :] = torque - xi * speed


def multi_section_steady(layout, speed: float, torque: float):
    """A multi_section (state, history) turning steadily at ``speed`` with ``torque`` at the
    surface: every sub-line at that speed, each carrying the surface torque less the string
    damping and the wall friction above it (sliding: the Coulomb torque; at rest the nodes
    stand and hold the torque unchanged), the bit at that speed (stuck at rest)."""
    x, hist = sl.initial_state(layout)
    n, mode = layout.n_lines, float(np.sign(speed))
    line_torque = np.empty(n)
    line_torque[0] = torque - layout.top_damping * speed
    loss = layout.node_damping[1:] * speed + mode * layout.node_coulomb_nm[1:]
    line_torque[1:] = line_torque[0] - np.cumsum(loss)
    hist[:, :n] = line_torque + layout.impedance * speed
    hist[:, n:] = line_torque - layout.impedance * speed
    x[ms.W_RT] = x[ms.W_B] = speed
    x[ms.STUCK] = 1.0 if speed == 0.0 else 0.0
    x[ms.MODES + 1:] = mode
    return x, hist


def distributed_start(case, dt_s: float, table_speed_rad_s: float, bit_speed_rad_s: float,
                      down_wave, up_wave):
    """A D-L state (state, history) from the waves along the pipe (a reconstructed start).

    ``down_wave(age_s)`` / ``up_wave(age_s)``: the wave emitted at the top / at the bit
    ``age_s`` ago [N m] (vectorised over ages). The bit is stuck if its speed is zero.
    """
    delay = case.wave_travel_time_s / dt_s
    x, hist = dl.distributed_initial_state(delay)
    ages = np.arange(hist.shape[1]) * dt_s
    hist[dl.DOWN, (-np.arange(ages.size)) % ages.size] = down_wave(ages)   # head 0 = age 0
    hist[dl.UP, (-np.arange(ages.size)) % ages.size] = up_wave(ages)
    x[dl.W_RT], x[dl.W_B] = table_speed_rad_s, bit_speed_rad_s
    x[dl.STUCK] = 1.0 if bit_speed_rad_s == 0.0 else 0.0
    x[dl.HEAD] = 0
    return x, hist


def replay_table_speed(case, model: str, drive: SpeedDrive, output_every: int = 1,
                       progress=None, start=None) -> SimResult:
    """Run ``case`` under ``model`` with the table speed prescribed by ``drive``.

    ``start``: (state, history) to begin from (say :func:`distributed_start`), else the
    steady state of ``drive``'s first sample. Returns a :class:`SimResult` whose time axis
    starts at ``drive.start_s``; its ``surface_torque_nm`` is the predicted pipe torque at
    the surface. The table torque is not an input here, so its column holds NaN.
    """
    plant = _plant(case, model, drive, start)
    n = drive.n_steps
    check_run_memory(case, model, plant.dt_s, n // output_every + 1, len(COLUMNS),
                     what=f"a {n * plant.dt_s:g} s replay",
                     advice="keep fewer samples or replay a shorter run")
    out = np.empty((n // output_every + 1, len(COLUMNS)))
    idx = plant.layout.as_array()
    gains, cstate, held = np.zeros(N_GAINS), np.zeros(N_CSTATE), np.zeros(1)
    row = k = 0
    while k < n:
        m = min(CHUNK_STEPS, n - k)
        row = run_chunk(*plant.kernel_args(), idx, plant.dt_s, k, m, drive.speeds[k:k + m], -1,
                        cstate, gains, 0.0, 1, held, output_every, out, row)
        plant.count_steps(m)
        k += m
        if progress is not None:
            progress(k / n)
    if n % output_every == 0:
        _write_row(out, row, *plant.kernel_args(), n * plant.dt_s, math.nan, idx)
        row += 1
    data = out[:row]
    data[:, 0] += drive.start_s
    data[:, COL_DRIVE] = math.nan
    return SimResult.from_rows(data, case=case, model=model, dt_s=plant.dt_s,
                               meta={"drive": "table_speed"})


def _plant(case, model, drive, start):
    plant = Plant(case, model, drive.dt_s, drive="table_speed")
    if start is None:
        _start_steady(plant, drive.start_speed_rad_s, drive.start_torque_nm)
    else:
        if start[0].shape != plant.state.shape or start[1].shape != plant.history.shape:
            raise ValueError("the start state does not fit this case and model")
        plant.state[:], plant.history = start[0], start[1].copy()
    return plant


def _njit_nogil(fn):
    """Compiled like every kernel, and releasing the GIL, so that a calibration can replay
    its segments on several cores with threads (the plant step it calls is the same)."""
    from drill_twin.compiled import HAVE_NUMBA

    if not HAVE_NUMBA:
        return fn
    import numba

    return numba.njit(cache=True, fastmath=False, nogil=True)(fn)


@_njit_nogil
def _surface_loop(model, x, hist, p, speeds, dt_s, every, bit_index, out):
    """Step through ``speeds``; ``out[i]`` = (surface torque, bit speed) after ``i * every``
    steps (row 0: the start). Returns the rows written."""
    surface, _ = plant_outputs(model, x, hist, p)
    out[0, 0] = surface
    out[0, 1] = x[bit_index]
    row, to_out = 1, every
    for j in range(speeds.shape[0]):
        plant_step(model, x, hist, p, speeds[j], dt_s)
        to_out -= 1
        if to_out == 0:
            surface, _ = plant_outputs(model, x, hist, p)
            out[row, 0] = surface
            out[row, 1] = x[bit_index]
            row += 1
            to_out = every
    return row


def replay_surface_torque(case, model: str, drive: SpeedDrive, every: int = 1, start=None):
    """The lean replay a calibration calls many times: (surface torque, bit speed) every
    ``every`` steps from the start, as (rows, 2) array; nothing else is kept."""
    plant = _plant(case, model, drive, start)
    out = np.empty((drive.n_steps // every + 1, 2))
    rows = _surface_loop(*plant.kernel_args(), drive.speeds, plant.dt_s, int(every),
                         plant.layout.bit_speed_rad_s, out)
    plant.count_steps(drive.n_steps)
    return out[:rows]
