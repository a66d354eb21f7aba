"""``scorecard.csv`` and ``scorecard.md`` from the runs' scorecards (plain Python).

Both are functions of the inputs alone: rows in the order of the controllers as given and
the scenarios as listed, numbers with a fixed precision, no times of day, wall times or
paths, so the same inputs give the same files byte for byte (the lockstep rig is
deterministic). The metrics and the ranking: :mod:`drill_twin.metrics.scorecard`,
docs/scorecard.md.
"""

from __future__ import annotations

import csv
import io
import math

from drill_twin.metrics import rank
from drill_twin.units import RPM_PER_RAD_S

PRECISION = 6      # significant digits of every number in the CSV

CSV_COLUMNS = ("controller", "scenario", "status", "reason", "scenario_rank",
               "windowed_severity_mean", "windowed_severity_max", "severity", "stick_fraction",
               "event_times_s", "suppression_s", "worst_suppression_s",
               "speed_error_rms_rad_s", "surface_torque_rms_nm", "surface_torque_peak_nm",
               "drive_energy_j", "torque_limit_fraction", "commands_received",
               "commands_rejected", "commands_clamped", "states")


def number(value, digits: int = PRECISION) -> str:
    """Fixed precision; ``inf`` for an infinite value, empty for NaN or none."""
    if value is None:
        return ""
    value = float(value)
    if math.isnan(value):
        return ""
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    text = f"{value:.{digits}g}"
    return "0" if text == "-0" else text


def scenario_ranks(cards: dict, scenarios: list[str]) -> dict:
    """``{scenario: {controller: mean rank there}}`` by the ranking rule, one scenario at a
    time (a failed run ranks last)."""
    out = {}
    for s in scenarios:
        ranking = rank({c: {s: per[s]} for c, per in cards.items()})
        out[s] = {r.controller: r.mean_rank for r in ranking}
    return out


def csv_text(controllers: list[str], scenarios: list[str], outcomes: dict, cards: dict) -> str:
    """``outcomes[(controller, scenario)]``: :class:`~drill_twin.evaluate.outcome.RunOutcome`;
    ``cards[controller][scenario]``: its Scorecard or None (failed)."""
    ranks = scenario_ranks(cards, scenarios)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for c in controllers:
        for s in scenarios:
            o, card = outcomes[(c, s)], cards[c][s]
            counts = o.counts
            row = {"controller": c, "scenario": s, "status": "ok" if o.ok else "failed",
                   "reason": o.reason, "scenario_rank": number(ranks[s][c]),
                   "commands_received": counts.get("received", ""),
                   "commands_rejected": counts.get("rejected", ""),
                   "commands_clamped": counts.get("clamped", ""), "states": len(o.time_s)}
            if card is not None:
                d = card.to_dict()
                for key in CSV_COLUMNS:
                    if key in d and key not in row:
                        v = d[key]
                        row[key] = ";".join(number(x) for x in v) if isinstance(v, tuple) \
                            else number(v)
            w.writerow([row.get(k, "") for k in CSV_COLUMNS])
    return buf.getvalue()


def _cell(value, scale: float = 1.0, digits: int = 3, percent: bool = False,
          inf_text: str = "inf") -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if math.isinf(value):
        return inf_text
    v = value * scale * (100.0 if percent else 1.0)
    text = f"{v:.{digits}f}"
    if float(text) == 0.0:
        text = text.lstrip("-")          # no "-0.000"
    return text + (" %" if percent else "")


# (header, Scorecard attribute, scale, digits, percent) of the Markdown tables
MD_METRICS = (
    ("SSI mean", "windowed_severity_mean", 1.0, 3, False),
    ("SSI max", "windowed_severity_max", 1.0, 3, False),
    ("severity (ours)", "severity", 1.0, 3, False),
    ("stick", "stick_fraction", 1.0, 1, True),
    ("worst suppression [s]", "worst_suppression_s", 1.0, 1, False),
    ("speed error RMS [rpm]", "speed_error_rms_rad_s", RPM_PER_RAD_S, 2, False),
    ("surface torque RMS / peak [kN m]", None, 1e-3, 2, False),
    ("drive energy [MJ]", "drive_energy_j", 1e-6, 3, False),
    ("at limit", "torque_limit_fraction", 1.0, 1, True),
)


def _metric_cells(card) -> list[str]:
    cells = []
    for _h, attr, scale, digits, pct in MD_METRICS:
        if card is None:
            cells.append("–")
        elif attr is None:
            cells.append(f"{_cell(card.surface_torque_rms_nm, scale, digits)} / "
                         f"{_cell(card.surface_torque_peak_nm, scale, digits)}")
        else:
            cells.append(_cell(getattr(card, attr), scale, digits, pct,
                               "not suppressed" if attr == "worst_suppression_s" else "inf"))
    return cells


def markdown_text(specs: list, scenarios: list, outcomes: dict, cards: dict,
                  figures: dict, comparison: str | None) -> str:
    """The scorecard for people: ranking, one table and figure per scenario, failures.
    ``specs``: ControllerSpec list; ``scenarios``: the loaded Scenario objects; ``figures``:
    {scenario name: relative path}; ``comparison``: relative path of the comparison chart."""
    names = [s.name for s in scenarios]
    labels = [c.label for c in specs]
    ranking = rank(cards)
    ranks = scenario_ranks(cards, names)
    out = ["# Controller scorecard", "",
           f"{len(labels)} controller(s) on {len(names)} scenario(s), each run on the lockstep "
           "rig and recorded (`runs/`). The metrics and the ranking rule are defined in "
           "drill_twin's `docs/scorecard.md`; lower is better for every ranked metric.", "",
           "## Ranking", "",
           "| position | controller | mean rank | failed runs |", "|---|---|---|---|"]
    for r in ranking:
        out.append(f"| {r.position} | {r.controller} | {r.mean_rank:.2f} | {r.failed_runs} |")
    if comparison:
        out += ["", f"![comparison]({comparison})"]
    out += ["", "## Controllers", ""] + [f"- {s.describe()}" for s in specs]
    head = "| controller | rank here | " + " | ".join(h for h, *_ in MD_METRICS) + " |"
    rule = "|" + "---|" * (2 + len(MD_METRICS))
    for sc in scenarios:
        out += ["", f"## {sc.name}", "", sc.description or "", "",
                f"{sc.duration_s:g} s, {sc.model} model, scored from {sc.score_from_s:g} s, "
                f"{sc.controller.feedback} feedback for the built-in laws.", "", head, rule]
        for label in labels:
            card = cards[label][sc.name]
            where = f"{ranks[sc.name][label]:.2f}" if card is not None else "failed"
            out.append(f"| {label} | {where} | " + " | ".join(_metric_cells(card)) + " |")
        if sc.name in figures:
            out += ["", f"![{sc.name}]({figures[sc.name]})"]
    failed = [(c, s) for c in labels for s in names if not outcomes[(c, s)].ok]
    out += ["", "## Failed runs", ""]
    out += [f"- {c} on {s}: {outcomes[(c, s)].reason}" for c, s in failed] or ["None."]
    return "\n".join(out) + "\n"
