"""Stick-slip maps: a case key against the surface speed set-point, speed loop closed.

The first axis (:data:`AXES`) is the weight on bit (``wob``: the case's
``weight_on_bit_n``, for a string whose weight on bit is given) or, for the axial string,
the block speed (``block_speed``: the case's ``block_speed_m_s``, the hoist lowering the
string at that speed from the first touch of bottom, so the weight on bit comes out of the
cutting law). Each cell is ``simulate(case.with_changes(key=level), controller=
make_controller(law, case_level, setpoint_rpm=r))`` from rest, summarised over the
steady-state window. The CSV has one row per cell, ``wob_n,setpoint_rpm,
mean_table_speed_rpm,regime,ssi,stick_fraction,peak_bit_speed_rpm`` (``block_speed_m_h``
first instead, and then the axial columns :data:`AXIAL_COLUMNS`); the heat map
(:func:`drill_twin.sweep.plots.plot_map`) shows where the operating window is safe.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

from drill_twin.sweep.cells import METRIC_COLUMNS, Cell, Controller, RunSettings
from drill_twin.sweep.grid import level_key
from drill_twin.sweep.runner import fmt, metric_fields, run_grid
from drill_twin.sweep.table import ResultTable
from drill_twin.sweep.torque_sweep import typed

MAP_COLUMNS = ("wob_n", "setpoint_rpm") + METRIC_COLUMNS
# the axial string's steady state: mean rate of penetration, mean weight on bit and its swing
AXIAL_COLUMNS = ("mean_rop_m_h", "mean_wob_n", "wob_range_n")


@dataclass(frozen=True)
class MapAxis:
    """The map's first axis: its CSV column (the level in people's units), the case key it
    sets (SI: ``level * to_si``), the plot's label and scale, and whether it needs the axial
    string."""

    column: str
    case_key: str
    to_si: float
    label: str
    plot_scale: float
    axial: bool

    @property
    def columns(self) -> tuple:
        return (self.column, "setpoint_rpm") + METRIC_COLUMNS + (AXIAL_COLUMNS if self.axial
                                                                 else ())


AXES = {"wob": MapAxis("wob_n", "weight_on_bit_n", 1.0, "weight on bit [kN]", 1e-3, False),
        "block_speed": MapAxis("block_speed_m_h", "block_speed_m_s", 1.0 / 3600.0,
                               "block speed [m/h]", 1.0, True)}


@dataclass
class MapResult:
    """Every cell of a map (numbers as floats), with the axes that made it. ``levels``: the
    first axis (``axis``, :data:`AXES`) in its CSV unit."""

    case: object
    model: str
    law: str
    levels: tuple
    setpoints_rpm: tuple
    settings: RunSettings
    rows: list
    path: Path | None = None
    axis: MapAxis = AXES["wob"]

    @property
    def wobs_n(self) -> tuple:
        """The weight-on-bit levels [N] of a WOB map."""
        return self.levels

    def grid(self) -> dict:
        """``{(i_level, j_rpm): row}`` over the axes."""
        col = self.axis.column
        wi = {level_key(w): i for i, w in enumerate(self.levels)}
        rj = {level_key(r): j for j, r in enumerate(self.setpoints_rpm)}
        return {(wi[level_key(r[col])], rj[level_key(r["setpoint_rpm"])]): r
                for r in self.rows}

    def counts(self) -> dict:
        out = {"smooth": 0, "stick_slip": 0, "stopped": 0}
        for r in self.rows:
            out[r["regime"]] += 1
        return out


def map_cells(case, model, law, levels, setpoints_rpm, overrides=(), axis: str = "wob"):
    """Cells in row-major order (the first axis outer). Each level's case is validated
    here, before any work (a bad level raises CaseError naming the key; a block-speed map of
    a string without axial dynamics a ValueError saying so)."""
    ax = AXES[axis]
    if ax.axial and case.axial_dynamics == 0.0:
        raise ValueError(f"a {axis.replace('_', ' ')} map needs the axial string: "
                         f"{case.case_name} has axial_dynamics 0.0 (its weight on bit is "
                         f"given: map --wob-range instead)")
    cells = []
    for w in levels:
        case_w = case.with_changes(**{ax.case_key: float(w) * ax.to_si})
        for r in setpoints_rpm:
            cells.append(Cell(key=(level_key(w), level_key(r)), case=case_w, model=model,
                              controller=Controller(law, float(r), tuple(overrides))))
    return cells


def run_map(case, model: str, law: str, levels, setpoints_rpm,
            settings: RunSettings = RunSettings(), overrides: dict | None = None, out=None,
            resume: bool = False, workers: int | None = None, scheduler=None,
            progress=None, axis: str = "wob") -> MapResult:
    """Run every (level, set-point) cell; write ``out`` (CSV) if given (resumable).
    ``axis``: the first axis, ``wob`` (``levels`` in N) or ``block_speed`` (m/h)."""
    ax = AXES[axis]
    overrides = tuple(sorted((overrides or {}).items()))
    columns = ax.columns
    table = None

    def sort_key(row: dict):
        return (float(row[ax.column]), float(row["setpoint_rpm"]))

    if out is not None:
        meta = {"kind": "stick_map", "case": case.to_dict(), "model": model, "law": law,
                "overrides": [list(o) for o in overrides], "settings": asdict(settings)}
        if axis != "wob":
            meta["axis"] = axis
        table = ResultTable(out, columns, columns[:2], meta, sort_key=sort_key)

    def row_of(res):
        row = {ax.column: res.key[0], "setpoint_rpm": res.key[1], **metric_fields(res)}
        if ax.axial:
            row.update({c: fmt(res.extra.get(c, float("nan"))) for c in AXIAL_COLUMNS})
        return row

    rows = run_grid(map_cells(case, model, law, levels, setpoints_rpm, overrides, axis),
                    settings, row_of, table=table, resume=resume, workers=workers,
                    scheduler=scheduler, progress=progress)
    ordered = [typed_map(r, ax) for r in sorted(rows.values(), key=sort_key)]
    return MapResult(case=case, model=model, law=law, levels=tuple(levels),
                     setpoints_rpm=tuple(setpoints_rpm), settings=settings, rows=ordered,
                     path=None if out is None else Path(out), axis=ax)


def typed_map(row: dict, axis: MapAxis = AXES["wob"]) -> dict:
    out = typed(row)
    for k in (axis.column, "setpoint_rpm") + (AXIAL_COLUMNS if axis.axial else ()):
        out[k] = float(row[k])
    return out
