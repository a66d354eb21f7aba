"""The scorecard's metrics as one table: name, SI unit, and how people see it (plain Python).

Every place that lists the metrics reads this table: the :class:`~drill_twin.metrics.Scorecard`
fields (checked against it at import), the CSV's metric columns and the Markdown tables of
``drill-twin evaluate`` (:mod:`drill_twin.evaluate.tables`), the scorecard's printed lines.
The formulas: :mod:`drill_twin.metrics.scorecard` and docs/scorecard.md.
"""

from __future__ import annotations

from dataclasses import dataclass

from drill_twin.units import RPM_PER_RAD_S


@dataclass(frozen=True)
class Metric:
    """One metric of a run. ``name``: the Scorecard field and the CSV column (SI, its unit in
    the name); ``header``/``scale``/``digits``/``percent``: its Markdown column (``header``
    None: not in the Markdown); ``per_event``: a tuple, one value per event (``;`` in the
    CSV); ``inf_text``: what the Markdown shows for an infinite value; ``axial``: a metric
    of the bit's axial motion, defined with axial dynamics only (NaN otherwise), whose
    column a scorecard has only when one of its runs is axial."""

    name: str
    unit: str
    header: str | None
    scale: float = 1.0
    digits: int = 3
    percent: bool = False
    per_event: bool = False
    inf_text: str = "–"
    axial: bool = False


METRICS: tuple[Metric, ...] = (
    Metric("windowed_severity_mean", "-", "SSI mean", inf_text="stuck"),
    Metric("windowed_severity_max", "-", "SSI max", inf_text="stuck"),
    Metric("severity", "-", "severity (ours)", inf_text="stuck"),
    Metric("stick_fraction", "-", "stick", digits=1, percent=True),
    Metric("event_times_s", "s", None, per_event=True),
    Metric("suppression_s", "s", None, per_event=True),
    Metric("worst_suppression_s", "s", "worst suppression [s]", digits=1,
           inf_text="not suppressed"),
    Metric("speed_error_rms_rad_s", "rad/s", "speed error RMS [rpm]", RPM_PER_RAD_S, 2),
    Metric("surface_torque_rms_nm", "N m", "surface torque RMS [kN m]", 1e-3, 2),
    Metric("surface_torque_peak_nm", "N m", "surface torque peak [kN m]", 1e-3, 2),
    Metric("drive_energy_j", "J", "drive energy [MJ]", 1e-6, 3),
    Metric("torque_limit_fraction", "-", "at limit", digits=1, percent=True),
    Metric("longest_stick_s", "s", "longest stick [s]", digits=1),
    Metric("rop_mean_m_s", "m/s", "ROP mean [m/h]", 3600.0, 1, axial=True),
    Metric("wob_error_rms_n", "N", "WOB error RMS [kN]", 1e-3, 2, axial=True),
    Metric("wob_range_n", "N", "WOB range [kN]", 1e-3, 1, axial=True),
)
METRIC_NAMES: tuple[str, ...] = tuple(m.name for m in METRICS)
TORSIONAL_METRICS: tuple[Metric, ...] = tuple(m for m in METRICS if not m.axial)
BY_NAME: dict[str, Metric] = {m.name: m for m in METRICS}
# what a Scorecard carries beside its metrics: the run's scored window and the scenario's
# set-point and torque limit, which the ranking's normalised terms need, and where the
# longest stick began, which a stuck verdict names, and the autodriller's WOB set-point (NaN
# without one), which the WOB term of the score is relative to (not CSV columns)
CONTEXT: tuple[str, ...] = ("window_start_s", "window_end_s", "setpoint_rms_rad_s",
                            "table_torque_limit_nm", "longest_stick_from_s", "wob_setpoint_n")
