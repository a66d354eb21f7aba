"""A bit-rock law's own case keys live in the law's module, and only there.

The recipe "how to add a bit-rock law" with a case key of its own is followed in a fresh
interpreter in ``test_recipes.py`` (with the model recipe: one compile of the core). Here,
in-process: the law contract's checks of the key rows, and the built-in laws' keys.
"""

import types

import pytest

from drill_twin.case import CaseError, load_case
from drill_twin.case.key import Key, option
from drill_twin.case.schema import LIVE_KEYS, case_keys, law_keys, live_keys
import drill_twin.physics.laws as laws


def _law(name: str, keys) -> types.ModuleType:
    module = types.ModuleType(name)
    for attr in laws.PROVIDES:
        setattr(module, attr, getattr(laws.LAWS["stribeck"], attr))
    module.NAME, module.CASE_KEYS = name, tuple(keys)
    return module


def test_a_law_key_without_a_default_or_not_a_key_row_is_refused_at_registration():
    """Checked before anything else, so the registry is left as it was."""
    required = Key("required_test_key", float, "-", "a key every file would need")
    for keys, match in (([required], "needs a default"), (["plain_name"], "not a .*Key row")):
        with pytest.raises(ValueError, match=match):
            laws.register_law(_law("bad_test", keys))
        assert "bad_test" not in laws.LAWS
    rgd_row = laws.LAWS["rgd"].CASE_KEYS[0]
    changed = option(rgd_row.name, "Pa", "another meaning", 0.0, 1.0, "", 0.5)
    with pytest.raises(ValueError, match="another law's"):
        laws.register_law(_law("clash_test", [changed]))
    assert "clash_test" not in laws.LAWS


def test_a_law_key_that_is_a_key_of_the_schema_is_refused_where_the_keys_are_asked(
        monkeypatch):
    """The schema's own names stay its own: a law cannot redefine ``bit_radius_m``."""
    row = option("bit_radius_m", "m", "a second bit radius", 0.0, 1.0, "", 0.1)
    monkeypatch.setitem(laws.LAWS, "schema_clash_test", _law("schema_clash_test", [row]))
    with pytest.raises(ValueError, match="bit_radius_m are keys of the case schema already"):
        case_keys()


def test_the_built_in_laws_keys_are_case_keys_and_read_as_attributes():
    """The rgd law's rows are its module's: in the schema's keys after the schema's own, read
    from a case as ``case.<key>``, and no field of Case."""
    import dataclasses

    from drill_twin.case import Case

    rgd = laws.LAWS["rgd"]
    assert law_keys() == rgd.CASE_KEYS and case_keys()[-len(rgd.CASE_KEYS):] == rgd.CASE_KEYS
    assert live_keys() == LIVE_KEYS      # rgd's live key, the weight on bit, is the schema's
    assert not {k.name for k in rgd.CASE_KEYS} & {f.name for f in dataclasses.fields(Case)}
    case = load_case("case5_axial_torsional_2000m")
    assert case.rgd_force_ratio == 0.6 and case.bit_blade_count == 4.0
    changed = dataclasses.replace(case, rgd_force_ratio=0.7)
    assert changed.rgd_force_ratio == 0.7 and changed != case and hash(changed) != hash(case)
    assert changed.to_dict()["rgd_force_ratio"] == 0.7
    assert case.with_changes(rgd_force_ratio=0.7) == changed
    with pytest.raises(TypeError, match="unexpected key 'rgd_force_ratoi'"):
        dataclasses.replace(case, rgd_force_ratoi=0.7)
    with pytest.raises(CaseError, match="did you mean 'rgd_force_ratio'"):
        case.with_changes(rgd_force_ratoi=0.7)
    with pytest.raises(AttributeError, match="no attribute 'rgd_force_ratoi'"):
        case.rgd_force_ratoi
