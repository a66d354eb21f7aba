"""Drilling ahead through the multi_section model's shortcut (the contract's ``grow``,
:mod:`drill_twin.physics.models.multi_section_drill`) gives the numbers of the general live
change bit for bit: a plant that takes it and one that never does (its contract without
``grow``), driven alike, hold the same parameters, state, history and sub-lines after every
change and every period; across the changes the shortcut leaves to the general path (a new
number of sub-lines, a longer ring) and on the standard battery's own hour of drilling ahead.
Changes that are not a small growth of the top section alone never take it."""

from dataclasses import fields, replace

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.physics import Plant
from drill_twin.physics.models import multi_section as model

DT_S = 1e-3


def _pair(case):
    """(plant with the shortcut, plant without it, the shortcut's answers: True taken)."""
    fast, general = Plant(case, "multi_section", DT_S), Plant(case, "multi_section", DT_S)
    general.spec = replace(general.spec, grow=None)
    taken = []

    def counting(*args):
        out = model.MODEL.grow(*args)
        taken.append(out is not None)
        return out

    fast.spec = replace(fast.spec, grow=counting)
    return fast, general, taken


def _assert_same(fast, general):
    for name in ("params", "state", "history"):
        a, b = getattr(fast, name), getattr(general, name)
        assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True), name
    lf, lg = fast.structure, general.structure
    for f in fields(lf):
        assert np.array_equal(getattr(lf, f.name), getattr(lg, f.name)), f.name


def _drive(fast, general, cases, torque_nm=26000.0, steps=200):
    for case in cases:
        fast.set_case(case)
        general.set_case(case)
        _assert_same(fast, general)
        fast.step(torque_nm, steps)
        general.step(torque_nm, steps)
        _assert_same(fast, general)


def test_growing_across_new_sub_lines_and_a_longer_ring_is_the_general_change_bit_for_bit():
    """0.4 m a change (an eighth of ``c dt``), 120 m in all: the tail line lengthens by a
    step of wave travel every 8 changes (a longer ring while it is the longest line), and the
    top section gains a sub-line every ``k`` steps (31 here, 99 m); the state carries the
    motion against the wall."""
    case = load_case("case4")
    fast, general, taken = _pair(case)
    fast.step(26000.0, 3000)
    general.step(26000.0, 3000)
    top, rows, lines = case.sections[0].length_m, [], []
    for i in range(1, 301):
        new = case.with_top_section_length(top + 0.4 * i)
        _drive(fast, general, [new])
        rows.append(fast.history.shape[0])
        lines.append(fast.structure.n_lines)
    assert len(set(rows)) > 1 and len(set(lines)) > 1       # both fallbacks were met
    assert 0 < taken.count(False) < 0.5 * len(taken) and taken.count(True) > 150
    assert fast.structure.top_m[-1] + fast.structure.length_m[-1] == pytest.approx(
        case.string_length_m + 0.4 * 300, abs=1e-9)


def test_the_battery_s_hour_of_drilling_ahead_takes_the_shortcut_and_stays_bit_for_bit():
    """The scenario's own cases (the timeline's copies of the case, 1.7 mm a period)."""
    from drill_twin.scenario import load_scenario

    tl = load_scenario("standard/drill_ahead_1h_case4").timeline(model="multi_section",
                                                                 dt_s=DT_S)
    fast, general, taken = _pair(tl.initial_case)
    _drive(fast, general, [tl.case(k) for k in range(300, 900)])
    assert all(taken)


@pytest.mark.parametrize("change", ["wob", "shorter", "jump", "same", "axial"])
def test_any_other_change_takes_the_general_path(change):
    case = load_case("case4")
    if change == "axial":
        case = case.with_changes(axial_dynamics=1.0, bit_rock_law="rgd")
    top = case.sections[0].length_m
    new = {"wob": lambda: case.with_changes(
               weight_on_bit_n=case.weight_on_bit_n + 1.0,
               section_lengths_m=(top + 0.1,) + case.section_lengths_m[1:],
               pipe_length_m=case.pipe_length_m + 0.1),
           "shorter": lambda: case.with_top_section_length(top - 0.1),
           "jump": lambda: case.with_top_section_length(top + 1.01 * case.wave_speed_m_s * DT_S),
           "same": lambda: case.with_changes(weight_on_bit_n=case.weight_on_bit_n),
           "axial": lambda: case.with_top_section_length(top + 0.1)}[change]()
    fast, general, taken = _pair(case)
    fast.step(26000.0, 500)
    general.step(26000.0, 500)
    _drive(fast, general, [new])
    assert taken == [False]
