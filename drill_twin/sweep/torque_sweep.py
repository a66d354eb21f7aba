"""The paper's experiment (docs/model.md, The experiment): constant table torque from rest, one run per level.

    from drill_twin.sweep import run_sweep, RunSettings
    res = run_sweep(load_case("case3"), ["distributed"], parse_range("8000:14000:50"),
                    RunSettings(duration_s=100.0), out="sweep.csv")
    print("\\n".join(res.lines()))

CSV columns ``table_torque_nm,mean_table_speed_rpm,regime,ssi,stick_fraction,
peak_bit_speed_rpm`` (``ssi`` is the stick-slip severity ``(w_b,max - w_b,min) / (2 mean w_b)``
over the steady-state window). A sweep of both models writes one file with a leading
``model`` column, so the two curves stay side by side and resume together.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

from drill_twin.sweep.analysis import Boundary, Level, critical_speed, minimum_speed
from drill_twin.sweep.cells import METRIC_COLUMNS, Cell, RunSettings
from drill_twin.sweep.grid import level_key
from drill_twin.sweep.runner import metric_fields, run_grid
from drill_twin.sweep.table import ResultTable

SWEEP_COLUMNS = ("table_torque_nm",) + METRIC_COLUMNS
FLOAT_COLUMNS = ("table_torque_nm", "mean_table_speed_rpm", "ssi", "stick_fraction",
                 "peak_bit_speed_rpm")


def sweep_columns(models) -> tuple[str, ...]:
    """The issue's columns for one model; a leading ``model`` column for several."""
    return SWEEP_COLUMNS if len(models) == 1 else ("model",) + SWEEP_COLUMNS


def typed(row: dict) -> dict:
    """A CSV row of strings with its numbers parsed back to floats."""
    return {k: float(v) if k in FLOAT_COLUMNS else v for k, v in row.items()}


@dataclass
class SweepResult:
    """All levels of a sweep by model (rows sorted by torque; numbers as floats)."""

    case: object
    models: tuple
    settings: RunSettings
    rows: dict           # model -> list of typed rows
    path: Path | None = None

    def levels(self, model: str) -> list[Level]:
        return [Level(r["table_torque_nm"], r["mean_table_speed_rpm"], r["regime"])
                for r in self.rows[model]]

    def critical(self, model: str) -> Boundary:
        return critical_speed(self.levels(model))

    def minimum(self, model: str) -> Boundary:
        return minimum_speed(self.levels(model))

    def lines(self) -> list[str]:
        """The printed result: ``critical speed: ...`` and ``minimum speed: ...`` per model."""
        out = []
        for model in self.models:
            if len(self.models) > 1:
                out.append(f"{model} model:")
            out += [self.critical(model).line("critical"), self.minimum(model).line("minimum")]
        return out


def sweep_cells(case, models, torques_nm) -> list[Cell]:
    several = len(models) > 1
    return [Cell(key=((m,) if several else ()) + (level_key(t),), case=case, model=m,
                 table_torque_nm=float(t)) for m in models for t in torques_nm]


def _sort_key(row: dict):
    return (row.get("model", ""), float(row["table_torque_nm"]))


def run_sweep(case, models, torques_nm, settings: RunSettings = RunSettings(), out=None,
              resume: bool = False, workers: int | None = None, scheduler=None,
              progress=None) -> SweepResult:
    """Run every (model, torque) level from rest; write ``out`` (CSV) if given.

    ``resume``: continue the partial ``out`` written by an interrupted sweep with the same
    case and settings (its levels are not run again; the range may be extended).
    """
    models = tuple(models)
    columns = sweep_columns(models)
    several = len(models) > 1
    table = None
    if out is not None:
        meta = {"kind": "torque_sweep", "case": case.to_dict(), "models": list(models),
                "settings": asdict(settings)}
        table = ResultTable(out, columns, columns[:2] if several else columns[:1], meta,
                            sort_key=_sort_key)

    def row_of(res):
        head = {"model": res.key[0]} if several else {}
        return {**head, "table_torque_nm": res.key[-1], **metric_fields(res)}

    rows = run_grid(sweep_cells(case, models, torques_nm), settings, row_of, table=table,
                    resume=resume, workers=workers, scheduler=scheduler, progress=progress)
    by_model = {m: [] for m in models}
    for row in sorted(rows.values(), key=_sort_key):
        by_model[row.get("model", models[0])].append(typed(row))
    return SweepResult(case=case, models=models, settings=settings, rows=by_model,
                       path=None if out is None else Path(out))
