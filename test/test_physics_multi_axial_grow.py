"""Drilling ahead on the multi_section string with its axial side on
(:mod:`drill_twin.physics.models.multi_section_axial_grow`, docs/model.md, Axial waves in the
multi_section model): a growth of the top section keeps every untouched torsional and axial
sub-line's waves, the node modes, the bit's axial state and the bottom-hole surface bit for
bit; it kicks nothing (the WOB, the hook load and the bit speeds against the same run without
the growth); it injects no energy (the waves' stored energy changes by no more than the added
pipe holds); a jump of the string is refused."""

import math

import numpy as np
import pytest

from axial_runs import LOAD_S, LOAD_X, axial_slot
from drill_twin.case import load_case
from drill_twin.physics import Plant
from drill_twin.physics.models import multi_section_axial_lines as mal
from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models.multi_section import lines_of
from drill_twin.physics.models.multi_section_axial_grow import lines_growth
from drill_twin.physics.models.multi_section_axial_model import axial_lines_of

CASE5 = "case5_axial_torsional_2000m"
DAMPED = dict(string_axial_damping_n_s_m2=20.0, string_damping_nm_s_rad_m=0.05)
DT_S = 1e-3
SPEED = 2.0 * math.pi


def _drilling(case, seconds=6.0):
    """The table ramped to 60 rpm over 5 s, the block at LOAD_X V_0 until LOAD_S then V_0."""
    plant = Plant(case, "multi_section", DT_S, drive="table_speed")
    for k in range(int(round(seconds / DT_S))):
        plant.set_hoist_speed(case.block_speed_m_s * (LOAD_X if k * DT_S < LOAD_S else 1.0))
        plant.step_table_speed(min(SPEED, SPEED * (k + 1) * DT_S / 5.0))
    return plant


@pytest.fixture(scope="module")
def damped():
    case = load_case(CASE5).with_changes(**DAMPED)
    return case, _drilling(case)


def _by_age(x, hist):
    m = hist.shape[0]
    return hist[(int(x[ms.HEAD]) - np.arange(m)) % m]


def _grown(case, change_m):
    return case.with_changes(pipe_length_m=case.pipe_length_m + change_m)


@pytest.mark.parametrize("change_m", [1.7e-3, 8.3e-5, -1.7e-3])
def test_the_untouched_sub_lines_and_the_bit_keep_their_state_bit_for_bit(damped, change_m):
    """Both grids' untouched columns (by age, over the common ring), every untouched node
    mode, the bit's axial state, the surface ring and the law's state are copied exactly;
    the tail is new (it differs from a plain copy)."""
    case, plant = damped
    new_case = _grown(case, change_m)
    old_t, new_t = lines_of(case, DT_S), lines_of(new_case, DT_S)
    old_a, new_a = axial_lines_of(case, DT_S), axial_lines_of(new_case, DT_S)
    tg, ag = lines_growth(case, old_t, new_case, new_t), lines_growth(case, old_a, new_case,
                                                                       new_a)
    assert tg is not None and ag is not None
    grown = plant.copy()
    grown.set_case(new_case)
    A, B = _by_age(plant.state, plant.history), _by_age(grown.state, grown.history)
    rows = min(A.shape[0], B.shape[0])
    for growth, old, new, c_old, c_new in ((tg, old_t, new_t, 0, 0),
                                           (ag, old_a, new_a, 2 * old_t.n_lines,
                                            2 * new_t.n_lines)):
        p, old_end, new_end = growth
        keep_old = np.r_[0:p, old_end:old.n_lines]
        keep_new = np.r_[0:p, new_end:new.n_lines]
        for side_old, side_new in ((0, 0), (old.n_lines, new.n_lines)):
            assert np.array_equal(A[:rows, c_old + side_old + keep_old],
                                  B[:rows, c_new + side_new + keep_new])
        tail = B[:rows, c_new + p:c_new + new_end]
        assert not np.array_equal(tail, A[:rows, c_old + p:c_old + old_end][:, :tail.shape[1]])
    n_old, n = old_t.n_lines, new_t.n_lines
    assert np.array_equal(plant.state[:ms.HEAD], grown.state[:ms.HEAD])
    assert np.array_equal(plant.state[ms.MODES + n_old:], grown.state[ms.MODES + n:])
    p = tg[0]
    assert np.array_equal(plant.state[ms.MODES:ms.MODES + p + 1],
                          grown.state[ms.MODES:ms.MODES + p + 1])
    assert grown.bit_travel_m == plant.bit_travel_m
    assert not np.isnan(grown.state).any()


