"""docs/scenarios.md documents every key of the scenario format and every event quantity;
docs/scorecard.md every scorecard metric (ranked or not) and every column of scorecard.csv
(a key, metric or column added to the code without docs fails here)."""

from dataclasses import fields
from pathlib import Path

from drill_twin.evaluate.tables import AXIAL_CSV_COLUMNS as CSV_COLUMNS
from drill_twin.metrics import METRICS
from drill_twin.metrics.ranking import PRIMARY_WEIGHTS, SECONDARY_WEIGHTS, VERDICTS
from drill_twin.scenario.schema import (AUTODRILLER_FIELDS, CHANNELS, CONTROLLER_FIELDS,
                                        DOWNHOLE_FIELDS, EVENT_FIELDS, OBJECTIVE_FIELDS,
                                        SCENARIO_FIELDS, TELEMETRY_FIELDS, channel_fields,
                                        downhole_channel_fields, quantities)
from drill_twin.sensors.channels import at
from drill_twin.sensors.telemetry import PRESETS

DOCS = Path(__file__).resolve().parents[1] / "docs"
DOC = (DOCS / "scenarios.md").read_text()
SCORECARD_DOC = (DOCS / "scorecard.md").read_text()


def _missing(names, text):
    return [n for n in names if f"`{n}`" not in text and f"{n}:" not in text]


def test_every_key_is_documented():
    names = [f.name for f in SCENARIO_FIELDS + CONTROLLER_FIELDS + EVENT_FIELDS +
             OBJECTIVE_FIELDS + AUTODRILLER_FIELDS]
    names += [f.name for c in at("surface") for f in channel_fields(c.name)] + list(CHANNELS)
    names += [f.name for f in DOWNHOLE_FIELDS + TELEMETRY_FIELDS]
    names += [f.name for c in at("downhole") for f in downhole_channel_fields(c.name)]
    names += list(quantities()) + list(PRESETS)
    assert not _missing(names, DOC)


def test_every_metric_csv_column_verdict_and_weight_is_documented():
    metrics = [m.name for m in METRICS if m.name != "event_times_s"]
    assert not _missing(metrics, SCORECARD_DOC)
    assert not [c for c in CSV_COLUMNS if c not in SCORECARD_DOC]
    assert all(f"`{v}`" in SCORECARD_DOC for v in VERDICTS)
    for term, weight in {**PRIMARY_WEIGHTS, **SECONDARY_WEIGHTS}.items():
        assert f"| {term} | {weight:g} |" in SCORECARD_DOC, term     # each weight, stated
