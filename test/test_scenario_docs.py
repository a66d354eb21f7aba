"""docs/scenarios.md documents every key of the scenario format, every event quantity and
every ranked scorecard metric (a key added to a schema table without docs fails here)."""

from pathlib import Path

from drill_twin.metrics import RANKED
from drill_twin.scenario.schema import (CHANNELS, CONTROLLER_FIELDS, EVENT_FIELDS, QUANTITIES,
                                        SCENARIO_FIELDS, channel_fields)

DOC = (Path(__file__).resolve().parents[1] / "docs" / "scenarios.md").read_text()


def test_every_key_and_metric_is_documented():
    names = [f.name for f in SCENARIO_FIELDS + CONTROLLER_FIELDS + EVENT_FIELDS]
    names += [f.name for c in CHANNELS for f in channel_fields(c)] + list(CHANNELS)
    names += list(QUANTITIES) + list(RANKED)
    missing = [n for n in names if f"`{n}`" not in DOC and f"{n}:" not in DOC]
    assert not missing, missing