def _paired(case, growth_m, seconds, every_s=0.2):
    """Two copies of one drilling plant for ``seconds``: one grows its top section by
    ``growth_m`` every ``every_s``; (bit speed, WOB, hook load, table torque) each step."""
    plain, grown = _drilling(case), None
    grown = plain.copy()
    every = int(round(every_s / DT_S))
    out = np.empty((2, int(round(seconds / DT_S)), 4))
    length = case.pipe_length_m
    for k in range(out.shape[1]):
        if k % every == 0:
            length += growth_m
            grown.set_case(case.with_changes(pipe_length_m=length))
        for i, plant in enumerate((plain, grown)):
            plant.step_table_speed(SPEED)
            out[i, k] = (plant.bit_speed_rad_s, plant.weight_on_bit_n, plant.hook_load_n,
                         plant.torques_nm()[0])
    return out


def test_drilling_ahead_kicks_nothing():
    """The damped case 5 drilling, its string grown by 1.7 mm every 0.2 s (30 m/h) for 4 s,
    against the same run without the growth (scales: 60 rpm, and the mean WOB, hook load and
    table torque). The step after the first growth: every quantity within 1e-5 (measured:
    the WOB 1.2e-6, 0.1 N, the added pipe's weight at the bit; the bit speed 3.5e-8). Over
    the 4 s: the bit speed within 1e-3, the WOB within 6e-3, the hook load within 1.2e-3,
    the table torque within 4e-4 (measured: 3.1e-4, 2.8e-3, 5.6e-4, 1.8e-4, the largest at
    the WOB's sharp peaks: the string's response to 34 mm more pipe, the limit cycle's phase
    drifting with it); and that response is linear in the growth (half the growth, half the
    difference, to 5 %), as a smooth response to the length is and a kick of fixed size,
    or one from a mismatched re-sampling, is not."""
    case = load_case(CASE5).with_changes(**DAMPED)
    err = []
    for growth_m in (1.7e-3, 0.85e-3):
        plain, grown = _paired(case, growth_m, 4.0)
        scale = np.array([SPEED, plain[:, 1].mean(), plain[:, 2].mean(), plain[:, 3].mean()])
        diff = np.abs(grown - plain) / scale
        assert plain[:, 1].min() > 0.0                  # drilling, on the rock
        assert np.all(diff[0] <= 1e-5), diff[0]
        err.append(diff.max(axis=0))
    assert np.all(err[0] <= [1e-3, 6e-3, 1.2e-3, 4e-4]), err[0]
    assert np.all(np.abs(err[1] / err[0] - 0.5) <= 0.025), err[1] / err[0]


def _stored_energy(plant, tl, ax):
    """The waves' energy, dt / (4 Z) (D^2 + U^2) per sample in flight (a line's fraction of
    a step weighted by it), plus the bit's kinetic energy."""
    x, h = plant.state, plant.history
    rows, head, col, n = h.shape[0], int(x[ms.HEAD]), 2 * tl.n_lines, tl.n_lines
    e = 0.5 * plant.case.bit_inertia_kg_m2 * x[ms.W_B] ** 2 \
        + 0.5 * plant.case.bit_mass_kg * plant.bit_axial_velocity_m_s ** 2
    for lines, at in ((tl, 0), (ax, col)):
        na = lines.n_lines
        for j in range(na):
            d = lines.delay_steps[j]
            whole = int(math.floor(d))
            weight = np.r_[np.ones(whole), d - whole]
            r = (head - np.arange(whole + 1)) % rows
            e += DT_S / (4 * lines.impedance[j]) * np.sum(
                weight * (h[r, at + j] ** 2 + h[r, at + na + j] ** 2))
    return e


