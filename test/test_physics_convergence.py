"""Convergence in dt of every registered model (the acceptance test of docs/model.md,
Friction).

* Smooth runs, one per model of the registry (a new model adds its own to SMOOTH_RUNS): the
  error against a dt/16 run drops about fourfold per halving of dt.
* Stick-slip figures: the plants handle sticking explicitly (a stuck bit is held at exactly
  zero speed), so stick fraction, stick-slip period and peak bit speed must settle as dt
  shrinks, and must not hinge on the speed band the metric uses to call a sample "stuck".
  (multi_section's in the node spacing: test_physics_node_spacing.py.)
"""

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.metrics import summarize
from drill_twin.physics import MODELS, simulate

DURATION_S = 60.0
COARSE_S, FINE_S = 1e-3, 2.5e-4
BANDS_RAD_S = (1e-6, 1e-4, 1e-3, 1e-2)

POINTS = [("case2", "lumped", 9250.0), ("case2", "distributed", 9250.0),
          ("case1", "lumped", 12000.0), ("case1", "distributed", 12000.0),
          ("case3", "distributed", 10000.0)]


@pytest.fixture(scope="module", params=POINTS, ids=lambda p: "-".join(map(str, p)))
def runs(request):
    name, model, torque = request.param
    case = load_case(name)
    return {dt: simulate(case, model=model, table_torque_nm=torque, duration_s=DURATION_S,
                         dt_s=dt) for dt in (COARSE_S, FINE_S)}


def _summaries(runs, band):
    return [summarize(r.time_s, r.table_speed_rad_s, r.bit_speed_rad_s,
                      stick_band_rad_s=band) for r in (runs[COARSE_S], runs[FINE_S])]


def _rel(a, b):
    return abs(a - b) / abs(b)


def test_stick_fraction_and_peak_bit_speed_converge_in_dt(runs):
    coarse, fine = _summaries(runs, 1e-3)
    assert fine.regime == coarse.regime == "stick_slip"
    assert _rel(coarse.stick_fraction, fine.stick_fraction) < 0.01
    assert _rel(coarse.bit_speed_max_rad_s, fine.bit_speed_max_rad_s) < 0.01
    assert coarse.stick_cycles == fine.stick_cycles >= 2
    assert _rel(coarse.stick_period_s, fine.stick_period_s) < 0.01
    assert _rel(coarse.mean_table_speed_rad_s, fine.mean_table_speed_rad_s) < 0.01


@pytest.mark.parametrize("band", BANDS_RAD_S)
def test_convergence_holds_for_every_stick_band(runs, band):
    coarse, fine = _summaries(runs, band)
    assert _rel(coarse.stick_fraction, fine.stick_fraction) < 0.01
    assert _rel(coarse.bit_speed_max_rad_s, fine.bit_speed_max_rad_s) < 0.01


def test_stick_fraction_hardly_depends_on_the_band(runs):
    """Only the few samples of each breakaway and each stop lie inside a band.

    Up to the default band (1e-3 rad/s = 0.01 rpm) that is under 3 % of the stuck time; a
    band ten times wider also counts the slow first milliseconds after breakaway (about 6 %
    more stuck time in case 1, whose stick phases are short).
    """
    fractions = [_summaries(runs, band)[1].stick_fraction for band in BANDS_RAD_S[:3]]
    assert (max(fractions) - min(fractions)) / max(fractions) < 0.03


def test_a_stuck_bit_is_held_at_exactly_zero(runs):
    """No chatter through zero: the plant has no band of its own."""
    w_b = runs[FINE_S].bit_speed_rad_s
    tiny = (np.abs(w_b) < 1e-9)
    assert tiny.mean() > 0.05
    assert np.all(w_b[tiny] == 0.0)
    # while stuck the bit does not creep: its angle is constant over each stuck stretch
    theta = runs[FINE_S].bit_angle_rad
    both = tiny[1:] & tiny[:-1]
    assert np.all(np.diff(theta)[both] == 0.0)


def _smooth_torque(t):
    return 9000.0 + 3000.0 * np.sin(0.9 * np.asarray(t, dtype=float))


def _pipe_of_whole_steps():
    """case 2 frictionless, its pipe exactly 0.628 s long (a whole number of steps at every
    dt tried), so the check isolates Heun's stages; the D-L delay-line interpolation is
    checked against the chain and by the energy balance."""
    base = load_case("case2")
    return base.with_changes(weight_on_bit_n=0.0, pipe_length_m=0.628 * base.wave_speed_m_s)


def _sections_of_whole_steps():
    """case 4 with sections of 700, 30 and 30 steps of 2 ms and nodes every 16 such steps: at
    dt = 2, 1 and 0.5 ms (and the dt/16 reference) the sub-lines are the same in metres.
    Damped, no wall or bit friction, so nothing switches; the lines and nodes are exact, the
    ends are Heun steps."""
    case4 = load_case("case4")
    step_m = case4.wave_speed_m_s * 2e-3
    return case4.with_changes(
        weight_on_bit_n=0.0, wall_static_friction_coefficient=0.0,
        wall_coulomb_friction_coefficient=0.0, string_damping_nm_s_rad_m=0.1,
        section_lengths_m=[700 * step_m, 30 * step_m, 30 * step_m],
        friction_node_spacing_m=16 * step_m)


