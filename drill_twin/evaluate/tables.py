"""``scorecard.csv`` and ``scorecard.md`` from the runs' scorecards (plain Python).

Both are functions of the inputs alone: rows in the order of the controllers as given and
the scenarios as listed, numbers with a fixed precision, no times of day, wall times or
paths, so the same inputs give the same files byte for byte (the lockstep rig is
deterministic). The metric columns come from :data:`drill_twin.metrics.METRICS`; the
verdicts, places and ratios from a :class:`~drill_twin.evaluate.board.Board`; the metrics
and the ranking rule: docs/scorecard.md.
"""

from __future__ import annotations

import csv
import io
import math

from drill_twin.metrics import METRICS
from drill_twin.metrics.table import TORSIONAL_METRICS

PRECISION = 6      # significant digits of every number in the CSV

RUN_COLUMNS = ("controller", "scenario", "status", "reason", "verdict", "verdict_reason",
               "scenario_rank", "score", "primary_score", "secondary_score",
               "severity_ratio_to_pi", "energy_ratio_to_pi")
COUNT_COLUMNS = ("commands_received", "commands_rejected", "commands_clamped", "states")
# the axial metrics' columns only when a run of the scorecard has axial dynamics, so a
# battery without one gives the same file as before they existed
CSV_COLUMNS = RUN_COLUMNS + tuple(m.name for m in TORSIONAL_METRICS) + COUNT_COLUMNS
AXIAL_CSV_COLUMNS = RUN_COLUMNS + tuple(m.name for m in METRICS) + COUNT_COLUMNS


def axial_runs(board, scenario: str | None = None) -> bool:
    """Some run of the board (of ``scenario``) has axial dynamics (its axial metrics)."""
    return any(card is not None and card.axial for per in board.cards.values()
               for name, card in per.items() if scenario is None or name == scenario)


def csv_columns(axial: bool) -> tuple[str, ...]:
    return AXIAL_CSV_COLUMNS if axial else CSV_COLUMNS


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


