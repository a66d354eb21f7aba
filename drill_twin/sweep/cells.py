"""One cell of a sweep or map: a run from rest, reduced to its steady-state metrics.

A cell is the unit of work that crosses process boundaries: a picklable :class:`Cell` goes
out, a small :class:`CellResult` comes back (never the time series). :func:`run_batch` is
the task every worker runs, locally or on a Dask cluster; it calls :func:`simulate` (the
compiled core) and :func:`drill_twin.metrics.summarize`.

Steady state (docs/model.md, The experiment): the metrics are taken over ``t >= transient_s``; by default the
second half of the run (50-100 s of a 100 s run), which leaves the start-up transient out and
still spans several stick-slip periods of the deepest case (about 10 s at 5700 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from drill_twin.physics.plant import DEFAULT_DT_S
from drill_twin.units import RPM_PER_RAD_S

METRIC_COLUMNS = ("mean_table_speed_rpm", "regime", "ssi", "stick_fraction",
                  "peak_bit_speed_rpm")


@dataclass(frozen=True)
class RunSettings:
    """How each cell is run. Times in seconds.

    ``output_dt_s`` decimates the kept samples (memory and the summary's cost stay small);
    the physics still steps at ``dt_s``. ``transient_s`` is where the steady-state window
    starts (``None``: half of ``duration_s``).
    """

    duration_s: float = 100.0
    dt_s: float = DEFAULT_DT_S
    output_dt_s: float = 1e-2
    transient_s: float | None = None
    control_period_s: float = 1e-2

    @property
    def window_start_s(self) -> float:
        return 0.5 * self.duration_s if self.transient_s is None else float(self.transient_s)

    def check(self) -> None:
        """Raise ValueError for settings that cannot make a run (before any work)."""
        for name in ("duration_s", "dt_s", "output_dt_s", "control_period_s"):
            if not (getattr(self, name) > 0 and math.isfinite(getattr(self, name))):
                raise ValueError(f"{name} must be a finite number > 0 s, "
                                 f"got {getattr(self, name)!r}")
        for name in ("duration_s", "output_dt_s", "control_period_s"):
            n = getattr(self, name) / self.dt_s
            if not math.isfinite(n):
                raise ValueError(f"{name}={getattr(self, name):g} s is too many steps of "
                                 f"dt_s={self.dt_s:g} s")
            if round(n) < 1 or abs(n - round(n)) > 1e-6 * max(1.0, n):
                raise ValueError(f"{name}={getattr(self, name):g} s must be a whole number of "
                                 f"steps of dt_s={self.dt_s:g} s")
        if not 0 <= self.window_start_s < self.duration_s:
            raise ValueError(f"the steady-state window start {self.window_start_s:g} s must be "
                             f"in [0, duration {self.duration_s:g} s)")

    def check_memory(self, case, model: str, parallel: int = 1, advice: str = ""):
        """Refuse cells whose runs, ``parallel`` at a time, exceed the memory budget
        (:mod:`drill_twin.physics.budget`): before any worker starts."""
        from drill_twin.physics.budget import MemoryNeed, check_memory, format_number, run_memory
        from drill_twin.physics.result import COLUMNS

        one = run_memory(case, model, self.dt_s, round(self.duration_s / self.output_dt_s) + 1,
                         len(COLUMNS))
        parts = tuple((f"{parallel} x {label}", parallel * b) for label, b in one.parts)
        what = f"running {parallel} {model} cell{'s' * (parallel > 1)} of " \
               f"{format_number(self.duration_s)} s at once"
        return check_memory(MemoryNeed(what, parts), advice)


@dataclass(frozen=True)
class Controller:
    """A closed-loop speed law for a cell, built in the worker by ``make_controller``."""

    law: str
    setpoint_rpm: float
    overrides: tuple = ()

    def build(self, case):
        from drill_twin.control import make_controller

        return make_controller(self.law, case, setpoint_rpm=self.setpoint_rpm,
                               **dict(self.overrides))


@dataclass(frozen=True)
class Cell:
    """One run: a case, a model and either a constant table torque [N m] or a controller.

    ``key`` names the cell's row in the output (e.g. ``("distributed", "9250")``).
    """

    key: tuple
    case: object
    model: str
    table_torque_nm: float | None = None
    controller: Controller | None = None


@dataclass(frozen=True)
class CellResult:
    """Steady-state metrics of one cell (rpm at this edge, for the CSV)."""

    key: tuple
    mean_table_speed_rpm: float
    regime: str
    ssi: float
    stick_fraction: float
    peak_bit_speed_rpm: float
    extra: dict = field(default_factory=dict, compare=False)

    def metrics(self) -> dict:
        return {c: getattr(self, c) for c in METRIC_COLUMNS}


def run_cell(cell: Cell, settings: RunSettings) -> CellResult:
    """Simulate one cell from rest and summarise its steady state."""
    from drill_twin.metrics import summarize
    from drill_twin.physics import simulate

    if cell.controller is None:
        res = simulate(cell.case, model=cell.model, table_torque_nm=cell.table_torque_nm,
                       duration_s=settings.duration_s, dt_s=settings.dt_s,
                       output_dt_s=settings.output_dt_s)
    else:
        res = simulate(cell.case, model=cell.model, controller=cell.controller.build(cell.case),
                       duration_s=settings.duration_s, dt_s=settings.dt_s,
                       output_dt_s=settings.output_dt_s,
                       control_period_s=settings.control_period_s)
    s = summarize(res.time_s, res.table_speed_rad_s, res.bit_speed_rad_s,
                  start_s=settings.window_start_s)
    return CellResult(
        key=cell.key, mean_table_speed_rpm=s.mean_table_speed_rad_s * RPM_PER_RAD_S,
        regime=s.regime, ssi=s.severity, stick_fraction=s.stick_fraction,
        peak_bit_speed_rpm=s.bit_speed_max_rad_s * RPM_PER_RAD_S,
        extra={"stick_cycles": s.stick_cycles, "stick_period_s": s.stick_period_s,
               "mean_bit_speed_rpm": s.mean_bit_speed_rad_s * RPM_PER_RAD_S,
               **axial_steady_state(res, s.window_start_s)})


def axial_steady_state(res, start_s: float) -> dict:
    """The axial string's steady state over ``t >= start_s``: mean rate of penetration
    [m/h], mean weight on bit and its swing (max - min) [N]; {} without axial outputs."""
    extras = res.extras or {}
    if "weight_on_bit_n" not in extras:
        return {}
    sel = res.time_s >= start_s
    w = extras["weight_on_bit_n"][sel]
    return {"mean_rop_m_h": float(extras["bit_axial_velocity_m_s"][sel].mean()) * 3600.0,
            "mean_wob_n": float(w.mean()), "wob_range_n": float(w.max() - w.min())}


def run_batch(cells, settings: RunSettings) -> list[CellResult]:
    """The task a worker runs: several cells in a row, to amortise the per-task overhead."""
    return [run_cell(c, settings) for c in cells]


def batched(items: list, n_batches_min: int, max_size: int = 8) -> list[list]:
    """Split ``items`` into batches of at most ``max_size``, at least ``n_batches_min`` of them
    when there are enough items (so every worker gets several tasks and the load balances)."""
    if not items:
        return []
    size = max(1, min(max_size, len(items) // max(1, n_batches_min)))
    return [items[i:i + size] for i in range(0, len(items), size)]