# model: (its smooth case, the bound on the error at dt = 1 ms relative to the peak speed)
SMOOTH_RUNS = {"lumped": (_pipe_of_whole_steps, 1e-6),          # measured ~2e-7
               "distributed": (_pipe_of_whole_steps, 1e-6),
               "multi_section": (_sections_of_whole_steps, 1e-5),
               "lumped_axial": (_pipe_of_whole_steps, 1e-6)}   # axial side off: lumped


def test_every_registered_model_has_a_smooth_run():
    assert set(SMOOTH_RUNS) == set(MODELS)


@pytest.mark.parametrize("model", MODELS)
def test_the_step_is_second_order_on_a_smooth_run(model):
    """Frictionless, time-varying torque: the error vs a dt/16 run drops ~4x per halving.
    A first-order slip (a stage reading the wrong wave, or the input held from the step
    start) would give ratios near 2."""
    make_case, bound = SMOOTH_RUNS[model]
    case = make_case()

    def run(dt):
        return simulate(case, model=model, table_torque_nm=_smooth_torque, duration_s=20.0,
                        dt_s=dt, output_dt_s=0.01)

    ref = run(1.25e-4)
    errors = []
    for dt in (2e-3, 1e-3, 5e-4):
        r = run(dt)
        errors.append(max(np.abs(r.table_speed_rad_s - ref.table_speed_rad_s).max(),
                          np.abs(r.bit_speed_rad_s - ref.bit_speed_rad_s).max()))
    ratios = [a / b for a, b in zip(errors, errors[1:])]
    assert all(r > 3.5 for r in ratios), (errors, ratios)
    assert errors[1] < bound * np.abs(ref.table_speed_rad_s).max(), errors


def _long_sticks(t, w_b, min_s=0.1, stutter_s=0.05):
    """Start times of the stick phases longer than ``min_s`` in the second half. (The bit
    also grazes zero for 10-40 ms now and then; those touch-downs come and go with dt and
    spacing, so the metric's cycle count would too: they are left out here. Likewise a
    stick phase can stutter, a slip of a few ms splitting it in two near its end, at one dt
    and not at the next, with the end-step integrator as with the earlier Heun step: a slip
    shorter than ``stutter_s`` does not end a stick phase.)"""
    stuck = np.concatenate([[False], w_b == 0.0, [False]])
    edges = np.flatnonzero(np.diff(stuck.astype(int)))
    starts, ends = edges[::2], edges[1::2]
    t_end = t[np.minimum(ends, len(t) - 1)]
    join = np.flatnonzero(t[starts[1:]] - t_end[:-1] < stutter_s)
    starts, ends = np.delete(starts, join + 1), np.delete(ends, join)
    keep = (t[np.minimum(ends, len(t) - 1)] - t[starts] > min_s) & (t[starts] >= t[-1] / 2)
    return t[starts[keep]]


def test_multi_section_stick_slip_figures_converge_in_dt():
    """case 4 as shipped, 26 kN m: the figures of the second half of a 60 s run."""
    case4 = load_case("case4")

    def figures(dt_s):
        res = simulate(case4, model="multi_section", table_torque_nm=26000.0,
                       duration_s=60.0, dt_s=dt_s, output_dt_s=1e-3)
        return summarize(res.time_s, res.table_speed_rad_s, res.bit_speed_rad_s), \
            _long_sticks(res.time_s, res.bit_speed_rad_s)

    (coarse, c_sticks), (fine, f_sticks) = (figures(dt) for dt in (1e-3, 2.5e-4))
    period = (np.diff(c_sticks).mean(), np.diff(f_sticks).mean())
    report = (f"stick {coarse.stick_fraction:.4f} vs {fine.stick_fraction:.4f}, peak "
              f"{coarse.bit_speed_max_rad_s:.4f} vs {fine.bit_speed_max_rad_s:.4f} rad/s, "
              f"long sticks {len(c_sticks)} vs {len(f_sticks)}, period {period[0]:.4f} vs "
              f"{period[1]:.4f} s")
    assert coarse.regime == fine.regime == "stick_slip", report
    assert len(c_sticks) == len(f_sticks) >= 3, report
    assert _rel(*period) < 0.01, report
    assert _rel(coarse.stick_fraction, fine.stick_fraction) < 0.01, report
    assert _rel(coarse.bit_speed_max_rad_s, fine.bit_speed_max_rad_s) < 0.01, report
    assert _rel(coarse.mean_table_speed_rad_s, fine.mean_table_speed_rad_s) < 0.01, report
