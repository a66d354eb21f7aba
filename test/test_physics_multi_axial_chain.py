"""The multi_section model's axial-torsional drilling against an independent N-segment lumped
chain of the same string on the same rgd bit (``test/axial_chain_reference.py``: its own
right-hand side, RK4, depth of cut from its own (theta, U) history, no code of the model).

The damped case 5 drills from rest for 15 s (the table ramped to 60 rpm over 5 s, the block
at ten times its speed for 3 s, then at 30 m/h): loading, tagging bottom, the axial
stick phases and the axial-torsional oscillation. The chain of 100, 200 and 400 segments
(RK4 at 50 us; halving it moves the 200-segment chain's RMS gaps by under 1e-3 of
themselves) must come ever closer to the model at dt = 0.1 ms.
"""

import math

import numpy as np
import pytest

from axial_chain_reference import (P_LOAD_S, P_LOAD_X, P_RAMP, P_W0, chain_parameters,
                                   run_chain)
from axial_runs import LOAD_S, LOAD_X, RAMP_S, run_model
from drill_twin.case import load_case

DURATION_S, CHAIN_DT_S = 15.0, 5e-5
SEGMENTS = (100, 200, 400)


@pytest.fixture(scope="module")
def runs():
    case = load_case("case5_axial_torsional_2000m").with_changes(
        string_axial_damping_n_s_m2=20.0, string_damping_nm_s_rad_m=0.05)
    model = run_model(case, 1e-4, DURATION_S)
    chains = []
    for n in SEGMENTS:
        g = chain_parameters(case, n)
        g[P_W0], g[P_RAMP], g[P_LOAD_S], g[P_LOAD_X] = 2 * math.pi, RAMP_S, LOAD_S, LOAD_X
        w, wob, _, _ = run_chain(g, DURATION_S, CHAIN_DT_S, int(round(1e-3 / CHAIN_DT_S)))
        chains.append((w, wob))
    return model, chains


def test_the_chain_converges_to_the_model(runs):
    """The RMS gap of the bit speed and of the WOB falls with every doubling of the
    segments (measured 2.4, 1.0, 0.66 % of 2 pi rad/s and 1.9, 1.2, 0.9 % of the WOB), to
    within 1.5 % at 400 segments."""
    (t, w0, wob0, _), chains = runs
    scale_wob = wob0[t >= 7.0].mean()
    gaps = np.array([(math.sqrt(np.mean((w - w0) ** 2)) / (2 * math.pi),
                      math.sqrt(np.mean((wob - wob0) ** 2)) / scale_wob) for w, wob in chains])
    assert np.all(np.diff(gaps, axis=0) < 0.0), gaps
    assert np.all(gaps[-1] <= 1.5e-2), gaps


def test_the_chain_s_ranges_approach_the_model_s(runs):
    """Over the last 8 s, the 1st and 99th percentiles of the bit speed and of the WOB of
    the 400-segment chain within 1.5 % of the model's."""
    (t, w0, wob0, _), chains = runs
    keep = t >= 7.0
    w, wob = chains[-1]
    for a, b in ((w, w0), (wob, wob0)):
        assert np.percentile(a[keep], [1, 99]) == pytest.approx(
            np.percentile(b[keep], [1, 99]), rel=1.5e-2)
