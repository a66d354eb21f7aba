"""The wave models' lumped ends at any inertia (docs/model.md, The ends of the wave models).

The drive and the bit of the distributed and multi_section models are integrated against
their line's impedance with the linear part exact and the bit's friction implicit, so a
small inertia no longer forces a small step:

* the end step itself: exact for a linear end against an RK4 integration written here, and
  the massless bit its algebraic limit, ``D w + T(w) = b`` with stick while ``|b| <= T_sb``,
  against a bisection written here with the Stribeck law written here;
* the issue's string, 2000 m of 5 in pipe over 200 m of 8 in collars, with a 1 kg m^2 bit
  (its step limit was 66 us with the earlier Heun ends): dt = 1 ms is accepted and agrees
  with dt = 0.1 ms and with the independent N-segment chain (test/chain_reference.py);
* the massless bit (bit inertia 0, set in the parameter vector: the case keys start at
  1e-6 kg m^2) and a heavy one (300 kg m^2) at dt = 1 ms against dt = 0.1 ms, sliding and
  in stick-slip (period, stick fraction, bit-speed range), and second order in dt;
* the new step limit: the bit's implicit equation has one root while ``D / psi(dt D / J)``
  exceeds the law's steepest negative slope; above it the error says so;
* both models share the ends: a massless D-L bit is the one-pipe-section multi_section's.
"""

import math

import numpy as np
import pytest

from chain_reference import chain_speeds, segment_counts
from drill_twin.case import load_case
from drill_twin.metrics import summarize
from drill_twin.physics import DtError, Plant, check_dt, max_dt_s, simulate
from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models import wave_ends as ends

COLLAR_OD_M, COLLAR_ID_M = 0.2032, 0.0714375          # 8 in collars (case 4's)


def issue_string(bit_inertia_kg_m2=1.0, **changes):
    """Case 2's rig and bit-rock law on 2000 m of 5 in pipe and 200 m of 8 in collars."""
    base = load_case("case2")
    return base.with_changes(
        section_names=["drill pipe", "collars"], section_lengths_m=[2000.0, 200.0],
        section_outer_diameters_m=[base.pipe_outer_diameter_m, COLLAR_OD_M],
        section_inner_diameters_m=[base.pipe_inner_diameter_m, COLLAR_ID_M],
        bit_inertia_kg_m2=bit_inertia_kg_m2, **changes)


def _rk4_end(inertia, damp, torque, a0, a1, w0, dt, n=20000):
    """J dw/dt = T - a(t) - D w, a linear from a0 to a1 over dt: RK4 with n sub-steps."""
    h, w = dt / n, w0

    def rate(t, w):
        return (torque - (a0 + (a1 - a0) * t / dt) - damp * w) / inertia

    for k in range(n):
        t = k * h
        k1 = rate(t, w)
        k2 = rate(t + h / 2, w + h / 2 * k1)
        k3 = rate(t + h / 2, w + h / 2 * k2)
        k4 = rate(t + h, w + h * k3)
        w += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return w


@pytest.mark.parametrize("inertia", [2122.0, 25.0, 1.0, 1e-3])
@pytest.mark.parametrize("damp", [722.0, 4170.0])
def test_the_end_step_is_exact_for_a_linear_end(inertia, damp):
    dt, torque, a0, a1, w0 = 1e-3, 12000.0, 3000.0, 5000.0, 4.0
    ours = ends.drive_end(torque, w0, a0, a1, inertia, damp, dt)
    assert ours == pytest.approx(_rk4_end(inertia, damp, torque, a0, a1, w0, dt), rel=1e-11)


def test_a_massless_end_is_the_algebraic_limit():
    damp, torque, a1 = 722.0, 12000.0, 5000.0
    assert ends.drive_end(torque, 4.0, 3000.0, a1, 0.0, damp, 1e-3) == (torque - a1) / damp
    near = ends.drive_end(torque, 4.0, 3000.0, a1, 1e-9, damp, 1e-3)
    assert near == pytest.approx((torque - a1) / damp, rel=1e-9)


