"""Convergence of the axial-torsional limit cycle of the multi_section model in its node
spacing and in dt (docs/model.md, Axial waves in the multi_section model; the torsional
version: test_physics_node_spacing.py).

The damped case 5 (the variant of test_physics_multi_axial.py: its drilling settles into a
regular axial-torsional oscillation) drills from rest for 15 s; its limit cycle over the last
8 s is summed up by the period, the bit-speed range and the WOB range (axial_runs.
cycle_metrics). The node spacing carries the string's axial and torsional damping and
places the nodes of both grids (axial: round(h / (c_a dt)) steps per node); spacings of 400,
200, 100, 50 and 25 m at dt = 1 ms against a reference at 12.5 m and dt = 0.5 ms; in dt, the
default spacing at 1 and 0.5 ms against 0.1 ms.
"""

import numpy as np
import pytest

from axial_runs import cycle_metrics, run_model
from drill_twin.case import load_case

CASE5 = "case5_axial_torsional_2000m"
DAMPED = dict(string_axial_damping_n_s_m2=20.0, string_damping_nm_s_rad_m=0.05)
SPACINGS_M = (400.0, 200.0, 100.0, 50.0, 25.0)
DURATION_S, FROM_S = 15.0, 7.0


def _cycle(case, dt_s):
    t, w, wob, _ = run_model(case, dt_s, DURATION_S)
    figures, crossings = cycle_metrics(t, w, wob, FROM_S)
    assert crossings >= 8, crossings                   # a limit cycle, not a transient
    return figures


def _gap(figures, ref):
    """The largest gap of (period, bit speed min, max, WOB min, max): the period relative to
    the reference's, the speeds to its bit-speed range, the WOBs to its WOB range."""
    scale = np.array([ref[0], ref[2] - ref[1], ref[2] - ref[1], ref[4] - ref[3],
                      ref[4] - ref[3]])
    return float(np.max(np.abs(figures - ref) / scale))


@pytest.fixture(scope="module")
def damped():
    return load_case(CASE5).with_changes(**DAMPED)


def test_the_limit_cycle_converges_in_the_node_spacing(damped):
    """The gap to the reference falls with every halving of the spacing (measured: 0.086,
    0.054, 0.041, 0.018, 0.0019 of the ranges, the WOB's minimum the slowest) and is within
    0.5 % at 25 m, the coarsest spacing at least 3 % away (the test can see a spacing)."""
    ref = _cycle(damped.with_changes(friction_node_spacing_m=12.5), 5e-4)
    gaps = [_gap(_cycle(damped.with_changes(friction_node_spacing_m=h), 1e-3), ref)
            for h in SPACINGS_M]
    assert all(b < a for a, b in zip(gaps, gaps[1:])), gaps
    assert gaps[-1] <= 5e-3 and gaps[0] >= 3e-2, gaps


def test_the_limit_cycle_converges_in_dt(damped):
    """At the default spacing (100 m), against dt = 0.1 ms: at dt = 1 and 0.5 ms the period,
    the bit speed's minimum and maximum and the WOB's maximum within 1e-3 (of the period, of
    the ranges; measured at 1 ms: 1.9e-4, 4.4e-4, 3.1e-4, 4.7e-4), the WOB's minimum, the
    sharpest corner of the cycle, within 4 % at 1 ms and 1.2 % at 0.5 ms (measured: 2.9 %,
    0.82 %); every gap falls with dt."""
    ref = _cycle(damped, 1e-4)
    scale = np.array([ref[0], ref[2] - ref[1], ref[2] - ref[1], ref[4] - ref[3],
                      ref[4] - ref[3]])
    gaps = [np.abs(_cycle(damped, dt) - ref) / scale for dt in (1e-3, 5e-4)]
    for gap, wob_min in zip(gaps, (4e-2, 1.2e-2)):
        assert np.all(gap[[0, 1, 2, 4]] <= 1e-3) and gap[3] <= wob_min, gap
    assert np.all(gaps[1] < gaps[0]), gaps
