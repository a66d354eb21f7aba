"""The result of one simulation: a :class:`~drill_twin.trajectory.Trajectory` with the case,
model, dt and controller that made it.

``simulate()``'s compiled loop writes one row per kept sample into a 2-D array whose columns
are :data:`COLUMNS` (indices ``COL_*``); the result's signals are views of those columns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drill_twin.trajectory import CSV_COLUMNS, Trajectory

COLUMNS = ("time_s", "table_speed_rad_s", "bit_speed_rad_s", "bit_torque_nm",
           "surface_torque_nm", "table_torque_nm", "table_angle_rad", "bit_angle_rad")
(COL_T, COL_W_RT, COL_W_B, COL_T_AB, COL_T_SURF, COL_T_RT, COL_TH_RT,
 COL_TH_B) = range(len(COLUMNS))

__all__ = ["COLUMNS", "CSV_COLUMNS", "SimResult"]


@dataclass(frozen=True, kw_only=True, eq=False)
class SimResult(Trajectory):
    """Signals (one row per kept sample) plus the case, model and dt that made them.

    ``controller``: the law's :meth:`~drill_twin.control.ControlLaw.describe` for a
    closed-loop run, None for a given table torque.
    """

    case: object
    model: str
    dt_s: float
    controller: dict | None = None
    scenario: object | None = None      # drill_twin.scenario.trace.ScenarioTrace of the run
    sensed: object | None = None        # drill_twin.sensors.SensedRecord: the sensors' samples
    extras: dict | None = None          # the model's extra outputs by name (say WOB), per row

    @classmethod
    def from_rows(cls, rows: np.ndarray, **metadata) -> "SimResult":
        """A result over ``rows`` (columns :data:`COLUMNS`); the signals are views of it."""
        return cls(**{name: rows[:, i] for i, name in enumerate(COLUMNS)}, **metadata)

    @property
    def data(self) -> np.ndarray:
        """All signals as one array, columns :data:`COLUMNS` (a copy)."""
        return self.table(COLUMNS)

    def title(self) -> str:
        name = getattr(self.case, "case_name", "")
        what = (f"T_rt = {self.table_torque_nm[0]:.0f} N m" if self.controller is None
                else f"controller {self.controller.get('law', '')}")
        return f"{name}, {self.model} model, {what}, dt = {self.dt_s:g} s"