def _stribeck_nm(case, speed):
    """The paper's Eq 8, written here: R W (mu_c + (mu_s - mu_c) exp(-gamma |w|))."""
    normal = case.bit_radius_m * case.weight_on_bit_n
    mu_s, mu_c = case.static_friction_coefficient, case.coulomb_friction_coefficient
    return normal * (mu_c + (mu_s - mu_c) * math.exp(-case.friction_decay_s_rad * abs(speed)))


def _algebraic_bit_speed(case, damp, b):
    """The massless bit: 0 while |b| <= T_sb, else the root of D w + sign(w) T(w) = b."""
    t_sb = _stribeck_nm(case, 0.0)
    if abs(b) <= t_sb:
        return 0.0
    s = math.copysign(1.0, b)
    lo, hi = 0.0, abs(b) / damp
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if damp * mid + _stribeck_nm(case, mid) < abs(b):
            lo = mid
        else:
            hi = mid
    return s * 0.5 * (lo + hi)


@pytest.mark.parametrize("was_stuck, w0", [(True, 0.0), (False, 6.0), (False, -2.0)])
def test_a_massless_bit_is_the_algebraic_limit_with_stick(was_stuck, w0):
    case = issue_string()
    plant = Plant(case, "multi_section", 1e-3)
    p, x = plant.params, plant.state
    o = int(p[ms.LAW_AT])
    damp = case.sections[-1].impedance_nm_s_rad + case.bha_damping_nm_s_rad
    t_sb = _stribeck_nm(case, 0.0)
    assert laws_slope(case) < damp                   # one root at J = 0
    for b1 in np.append(np.linspace(-2.5 * t_sb, 2.5 * t_sb, 40), [-t_sb, t_sb]):
        w, stuck = ends.bit_end(p, o, x, was_stuck, w0, 0.3 * b1, b1, 0.0, damp, 0.0, 0.0,
                                1e-3)
        expected = _algebraic_bit_speed(case, damp, b1)
        assert stuck == (expected == 0.0), b1
        assert w == pytest.approx(expected, rel=1e-12, abs=1e-12), b1
        if abs(b1) == t_sb:
            continue                                 # on the boundary: J = 0 only
        # and a bit of 1e-9 kg m^2 is that too, continuously
        w_near, _ = ends.bit_end(p, o, x, was_stuck, w0, 0.3 * b1, b1, 1e-9, damp, 0.0, 0.0,
                                 1e-3)
        assert w_near == pytest.approx(expected, rel=1e-6, abs=1e-9), b1


def laws_slope(case):
    """(T_sb - T_cb) gamma_b, the Stribeck law's steepest negative slope, written here."""
    return (_stribeck_nm(case, 0.0) - _stribeck_nm(case, math.inf)) * case.friction_decay_s_rad


def test_the_light_bit_on_collars_takes_the_step_its_shortest_section_allows():
    """Before: 'dt_s=0.001 s is too large ...: it must be at most 6.64e-05 s'."""
    case = issue_string()
    assert check_dt(case, "multi_section", 1e-3) == 1e-3
    assert max_dt_s(case, "multi_section") == min(s.wave_travel_time_s for s in case.sections)
    assert laws_slope(case) < case.sections[-1].impedance_nm_s_rad   # any dt: one root


def _plant_run(case, inertia, torque, dt_s, duration_s, out_dt_s=1e-3, steady=None):
    """(time, table speed, bit speed) every ``out_dt_s`` of a multi_section plant whose bit
    inertia is ``inertia`` (set in the parameter vector: 0 is a massless bit); ``torque(t)``
    is held over each output interval."""
    plant = Plant(case, "multi_section", dt_s)
    plant.params[ms.J_B] = inertia
    if steady is not None:
        plant.start_steady(*steady)
    every, n = int(round(out_dt_s / dt_s)), int(round(duration_s / out_dt_s))
    out = np.empty((n, 2))
    for i in range(n):
        plant.step(torque((i + 0.5) * out_dt_s), every)
        out[i] = plant.table_speed_rad_s, plant.bit_speed_rad_s
    return np.arange(1, n + 1) * out_dt_s, out[:, 0], out[:, 1]


def _rms(a, b, scale):
    return float(np.sqrt(np.mean((a - b) ** 2)) / scale)


