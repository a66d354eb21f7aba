"""Stick-slip maps: weight on bit against the surface speed set-point, speed loop closed.

Each cell is ``simulate(case.with_changes(weight_on_bit_n=w), controller=make_controller(law,
case_w, setpoint_rpm=r))`` from rest, summarised over the steady-state window. The CSV has
one row per cell, ``wob_n,setpoint_rpm,mean_table_speed_rpm,regime,ssi,stick_fraction,
peak_bit_speed_rpm``; the heat map (:func:`drill_twin.sweep.plots.plot_map`) shows where the
operating window is safe.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

from drill_twin.sweep.cells import METRIC_COLUMNS, Cell, Controller, RunSettings
from drill_twin.sweep.grid import level_key
from drill_twin.sweep.runner import metric_fields, run_grid
from drill_twin.sweep.table import ResultTable
from drill_twin.sweep.torque_sweep import typed

MAP_COLUMNS = ("wob_n", "setpoint_rpm") + METRIC_COLUMNS
MAP_FLOATS = ("wob_n", "setpoint_rpm")


@dataclass
class MapResult:
    """Every cell of a map (numbers as floats), with the axes that made it."""

    case: object
    model: str
    law: str
    wobs_n: tuple
    setpoints_rpm: tuple
    settings: RunSettings
    rows: list
    path: Path | None = None

    def grid(self) -> dict:
        """``{(i_wob, j_rpm): row}`` over the axes."""
        wi = {level_key(w): i for i, w in enumerate(self.wobs_n)}
        rj = {level_key(r): j for j, r in enumerate(self.setpoints_rpm)}
        return {(wi[level_key(r["wob_n"])], rj[level_key(r["setpoint_rpm"])]): r
                for r in self.rows}

    def counts(self) -> dict:
        out = {"smooth": 0, "stick_slip": 0, "stopped": 0}
        for r in self.rows:
            out[r["regime"]] += 1
        return out


def map_cells(case, model, law, wobs_n, setpoints_rpm, overrides=()) -> list[Cell]:
    """Cells in row-major order (WOB outer). Each WOB's case is validated here, before any
    work (a bad WOB raises CaseError naming the key)."""
    cells = []
    for w in wobs_n:
        case_w = case.with_changes(weight_on_bit_n=float(w))
        for r in setpoints_rpm:
            cells.append(Cell(key=(level_key(w), level_key(r)), case=case_w, model=model,
                              controller=Controller(law, float(r), tuple(overrides))))
    return cells


def _sort_key(row: dict):
    return (float(row["wob_n"]), float(row["setpoint_rpm"]))


def run_map(case, model: str, law: str, wobs_n, setpoints_rpm,
            settings: RunSettings = RunSettings(), overrides: dict | None = None, out=None,
            resume: bool = False, workers: int | None = None, scheduler=None,
            progress=None) -> MapResult:
    """Run every (WOB, set-point) cell; write ``out`` (CSV) if given (resumable)."""
    overrides = tuple(sorted((overrides or {}).items()))
    table = None
    if out is not None:
        meta = {"kind": "stick_map", "case": case.to_dict(), "model": model, "law": law,
                "overrides": [list(o) for o in overrides], "settings": asdict(settings)}
        table = ResultTable(out, MAP_COLUMNS, MAP_COLUMNS[:2], meta, sort_key=_sort_key)

    def row_of(res):
        return {"wob_n": res.key[0], "setpoint_rpm": res.key[1], **metric_fields(res)}

    rows = run_grid(map_cells(case, model, law, wobs_n, setpoints_rpm, overrides), settings,
                    row_of, table=table, resume=resume, workers=workers, scheduler=scheduler,
                    progress=progress)
    ordered = [typed_map(r) for r in sorted(rows.values(), key=_sort_key)]
    return MapResult(case=case, model=model, law=law, wobs_n=tuple(wobs_n),
                     setpoints_rpm=tuple(setpoints_rpm), settings=settings, rows=ordered,
                     path=None if out is None else Path(out))


def typed_map(row: dict) -> dict:
    out = typed(row)
    for k in MAP_FLOATS:
        out[k] = float(row[k])
    return out
