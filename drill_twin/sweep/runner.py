"""Run a grid of cells in parallel, write rows as they finish, resume a partial CSV.

The sweep and the map both reduce to this: a list of :class:`~drill_twin.sweep.cells.Cell`,
batched into tasks for :func:`~drill_twin.sweep.executor.run_tasks`, each result turned into
one CSV row of formatted strings. Rows are kept as those strings everywhere (fresh or read
back on resume), so the final file does not depend on whether the sweep was interrupted.
"""

from __future__ import annotations

import functools
from typing import Callable

from drill_twin.sweep.cells import Cell, CellResult, RunSettings, batched, run_batch
from drill_twin.sweep.executor import default_workers, run_tasks
from drill_twin.sweep.table import ResultTable

FLOAT_FORMAT = ".10g"
# Cells per task: enough physics steps to dwarf the ~1 ms a task costs to ship and collect,
# few enough that Ctrl-C (which lets running tasks finish) answers within a fraction of a second
STEPS_PER_TASK = 1_000_000
MAX_CELLS_PER_TASK = 8


def fmt(value) -> str:
    """A CSV field: floats with 10 significant digits, other values as text."""
    if isinstance(value, float):
        return format(value, FLOAT_FORMAT)
    return str(value)


def metric_fields(res: CellResult) -> dict:
    return {k: fmt(v) for k, v in res.metrics().items()}


def run_grid(cells: list[Cell], settings: RunSettings, row_of: Callable[[CellResult], dict],
             table: ResultTable | None = None, resume: bool = False,
             workers: int | None = None, scheduler=None,
             progress: Callable[[float], None] | None = None,
             batch_size: int | None = None) -> dict[tuple, dict]:
    """Compute every cell not already in ``table`` (when resuming); return all rows by key.

    ``row_of`` maps a result to its CSV row (a dict of strings). The table, if given, is
    appended to as rows arrive and rewritten sorted once all are in; if the run stops early
    (Ctrl-C, lost workers) the rows so far stay on disk for ``resume``.
    """
    settings.check()
    keys = [c.key for c in cells]
    if len(set(keys)) != len(keys):
        raise ValueError("duplicate cells in the grid")
    done = table.open(keys, resume) if table is not None else set()
    rows: dict[tuple, dict] = dict(table.rows) if table is not None else {}
    todo = [c for c in cells if c.key not in done]
    n_workers = 1 if scheduler is None and (workers or default_workers()) <= 1 else \
        (workers or default_workers())
    if batch_size is None:
        steps = settings.duration_s / settings.dt_s
        batch_size = max(1, min(MAX_CELLS_PER_TASK, int(STEPS_PER_TASK // steps)))
    tasks = batched(todo, n_batches_min=4 * n_workers, max_size=batch_size)
    total, count = len(cells), len(done)
    if progress is not None:
        progress(count / total if total else 1.0)

    def on_result(_, results):
        nonlocal count
        for res in results:
            row = row_of(res)
            rows[res.key] = row
            if table is not None:
                table.append(row)
        count += len(results)
        if progress is not None:
            progress(count / total)

    try:
        run_tasks(functools.partial(run_batch, settings=settings), tasks, on_result,
                  workers=workers, scheduler=scheduler)
    finally:
        if table is not None:
            table.close()
    if table is not None:
        table.finish()
    return rows