@pytest.mark.parametrize("inertia", [0.0, 1.0, 300.0])
def test_sliding_at_1_ms_is_the_run_at_0_1_ms(inertia):
    """14 kN m from rest on the issue's string: the bit breaks away and slides on."""
    case = issue_string()
    runs = [_plant_run(case, inertia, lambda t: 14000.0, dt, 20.0) for dt in (1e-3, 1e-4)]
    (t, table, bit), (_, table_f, bit_f) = runs
    assert summarize(t, table_f, bit_f).regime == "smooth"
    scale = float(np.mean(table_f))
    gap = max(_rms(bit, bit_f, scale), _rms(table, table_f, scale))
    assert gap < 2e-3, gap


def _figures(t, table, bit):
    s = summarize(t, table, bit)
    half = t >= t[-1] / 2
    return s, float(bit[half].max()), float(bit[half].min())


def test_a_heavy_bit_stick_slips_alike_at_1_and_0_1_ms():
    case = issue_string()
    (c, c_max, c_min), (f, f_max, f_min) = (
        _figures(*_plant_run(case, 300.0, lambda t: 9000.0, dt, 40.0)) for dt in (1e-3, 1e-4))
    report = (f"period {c.stick_period_s:.5f} vs {f.stick_period_s:.5f} s, stick "
              f"{c.stick_fraction:.5f} vs {f.stick_fraction:.5f}, bit {c_min:.4f}..{c_max:.4f}"
              f" vs {f_min:.4f}..{f_max:.4f} rad/s")
    assert c.regime == f.regime == "stick_slip" and c.stick_cycles == f.stick_cycles >= 5, report
    assert c.stick_period_s == pytest.approx(f.stick_period_s, rel=1e-3), report
    # each stick ends within one step: the stick fraction's error is O(dt / stick time)
    assert c.stick_fraction == pytest.approx(f.stick_fraction, rel=1e-2), report
    assert c_max == pytest.approx(f_max, rel=1e-3) and c_min == f_min == 0.0, report


@pytest.mark.parametrize("inertia", [0.0, 1.0])
def test_a_massless_and_a_light_bit_stick_slip_alike_at_1_and_0_1_ms(inertia):
    """A slowly varying table torque drives the bit through stick and slip, with a Stribeck
    decay whose slope (37 N m s/rad) is below the bit's own damping: the massless bit's end
    then damps every wave it reflects (see the docs for the steeper laws)."""
    case = issue_string(friction_decay_s_rad=0.01)
    assert laws_slope(case) < case.bha_damping_nm_s_rad

    def torque(t):
        return 10000.0 + 6000.0 * math.sin(2.0 * math.pi * t / 8.0)

    (c, c_max, _), (f, f_max, _) = (
        _figures(*_plant_run(case, inertia, torque, dt, 40.0)) for dt in (1e-3, 1e-4))
    report = (f"period {c.stick_period_s:.5f} vs {f.stick_period_s:.5f} s, stick "
              f"{c.stick_fraction:.5f} vs {f.stick_fraction:.5f}, peak {c_max:.4f} vs "
              f"{f_max:.4f} rad/s, cycles {c.stick_cycles} vs {f.stick_cycles}")
    assert c.regime == f.regime == "stick_slip" and c.stick_cycles == f.stick_cycles >= 5, report
    assert c.stick_period_s == pytest.approx(f.stick_period_s, rel=1e-3), report
    assert c.stick_fraction == pytest.approx(f.stick_fraction, rel=1e-2), report
    assert c_max == pytest.approx(f_max, rel=2e-3), report


def _sections_of_whole_steps(**changes):
    """The issue's string cut to whole steps of 2 ms (314 and 31 steps), nodes every 16: at
    dt = 1, 0.5, 0.25 ms and the dt/16 reference the sub-lines are the same in metres."""
    case = issue_string(**changes)
    step_m = case.wave_speed_m_s * 2e-3
    return case.with_changes(section_lengths_m=[314 * step_m, 31 * step_m],
                             friction_node_spacing_m=16 * step_m)


