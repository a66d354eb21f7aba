"""The result of one simulation: named SI arrays, metadata, CSV, summary and plot."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

COLUMNS = ("time_s", "table_speed_rad_s", "bit_speed_rad_s", "bit_torque_nm",
           "surface_torque_nm", "table_torque_nm", "table_angle_rad", "bit_angle_rad")
CSV_COLUMNS = COLUMNS[:4]


@dataclass
class SimResult:
    """Arrays (one row per kept sample) plus the case, model and dt that made them.

    ``bit_torque_nm`` is T_ab, the torque the string applies to the bit;
    ``surface_torque_nm`` the torque the pipe takes from the table; ``table_torque_nm`` the
    applied rotary-table torque T_rt.
    """

    data: np.ndarray
    case: object
    model: str
    dt_s: float
    controller: dict | None = None
    meta: dict = field(default_factory=dict)

    def __getattr__(self, name):
        if name in COLUMNS:
            return self.data[:, COLUMNS.index(name)]
        raise AttributeError(name)

    @property
    def duration_s(self) -> float:
        return float(self.data[-1, 0] - self.data[0, 0])

    def summary(self, start_s: float | None = None):
        """Stick-slip metrics of the steady state (default: the second half of the run)."""
        from drill_twin.metrics import summarize

        return summarize(self.time_s, self.table_speed_rad_s, self.bit_speed_rad_s, start_s)

    def to_csv(self, path, columns=CSV_COLUMNS) -> Path:
        """Write the named columns with a header line; returns the path."""
        path = Path(path)
        cols = [COLUMNS.index(c) for c in columns]
        np.savetxt(path, self.data[:, cols], delimiter=",", header=",".join(columns),
                   comments="", fmt="%.9g")
        return path

    def plot(self, path=None):
        """Speed (rpm) and torque history; saved to ``path`` if given. Returns the figure."""
        from drill_twin.report.figures import plot_run

        return plot_run(self, path)
