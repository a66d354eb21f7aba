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

from drill_twin.physics import distributed as dl
from drill_twin.physics import lumped as lm
from drill_twin.physics.plant import LUMPED, Plant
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


def replay_table_speed(case, model: str, drive: SpeedDrive, output_every: int = 1,
                       progress=None) -> SimResult:
    """Run ``case`` under ``model`` with the table speed prescribed by ``drive``.

    Returns a :class:`SimResult` whose time axis starts at ``drive.start_s``; its
    ``surface_torque_nm`` is the predicted pipe torque at the surface. The table torque is
    not an input here, so its column holds NaN.
    """
    plant = Plant(case, model, drive.dt_s, drive="table_speed")
    _start_steady(plant, drive.start_speed_rad_s, drive.start_torque_nm)
    n = drive.n_steps
    out = np.empty((n // output_every + 1, len(COLUMNS)))
    idx = np.array([plant._index(k) for k in ("W_RT", "W_B", "TH_RT", "TH_B")], dtype=np.int64)
    none8, none4, held = np.zeros(8), np.zeros(4), np.zeros(1)
    row = k = 0
    while k < n:
        m = min(CHUNK_STEPS, n - k)
        row = run_chunk(plant.model_id, plant.state, plant.history, plant.params, idx,
                        plant.dt_s, k, m, drive.speeds[k:k + m], -1, none4, none8, 0.0, 1,
                        held, output_every, out, row)
        k += m
        if progress is not None:
            progress(k / n)
    plant.steps = n
    if n % output_every == 0:
        _write_row(out, row, plant.model_id, plant.state, plant.history, plant.params,
                   n * plant.dt_s, math.nan, idx)
        row += 1
    data = out[:row]
    data[:, 0] += drive.start_s
    data[:, COL_DRIVE] = math.nan
    return SimResult(data=data, case=case, model=model, dt_s=plant.dt_s,
                     meta={"drive": "table_speed"})