@pytest.mark.parametrize("inertia", [0.0, 1.0, 300.0])
def test_a_sliding_bit_is_second_order_in_dt(inertia):
    """From a steady rotation at 10 rad/s, a varying table torque; the bit slides all along
    against the Stribeck law: the error vs a dt/16 run drops ~4x per halving of dt."""
    case = _sections_of_whole_steps()
    speed = 10.0
    surface = case.bha_damping_nm_s_rad * speed + _stribeck_nm(case, speed)
    mean = surface + case.drive_damping_nm_s_rad * speed

    def torque(t):
        return mean + 2000.0 * math.sin(0.9 * t)

    def run(dt):
        return _plant_run(case, inertia, torque, dt, 10.0, out_dt_s=2e-3,
                          steady=(speed, surface))

    _, ref_table, ref_bit = run(6.25e-5)
    assert ref_bit.min() > 1.0                        # sliding throughout
    errors = []
    for dt in (1e-3, 5e-4, 2.5e-4):
        _, table, bit = run(dt)
        errors.append(max(np.abs(table - ref_table).max(), np.abs(bit - ref_bit).max()))
    ratios = [a / b for a, b in zip(errors, errors[1:])]
    # second order: ~4 per halving. (The 1 kg m^2 bit's dt D / J is 4 at 1 ms, where the
    # weights pass from their heavy to their massless form: measured 3.4, then 3.9.)
    assert all(r > 3.0 for r in ratios) and ratios[-1] > 3.5, (errors, ratios)
    assert errors[0] < 1e-5 * ref_bit.max(), errors


def chain_step_s(case, counts, out_dt_s=1e-3):
    """The chain's RK4 step: 3 % of the shortest segment's wave time, at most 0.25 ms, a
    whole fraction of the output interval."""
    shortest = min(s.length_m / m for s, m in zip(case.sections, counts))
    limit = min(2.5e-4, 0.03 * shortest / case.wave_speed_m_s)
    return out_dt_s / int(np.ceil(out_dt_s / limit))


@pytest.mark.parametrize("bit_inertia", [1.0, 1e-6])      # 1e-6: the keys' smallest bit
def test_the_light_bit_at_1_ms_converges_to_the_chain(bit_inertia):
    """The chain's segments halve from level to level; its gap to the 1 ms model must shrink
    as it tends to the continuous string (the model's own dt error is far below, above)."""
    case = issue_string(bit_inertia)
    torque = 14000.0
    model = simulate(case, model="multi_section", table_torque_nm=torque, duration_s=20.0,
                     dt_s=1e-3, output_dt_s=1e-3)
    scale = float(np.mean(model.table_speed_rad_s))
    gaps = []
    for level in (0, 2, 4):
        counts = segment_counts(case, 16, level)
        h = chain_step_s(case, counts)
        speeds, _ = chain_speeds(case, counts, torque, 20.0, h, int(round(1e-3 / h)))
        gaps.append(_rms(speeds[-model.bit_speed_rad_s.size:, 1], model.bit_speed_rad_s,
                         scale))
    assert gaps[-1] < gaps[0] and gaps[-1] < 3e-3, gaps


def test_a_step_beyond_the_bits_root_limit_is_refused_with_the_reason():
    """A 1 kg m^2 bit right under 5 in pipe (impedance 297 N m s/rad) with the paper's
    Stribeck law (slope 3360 N m s/rad): one root only below ~0.64 ms."""
    case = load_case("case2").with_changes(bha_inertia_kg_m2=1.0)
    limit = max_dt_s(case, "distributed")
    damp = case.pipe_impedance_nm_s_rad + case.bha_damping_nm_s_rad
    slope = laws_slope(case)
    # the limit is where the implicit weight's inverse meets the slope (its own definition)
    e, p0, p1 = ends.end_weights(case.bha_inertia_kg_m2, damp, limit)
    assert 1.0 / p1 == pytest.approx(slope, rel=1e-9)
    assert 5e-4 < limit < 1e-3
    with pytest.raises(DtError) as info:
        check_dt(case, "distributed", 1e-3)
    message = str(info.value)
    assert f"{slope:.4g} N m s/rad" in message and "at most" in message, message
    assert "good default" not in message and "\n" not in message, message
    assert check_dt(case, "distributed", 0.99 * limit) == 0.99 * limit


