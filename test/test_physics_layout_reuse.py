"""The multi_section layout while drilling ahead: its compiled passes and the wall integral's
reuse of the rows that did not move (:mod:`drill_twin.physics.models.multi_section_lines`)
give, bit for bit, the layout and the parameter vector that the module's rule gives computed
anew for each case. The reference is written here, one sub-line at a time in plain Python
(the rule's words: ``k`` steps per node, the last sub-line of a section between ``k/2`` and
``3k/2``, each node half of each neighbour's damping and wall friction, the wall integral by
the 16-point midpoint rule), on cases reached by drilling ahead across a change of the
number of sub-lines, after a jump, interleaved between two well paths, and on a vertical
well."""

import math

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models.multi_section_lines import pack_parameters, sub_lines

DT_S = 1e-3


def _wall(case, top, length):
    """integral of sin(inclination) dx over [top, top + length], the 16-point midpoint rule
    (the numbers as numpy forms them: each row's mean of its 16 sines)."""
    if case.well_path.vertical:
        return 0.0
    x = top + (np.arange(16) + 0.5) / 16 * length
    return float(np.sin(np.radians(np.interp(x, case.well_path.measured_depths_m,
                                             case.well_path.inclinations_deg))).mean()
                 * length)


def reference(case, dt_s):
    c = case.wave_speed_m_s
    k = max(1, int(round(case.friction_node_spacing_m / (c * dt_s))))
    lines = []                                      # (section, top, length, delay)
    for i, s in enumerate(case.sections):
        delay = s.length_m / (c * dt_s)
        m = max(1, int(math.floor(delay / k + 0.5)))
        rest = delay - (m - 1) * k
        if rest < 1.0 and m > 1:
            m, rest = m - 1, rest + k
        at = s.top_depth_m
        for d in [float(k)] * (m - 1) + [rest]:
            lines.append([i, at, d * c * dt_s, d])
            at += d * c * dt_s
        lines[-1][2] = s.bottom_depth_m - lines[-1][1]
    n = len(lines)
    sec = [line[0] for line in lines]
    half = [0.5 * line[2] for line in lines]
    damp = [case.string_damping_nm_s_rad_m * h for h in half]
    q_r = [case.sections[i].buoyed_weight_n_m * case.sections[i].outer_radius_m for i in sec]
    upper = [_wall(case, line[1], h) * q for line, h, q in zip(lines, half, q_r)]
    lower = [_wall(case, line[1] + h, h) * q for line, h, q in zip(lines, half, q_r)]
    node_damp = [0.0] + [damp[j - 1] + damp[j] for j in range(1, n)]
    node_wall = [0.0] + [lower[j - 1] + upper[j] for j in range(1, n)]
    bit_wall = lower[-1]
    if n > 1:
        node_wall[1] += upper[0]
    else:
        bit_wall += upper[0]
    mu_s, mu_c = case.wall_static_friction_coefficient, case.wall_coulomb_friction_coefficient
    z = [case.sections[i].impedance_nm_s_rad for i in sec]
    return {"section": sec, "top_m": [line[1] for line in lines],
            "length_m": [line[2] for line in lines], "delay_steps": [line[3] for line in lines],
            "impedance": z, "node_damping": node_damp,
            "node_static_nm": [mu_s * w for w in node_wall],
            "node_coulomb_nm": [mu_c * w for w in node_wall], "top_damping": damp[0],
            "bit_damping": damp[-1], "bit_static_nm": mu_s * bit_wall,
            "bit_coulomb_nm": mu_c * bit_wall}


def reference_blocks(layout):
    """The per-line blocks of the parameter vector, one line at a time."""
    n = layout.n_lines
    out = np.empty(ms.N_BLOCKS * n)
    for j in range(n):
        arriving = float(layout.delay_steps[j]) - 1.0
        i0 = math.floor(arriving)
        z = layout.impedance
        inv = 0.0 if j == 0 else 1.0 / (z[j - 1] + z[j] + layout.node_damping[j])
        for b, v in ((ms.B_I0, i0), (ms.B_F, arriving - i0), (ms.B_Z, z[j]), (ms.B_INV, inv),
                     (ms.B_TS, layout.node_static_nm[j]), (ms.B_TC, layout.node_coulomb_nm[j]),
                     (ms.B_C, layout.node_damping[j])):
            out[b * n + j] = v
    return out


def _check(case):
    layout, want = sub_lines(case, DT_S), reference(case, DT_S)
    for name, value in want.items():
        got = getattr(layout, name)
        assert np.array_equal(np.asarray(got), np.asarray(value)), name
    assert layout.section.dtype.kind == "i"
    p = pack_parameters(case, layout)
    n = layout.n_lines
    assert np.array_equal(p[ms.N_HEADER:ms.N_HEADER + ms.N_BLOCKS * n],
                          reference_blocks(layout))
    return layout


def _drilled(case, metres, periods):
    top = case.sections[0].length_m
    return [case.with_top_section_length(top + metres * i / periods) for i in range(periods)]


@pytest.mark.parametrize("name", ["case4", "case2"])
def test_drilling_ahead_lays_out_what_the_rule_lays_out_anew(name):
    case = load_case(name)
    # across a change of the number of sub-lines of the top section: 120 m in 40 periods
    seen = {_check(c).n_lines for c in _drilled(case, 120.0, 40)}
    assert len(seen) > 1
    # a jump, then drilling ahead again; then pulled back
    for c in _drilled(case.with_top_section_length(2000.0), 3.0, 5) + \
            _drilled(case, -2.0, 5):
        _check(c)


def test_two_well_paths_interleaved_keep_their_own_rows():
    deviated = load_case("case4")
    steeper = deviated.with_changes(survey_inclinations_deg=(0.0, 0.0, 75.0))
    assert not steeper.well_path.vertical and steeper.well_path != deviated.well_path
    for a, b in zip(_drilled(deviated, 5.0, 8), _drilled(steeper, 5.0, 8)):
        la, lb = _check(a), _check(b)
        assert not np.array_equal(la.node_static_nm, lb.node_static_nm)
