"""Parameter sweeps and stick-slip maps over the physics core, in parallel (pure numerics).

* :func:`run_sweep`: the paper's constant-torque experiment over torque levels
  (docs/model.md, The experiment),
  with the critical and minimum speeds of :mod:`drill_twin.sweep.analysis`;
* :func:`run_map`: WOB against the surface rpm set-point with a speed controller closed;
* both run their cells over all local cores or a Dask cluster
  (:mod:`drill_twin.sweep.executor`) and write resumable CSV files
  (:mod:`drill_twin.sweep.table`).
"""

from drill_twin.sweep.analysis import Boundary, Level, critical_speed, minimum_speed
from drill_twin.sweep.cells import Cell, CellResult, Controller, RunSettings, run_cell
from drill_twin.sweep.executor import TaskFailed, WorkerLost, default_workers, run_tasks
from drill_twin.sweep.grid import RangeError, level_key, parse_range
from drill_twin.sweep.table import TableError
from drill_twin.sweep.torque_sweep import SWEEP_COLUMNS, SweepResult, run_sweep
from drill_twin.sweep.stick_map import MAP_COLUMNS, MapResult, run_map

__all__ = ["Boundary", "Cell", "CellResult", "Controller", "Level", "MAP_COLUMNS", "MapResult",
           "RangeError", "RunSettings", "run_map",
           "SWEEP_COLUMNS", "SweepResult", "TableError", "TaskFailed", "WorkerLost",
           "critical_speed", "default_workers", "level_key", "minimum_speed", "parse_range",
           "run_cell", "run_sweep", "run_tasks"]