@pytest.mark.parametrize("change_m", [1.7e-3, -1.7e-3])
def test_a_growth_injects_no_energy(damped, change_m):
    """The waves' stored energy changes over the growth by what the added (or removed) pipe
    holds at the old tail's energy per metre, to 5 % (measured: +0.0600 J against 0.0595 J
    for 1.7 mm, -0.0590 J for -1.7 mm, of 157 kJ in the waves): the growth extends the
    tail's waves and injects nothing."""
    case, plant = damped
    new_case = _grown(case, change_m)
    old_t, old_a = lines_of(case, DT_S), axial_lines_of(case, DT_S)
    new_t, new_a = lines_of(new_case, DT_S), axial_lines_of(new_case, DT_S)
    before = _stored_energy(plant, old_t, old_a)
    grown = plant.copy()
    grown.set_case(new_case)
    after = _stored_energy(grown, new_t, new_a)
    tail = 0.0
    for lines, growth, at in ((old_t, lines_growth(case, old_t, new_case, new_t), 0),
                              (old_a, lines_growth(case, old_a, new_case, new_a),
                               2 * old_t.n_lines)):
        p, old_end, _ = growth
        one = _line_energy(plant, lines, at, range(p, old_end))
        tail += one / (lines.top_m[old_end - 1] + lines.length_m[old_end - 1] - lines.top_m[p])
    added = tail * change_m
    assert abs((after - before) - added) <= 0.05 * abs(added), (after - before, added)


def _line_energy(plant, lines, at, which):
    x, h = plant.state, plant.history
    rows, head, na = h.shape[0], int(x[ms.HEAD]), lines.n_lines
    e = 0.0
    for j in which:
        d = lines.delay_steps[j]
        whole = int(math.floor(d))
        weight = np.r_[np.ones(whole), d - whole]
        r = (head - np.arange(whole + 1)) % rows
        e += DT_S / (4 * lines.impedance[j]) * np.sum(
            weight * (h[r, at + j] ** 2 + h[r, at + na + j] ** 2))
    return e


def test_a_jump_of_the_string_is_refused_with_the_rule():
    """More than one step of wave travel at once, or a new section, is a clear error."""
    case = load_case(CASE5)
    plant = Plant(case, "multi_section", DT_S, drive="table_speed")
    plant.step_table_speed(SPEED, 50)
    for change in ({"section_lengths_m": [2100.0]}, {"pipe_length_m": 2010.0}):
        with pytest.raises(ValueError, match="only by drilling ahead"):
            plant.set_case(case.with_changes(**change))
    before = plant.history.copy()
    plant.set_case(_grown(case, 1e-3))                 # a period's drilling ahead is not
    assert plant.history.shape == before.shape


def test_the_hoist_slots_survive_a_growth(damped):
    """The block speed held and the hook's state stay over a growth."""
    case, plant = damped
    grown = plant.copy()
    grown.set_case(_grown(case, 1.7e-3))
    assert grown.params[axial_slot(grown, "AX_V0")] == plant.params[axial_slot(plant, "AX_V0")]
    assert grown.hook_load_n == plant.hook_load_n
    assert grown.state[axial_slot(grown, "S_EL")] == plant.state[axial_slot(plant, "S_EL")]


def test_with_the_wall_coupling_the_wall_nodes_keep_their_state():
    """The deviated case 4 with the rgd law (the axial nodes are the torsional ones, each
    with a stuck flag and a slip direction): a growth keeps the untouched wall nodes' state
    bit for bit and the hook load of the next second within 1e-6 of the run without it."""
    case = load_case("case4_deviated_rgd_4700m")
    plant = Plant(case, "multi_section", DT_S, drive="table_speed")
    for k in range(3000):
        plant.set_hoist_speed(case.block_speed_m_s * LOAD_X)
        plant.step_table_speed(min(SPEED, SPEED * (k + 1) * DT_S / 5.0))
    new_case = _grown(case, 1.7e-3)
    old_t, new_t = lines_of(case, DT_S), lines_of(new_case, DT_S)
    p, old_end, new_end = lines_growth(case, old_t, new_case, new_t)
    grown = plant.copy()
    grown.set_case(new_case)
    at_old, at_new = axial_slot(plant, "AX_NODE_X"), axial_slot(grown, "AX_NODE_X")
    nodes_old = plant.state[int(plant.params[at_old]):].reshape(-1, mal.N_NODE_STATE)
    nodes_new = grown.state[int(grown.params[at_new]):].reshape(-1, mal.N_NODE_STATE)
    assert len(nodes_new) == new_t.n_lines
    assert np.array_equal(nodes_old[np.r_[0:p + 1, old_end:old_t.n_lines]],
                          nodes_new[np.r_[0:p + 1, new_end:new_t.n_lines]])
    assert not np.isnan(grown.state).any()
    hooks = []
    for _ in range(1000):
        for one in (plant, grown):
            one.step_table_speed(SPEED)
        hooks.append((plant.hook_load_n, grown.hook_load_n))
    hooks = np.array(hooks)
    assert np.abs(hooks[:, 0] - hooks[:, 1]).max() <= 1e-6 * np.abs(hooks[:, 0]).mean()
