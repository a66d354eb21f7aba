"""A run report from the CSV of an offline run (``drill-twin simulate --out run.csv``).

The CSV's columns are ``time_s,table_speed_rad_s,bit_speed_rad_s,bit_torque_nm,
surface_torque_nm`` and, when the run has axial dynamics, the model's axial outputs
``bit_axial_velocity_m_s,weight_on_bit_n,hook_load_n,depth_of_cut_m``: the figures are the
recording report's (speeds, torque on bit, torque against speed) and the axial section
(:mod:`drill_twin.report.axial`), with the depth of cut that no topic carries.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drill_twin.files.atomic import write_text
from drill_twin.metrics import summarize
from drill_twin.report import figures
from drill_twin.report.axial import axial_section
from drill_twin.report.markdown import metric_rows
from drill_twin.trajectory import CSV_COLUMNS

AXIAL_COLUMNS = ("bit_axial_velocity_m_s", "weight_on_bit_n", "hook_load_n", "depth_of_cut_m",
                 "hoist_speed_m_s")      # the last: a scenario's autodriller's command


class CsvReportError(ValueError):
    """The CSV is not an offline run's, or holds no usable samples."""


def is_run_csv(path) -> bool:
    """The file's header starts with the columns ``simulate --out`` writes and has no
    measured columns (a prediction against a RUN, ``simulate --table-speed-from``, has them:
    its report is the twin's, :func:`drill_twin.report.twin_figures.twin_report`)."""
    try:
        with open(path, encoding="utf-8") as f:
            header = tuple(n.strip() for n in f.readline().strip().split(","))
    except (OSError, UnicodeDecodeError):
        return False
    return header[:len(CSV_COLUMNS)] == CSV_COLUMNS and \
        not any(n.startswith("measured_") for n in header)


def read_run_csv(path) -> dict:
    """The columns by name (floats); CsvReportError naming what is wrong."""
    try:
        with open(path, encoding="utf-8") as f:
            header = [n.strip() for n in f.readline().strip().split(",")]
            data = np.loadtxt(f, delimiter=",", ndmin=2)
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise CsvReportError(f"cannot read {Path(path).name}: {str(exc).splitlines()[0]}") \
            from None
    if data.shape[0] < 2 or data.shape[1] != len(header):
        raise CsvReportError(f"{Path(path).name}: {data.shape[0]} rows of {data.shape[1]} "
                             f"values under a header of {len(header)} columns; a report needs "
                             f"at least two rows")
    if not np.isfinite(data[:, :3]).all():
        raise CsvReportError(f"{Path(path).name}: time or speeds not finite")
    return {n: data[:, i] for i, n in enumerate(header)}


def csv_report(csv_path, out_dir, start_s: float | None = None) -> Path:
    """Figures and report.md of an offline run's CSV; returns the report's path."""
    cols = read_run_csv(csv_path)
    t, w_rt, w_b = cols["time_s"] - cols["time_s"][0], cols["table_speed_rad_s"], \
        cols["bit_speed_rad_s"]
    try:
        s = summarize(t, w_rt, w_b, start_s=start_s)
    except ValueError as exc:
        raise CsvReportError(str(exc)) from None
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    name = Path(csv_path).name
    window = (s.window_start_s, s.window_end_s)
    win = (t >= window[0]) & (t <= window[1])
    made = [("Rotary-table and bit speed", figures.speeds(out / "speeds.png", t, w_rt, w_b,
                                                           window, name).name),
            ("Torque on bit", figures.bit_torque(out / "bit_torque.png", t, cols["bit_torque_nm"],
                                                 cols["surface_torque_nm"], window, name).name),
            ("Torque on bit vs bit speed (metrics window)", figures.torque_vs_speed(
                out / "torque_vs_speed.png", w_b[win], cols["bit_torque_nm"][win], name).name)]
    axial = None
    if all(c in cols for c in AXIAL_COLUMNS[:2]):
        axial = {"time_s": t, **{c: cols[c] for c in AXIAL_COLUMNS if c in cols}}
    section = axial_section(axial, out, window, name, made)
    lines = [f"# Run report: {name}", "", "| | |", "|---|---|",
             f"| file | `{name}`, an offline run's CSV, {len(t)} samples |",
             f"| time | {t[0]:.2f} s to {t[-1]:.2f} s |",
             f"| metrics window | {window[0]:.2f} s to {window[1]:.2f} s |", "",
             "## Stick-slip metrics", "", "| metric | value |", "|---|---|",
             *(f"| {k} | {v} |" for k, v in metric_rows(s)), "", *section, "## Figures", ""]
    for caption, fig in made:
        lines += [f"**{caption}**", "", f"![{caption}]({fig})", ""]
    path = out / "report.md"
    write_text(path, "\n".join(lines) + "\n")
    return path