def test_above_the_root_limit_the_implicit_equation_has_several_roots():
    """What the limit guards: just above it, v + P1 T(v) = R falls somewhere, so some R has
    more than one root; just below, it rises everywhere (the test's own Stribeck law)."""
    case = load_case("case2").with_changes(bha_inertia_kg_m2=1.0)
    damp = case.pipe_impedance_nm_s_rad + case.bha_damping_nm_s_rad
    limit = max_dt_s(case, "distributed")
    v = np.linspace(0.0, 2.0, 20001)
    for dt, rising in ((0.999 * limit, True), (1.001 * limit, False)):
        _, _, p1 = ends.end_weights(case.bha_inertia_kg_m2, damp, dt)
        f = v + p1 * np.array([_stribeck_nm(case, s) for s in v])
        assert bool(np.all(np.diff(f) > 0.0)) == rising, dt


def test_a_massless_bit_too_weak_for_its_law_has_no_step():
    """J = 0 and a law that falls faster than the line impedance plus damping: the bit's
    speed is not unique at any step, and the message says what to change."""
    case = load_case("case2")
    damp = case.pipe_impedance_nm_s_rad + case.bha_damping_nm_s_rad
    assert ends.bit_max_dt_s(0.0, damp, laws_slope(case)) == 0.0
    message = ends.dt_advice(case, "distributed", 1e-3, case.wave_travel_time_s, "the pipe",
                             0.0, damp, "bha_inertia_kg_m2")
    assert "not unique" in message and "bha_inertia_kg_m2" in message, message
    assert ends.bit_max_dt_s(0.0, damp, 0.5 * damp) == math.inf


def test_the_massless_bit_of_the_d_l_model_is_the_one_pipe_multi_section_ones():
    """Both models share the ends: one pipe section (no damping, no wall) with a massless bit
    runs as the D-L pipe with a massless bit, to round-off (a law gentle enough for J = 0:
    slope 187 N m s/rad below xi + C_eb = 347)."""
    from drill_twin.physics.models import distributed as dl

    base = load_case("case2").with_changes(friction_decay_s_rad=0.05)
    pipe = base.with_changes(section_lengths_m=[base.pipe_length_m],
                             section_outer_diameters_m=[base.pipe_outer_diameter_m],
                             section_inner_diameters_m=[base.pipe_inner_diameter_m])
    assert laws_slope(base) < base.pipe_impedance_nm_s_rad + base.bha_damping_nm_s_rad
    runs = []
    for case, model, slot in ((base, "distributed", dl.J_EB), (pipe, "multi_section", ms.J_B)):
        plant = Plant(case, model, 1e-3)
        plant.params[slot] = 0.0
        rows = []
        for k in range(20000):
            plant.step(10000.0 + 6000.0 * math.sin(2.0 * math.pi * k * 1e-3 / 8.0))
            rows.append((plant.table_speed_rad_s, plant.bit_speed_rad_s))
        runs.append(np.array(rows))
    assert np.any(runs[0][:, 1] == 0.0) and runs[0][:, 1].max() > 1.0    # it sticks, slips
    assert np.abs(runs[0] - runs[1]).max() <= 1e-11 * np.abs(runs[0]).max()


def test_a_massless_bit_comes_from_the_case_key_too():
    """``bit_inertia_kg_m2: 0`` in a case is the massless bit the parameter vector gives, bit
    for bit, and it slides at 1 ms as at 0.1 ms."""
    case = issue_string()
    massless = case.with_changes(bit_inertia_kg_m2=0.0)
    assert check_dt(massless, "multi_section", 1e-3) == 1e-3
    plant = Plant(massless, "multi_section", 1e-3)
    assert plant.params[ms.J_B] == 0.0
    plant.step(14000.0, 2000)
    t, table, bit = _plant_run(case, 0.0, lambda t: 14000.0, 1e-3, 2.0)
    assert (plant.table_speed_rad_s, plant.bit_speed_rad_s) == (table[-1], bit[-1])


def test_the_step_limit_in_python_takes_the_compiled_weight_bit_for_bit():
    """:func:`~.wave_ends.bit_max_dt_s` runs in Python (a case check loads no compiled
    code) on the plain function behind the kernel ``psi``: both give the same numbers, on
    either side of the series' switch and far out."""
    from drill_twin.compiled import python_of

    x = np.concatenate([np.geomspace(1e-12, 1e4, 4000),
                        ends.SERIES_BELOW * (1.0 + np.linspace(-1e-6, 1e-6, 201))])
    plain = python_of(ends.psi)
    assert all(plain(float(v)) == ends.psi(float(v)) for v in x)