def csv_text(board, outcomes: dict) -> str:
    """``outcomes[(controller, scenario)]``: :class:`~drill_twin.evaluate.outcome.RunOutcome`;
    ``board``: the runs' :class:`~drill_twin.evaluate.board.Board`."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    axial = axial_runs(board)
    columns = csv_columns(axial)
    metrics = METRICS if axial else TORSIONAL_METRICS
    w.writerow(columns)
    for c in board.labels:
        for s in board.names:
            o, card, p = outcomes[(c, s)], board.cards[c][s], board.placing(c, s)
            counts = o.counts
            sev, energy = board.ratios[(c, s)]
            row = {"controller": c, "scenario": s, "status": "ok" if o.success else "failed",
                   "reason": o.message, "verdict": p.verdict.state,
                   "verdict_reason": p.verdict.reason, "scenario_rank": p.position,
                   "severity_ratio_to_pi": number(sev), "energy_ratio_to_pi": number(energy),
                   "commands_received": counts.get("received", ""),
                   "commands_rejected": counts.get("rejected", ""),
                   "commands_clamped": counts.get("clamped", ""), "states": len(o.time_s)}
            if p.score is not None:
                row.update(score=number(p.score.total), primary_score=number(p.score.primary),
                           secondary_score=number(p.score.secondary))
            if card is not None:
                for m in metrics:
                    v = getattr(card, m.name)
                    row[m.name] = ";".join(number(x) for x in v) if m.per_event else number(v)
            w.writerow([row.get(k, "") for k in columns])
    return buf.getvalue()


def _cell(value, scale: float = 1.0, digits: int = 3, percent: bool = False,
          inf_text: str = "–") -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if math.isinf(value):
        return inf_text
    v = value * scale * (100.0 if percent else 1.0)
    text = f"{v:.{digits}f}"
    if float(text) == 0.0:
        text = text.lstrip("-")          # no "-0.000"
    return text + (" %" if percent else "")


# the Markdown's metric columns: the metric table's, in its order, those with a header (the
# axial ones in the tables of scenarios with an axial run)
MD_METRICS = tuple(m for m in TORSIONAL_METRICS if m.header is not None)
AXIAL_MD_METRICS = tuple(m for m in METRICS if m.header is not None)
VERDICT_TEXT = {"drilled": "drilled", "did_not_drill": "did not drill", "stuck": "stuck",
                "failed": "failed"}


def _metric_cells(card, metrics=MD_METRICS) -> list[str]:
    if card is None:
        return ["–"] * len(metrics)
    return [_cell(getattr(card, m.name), m.scale, m.digits, m.percent, m.inf_text)
            for m in metrics]


def _verdict_cell(p) -> str:
    text = VERDICT_TEXT[p.verdict.state]
    return f"{text}: {p.verdict.reason}" if p.verdict.reason else text


def _score_cell(p) -> str:
    if p.score is None:
        return "–"
    return (f"{_cell(p.score.total)} ({_cell(p.score.primary)} + "
            f"{_cell(p.score.secondary)})")


def _autodriller_text(sc) -> str:
    a = getattr(sc, "autodriller", None)
    if a is None:
        return ""
    what = f"{a.setpoint / 1e3:g} kN weight on bit" if a.mode == "wob" else \
        f"{a.setpoint * 3600.0:g} m/h rate of penetration"
    return f"The hoist: the autodriller holding {what} ({a.feedback} weight). "


def _ratio_cell(value) -> str:
    return _cell(value, digits=2)


def markdown_text(specs: list, scenarios: list, outcomes: dict, board, figures: dict,
                  comparison: str | None, paths: set) -> str:
    """The scorecard for people: ranking, one table and figure per scenario, failures.
    ``specs``: ControllerSpec list; ``scenarios``: the loaded Scenario objects; ``figures``:
    {scenario name: relative path}; ``comparison``: relative path of the comparison chart;
    ``paths``: where the runs went ({"offline", "rig"})."""
    names = [s.name for s in scenarios]
    labels = [c.label for c in specs]
    where = []
    if "offline" in paths:
        where.append("the built-in laws through the offline core, which the lockstep rig "
                     "equals bit for bit (`--on-rig` runs them on the rig, recorded)")
    if "rig" in paths:
        where.append("each run of " + ("a command" if "offline" in paths else "a controller")
                     + " on the lockstep rig, recorded to `runs/`")
    out = ["# Controller scorecard", "",
           f"{len(labels)} controller(s) on {len(names)} scenario(s): " + "; ".join(where)
           + ". The metrics, the objectives and the ranking rule are defined in drill_twin's "
           "`docs/scorecard.md`.", "",
           "## Ranking", "",
           "A run first has to drill: keep the scenario's objective (stick fraction, bit-speed "
           "error, time at the torque limit). Within a scenario the runs that drilled come "
           "first, by score (lower is better: 0.4 severity + 0.3 stick fraction + 0.3 "
           "relative speed error, then 0.1 drive power + 0.1 surface torque, each relative "
           "to the scenario's set-point and torque limit), then those that did not drill, "
           "then the stuck ones (a whole 20 s window without the bit turning), then the "
           "failed ones. Overall: the scenarios drilled, then the mean place.", "",
           "| position | controller | drilled | mean place | failed runs |",
           "|---|---|---|---|---|"]
    for r in board.ranking:
        out.append(f"| {r.position} | {r.controller} | {r.drilled} of {r.runs} | "
                   f"{r.mean_position:.2f} | {r.failed_runs} |")
    if comparison:
        out += ["", f"![comparison]({comparison})"]
    out += ["", "## Controllers", ""] + [f"- {s.describe()}" for s in specs]
    if axial_runs(board):
        out[out.index("## Ranking") + 2] += (
            " With the axial string, the scenario may ask for drilling ahead (a least mean "
            "rate of penetration), and where its autodriller holds a weight-on-bit set-point "
            "the secondary score adds 0.1 relative WOB error.")
    for sc in scenarios:
        metrics = AXIAL_MD_METRICS if axial_runs(board, sc.name) else MD_METRICS
        head = ("| place | controller | verdict | score (primary + secondary) | severity / PI | "
                "energy / PI | " + " | ".join(m.header for m in metrics) + " |")
        rule = "|" + "---|" * (6 + len(metrics))
        objective = "; ".join(board.objectives[sc.name].lines())
        out += ["", f"## {sc.name}", "", sc.description or "", "",
                f"{sc.duration_s:g} s, {sc.model} model, scored from {sc.score_from_s:g} s, "
                f"{sc.controller.feedback} feedback for the built-in laws. "
                + _autodriller_text(sc) + f"Objective: {objective}.", "", head, rule]
        ordered = sorted(labels, key=lambda c: board.placing(c, sc.name).position)
        for label in ordered:
            p = board.placing(label, sc.name)
            sev, energy = board.ratios[(label, sc.name)]
            out.append(f"| {p.position} | {label} | {_verdict_cell(p)} | {_score_cell(p)} | "
                       f"{_ratio_cell(sev)} | {_ratio_cell(energy)} | "
                       + " | ".join(_metric_cells(board.cards[label][sc.name], metrics))
                       + " |")
        if sc.name in figures:
            out += ["", f"![{sc.name}]({figures[sc.name]})"]
    failed = [(c, s) for c in labels for s in names if not outcomes[(c, s)].success]
    out += ["", "## Failed runs", ""]
    out += [f"- {c} on {s}: {outcomes[(c, s)].message}" for c, s in failed] or ["None."]
    return "\n".join(out) + "\n"
