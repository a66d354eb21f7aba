"""The multi_section model with its axial side on (docs/model.md, Axial waves in the
multi_section model): off = the torsional kernel bit for bit; steady drilling against its
closed form; the axial and torsional frequencies of a uniform string against the analytic
ones; convergence in dt with a massless and a heavy bit; the hoist speed from u[1]."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from axial_runs import axial_slot, run_model
from drill_twin.case import load_case
from drill_twin.physics import Plant, simulate
from drill_twin.physics import dispatch
from drill_twin.physics.laws import rgd
from drill_twin.physics.models import model_id
from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models.multi_section_axial import EXTRA

CASE5 = "case5_axial_torsional_2000m"
G = 9.80665
# a damped variant of case 5 (axial damping 20 N s/m per m, torsional 0.05 N m s/rad per m):
# its drilling settles into a smooth axial-torsional oscillation, the lossless case 5 into an
# irregular stick-slip whose cycle-to-cycle scatter no dt comparison could resolve
DAMPED = dict(string_axial_damping_n_s_m2=20.0, string_damping_nm_s_rad_m=0.05)


@pytest.mark.parametrize("name, changes, torque", [
    ("case2", {}, 9250.0),
    ("case4_deviated_4700m", {}, 16000.0),
    (CASE5, {"axial_dynamics": 0.0}, 10500.0)])
def test_axial_off_is_the_torsional_kernel_bit_for_bit(name, changes, torque):
    """The model's step with the axial side off against the torsional kernel's own step on
    copies of the same arrays: equal to the last bit, sticking and slipping."""
    case = load_case(name).with_changes(**changes)
    plant = Plant(case, "multi_section", 1e-3)
    x, h, p = plant.state.copy(), plant.history.copy(), plant.params.copy()
    u = np.array([torque])
    for _ in range(3000):
        plant.step(torque)
        ms.multi_section_step(x, h, p, u, 1e-3)
    assert np.array_equal(plant.state, x) and np.array_equal(plant.history, h)
    assert plant.bit_speed_rad_s != 0.0 or plant.bit_stuck


def _closed_form(case, speed, v0):
    a, eps = case.bit_radius_m, case.rgd_intrinsic_specific_energy_pa
    d = 2.0 * math.pi * v0 / speed
    wf = a * case.rgd_contact_strength_pa * case.rgd_wear_flat_length_m
    wob = a * case.rgd_force_ratio * eps * d + wf
    tob = 0.5 * a * a * eps * d + 0.5 * a * case.rgd_contact_friction_coefficient \
        * case.rgd_bit_constant * wf
    return d, wob, tob


@pytest.mark.parametrize("rpm, hook", [(60.0, 0.0), (120.0, 2.0e7)])
def test_steady_drilling_is_the_closed_form_and_the_step_keeps_it(rpm, hook):
    """In mud, with axial and torsional string damping and a 500 kg bit: d = 2 pi V / Omega,
    WOB and TOB from the law, the hook load the buoyed weight of string and bit less the
    string's axial damping force and the WOB, the surface torque TOB plus the damping; kept
    over 2 s (not longer: steady drilling is linearly unstable here)."""
    case = load_case(CASE5).with_changes(mud_density_kg_m3=1200.0, bit_mass_kg=500.0,
                                         hook_stiffness_n_m=hook, **DAMPED)
    speed, v0 = rpm * math.pi / 30.0, case.block_speed_m_s
    d, wob, tob = _closed_form(case, speed, v0)
    s = case.sections[0]
    area = math.pi / 4 * (s.outer_diameter_m ** 2 - s.inner_diameter_m ** 2)
    buoyancy = 1.0 - 1200.0 / case.density_kg_m3
    weight = buoyancy * G * (case.density_kg_m3 * area * 2000.0 + 500.0)
    hook_load = weight - case.string_axial_damping_n_s_m2 * 2000.0 * v0 - wob
    surface = tob + (case.bha_damping_nm_s_rad + case.string_damping_nm_s_rad_m * 2000.0) * speed
    plant = Plant(case, "multi_section", 1e-3, drive="table_speed")
    plant.start_steady(speed, surface)
    plant.step_table_speed(speed, 2000)
    out = plant.extra_outputs()
    assert plant.bit_speed_rad_s == pytest.approx(speed, rel=1e-9)
    assert out["bit_axial_velocity_m_s"] == pytest.approx(v0, rel=1e-9)
    assert out["depth_of_cut_m"] == pytest.approx(d, rel=1e-9)
    assert out["weight_on_bit_n"] == pytest.approx(wob, rel=1e-9)
    assert out["hook_load_n"] == pytest.approx(hook_load, rel=1e-9)
    assert plant.torques_nm()[0] == pytest.approx(surface, rel=1e-9)
    assert plant.torques_nm()[1] == pytest.approx(tob, rel=1e-9)


def test_a_stiff_hook_tends_to_the_rigid_hook():
    """Drilling from rest for 12 s with hooks of 1e8, 1e9 and 1e10 N/m (300 to 30 000 times
    the string's E A / L): the RMS gap of the bit speed and the WOB to the rigid hook's run
    falls with every tenfold stiffness, to within 1e-3 of their scale at 1e10 N/m (an
    implicit hook that were not L-stable would ring at the step rate instead)."""
    case = load_case(CASE5).with_changes(**DAMPED)
    _, w0, wob0, _ = run_model(case, 1e-3, 12.0)
    gaps = []
    for k_h in (1e8, 1e9, 1e10):
        _, w1, wob1, _ = run_model(case.with_changes(hook_stiffness_n_m=k_h), 1e-3, 12.0)
        gaps.append((math.sqrt(np.mean((w1 - w0) ** 2)) / (2 * math.pi),
                     math.sqrt(np.mean((wob1 - wob0) ** 2)) / wob0.max()))
    gaps = np.array(gaps)
    assert np.all(np.diff(gaps, axis=0) < 0.0), gaps
    assert np.all(gaps[-1] <= 1e-3), gaps


def _peaks(signal, dt_s, count):
    """The ``count`` strongest spectral peaks [Hz] (Hann window, parabolic interpolation)."""
    x = (signal - signal.mean()) * np.hanning(len(signal))
    mag = np.abs(np.fft.rfft(x))
    idx = [i for i in range(2, len(mag) - 1) if mag[i] > mag[i - 1] and mag[i] >= mag[i + 1]]
    idx = sorted(sorted(idx, key=lambda i: -mag[i])[:count])
    out = []
    for i in idx:
        a, b, c = np.log(mag[i - 1:i + 2])
        out.append((i + 0.5 * (a - c) / (a - 2 * b + c)) / (len(signal) * dt_s))
    return np.array(out)


def _fixed_tip_roots(ratio, count):
    """kL of a rod fixed at the top with a tip lump of ``ratio`` times the rod's mass (or
    inertia): cot(kL) = ratio kL (ratio 0: (2m - 1) pi / 2)."""
    if ratio == 0.0:
        return np.array([(2 * m - 1) * math.pi / 2 for m in range(1, count + 1)])
    f = lambda z: math.cos(z) - ratio * z * math.sin(z)          # noqa: E731
    return np.array([brentq(f, m * math.pi + 1e-9, m * math.pi + math.pi / 2)
                     for m in range(count)])


@pytest.mark.parametrize("bit_mass_kg", [0.0, 6000.0])
def test_axial_and_torsional_frequencies_of_a_uniform_string(bit_mass_kg):
    """The bit off the rock, hanging from a rigid hook held still, the table held still: the
    first three axial frequencies against cot(kL) = (M / (rho A L)) kL, k = omega / c_a, and
    the first three torsional ones against cot(kL) = (J_b / (rho Jp L)) kL, k = omega / c_t
    (rod fixed at the top with a tip lump; no damping), both within 2e-4."""
    case = load_case(CASE5).with_changes(bit_mass_kg=bit_mass_kg, bha_damping_nm_s_rad=0.0)
    dt, steps = 1e-3, 200000
    plant = Plant(case, "multi_section", dt, drive="table_speed")
    for name in ("S_U", "S_U_PREV"):
        plant.state[axial_slot(plant, name)] = -1.0          # a metre above the rock
    v, w = np.empty(steps), np.empty(steps)
    for k in range(steps):
        plant.set_hoist_speed(0.05 if k < 20 else 0.0)        # a short kick of the block
        plant.step_table_speed(0.5 if k < 20 else 0.0)         # ... and of the table
        v[k] = plant.extra_outputs()["bit_axial_velocity_m_s"]
        w[k] = plant.bit_speed_rad_s
    assert plant.extra_outputs()["weight_on_bit_n"] == 0.0
    s = case.sections[0]
    area = math.pi / 4 * (s.outer_diameter_m ** 2 - s.inner_diameter_m ** 2)
    length, rho = 2000.0, case.density_kg_m3
    c_a = math.sqrt(case.youngs_modulus_pa / rho)
    axial = _fixed_tip_roots(bit_mass_kg / (rho * area * length), 3) * c_a / (2 * math.pi
                                                                               * length)
    torsional = _fixed_tip_roots(case.bit_inertia_kg_m2 / (rho * s.polar_moment_m4 * length),
                                 3) * case.wave_speed_m_s / (2 * math.pi * length)
    assert np.allclose(_peaks(v, dt, 3), axial, rtol=2e-4), (_peaks(v, dt, 3), axial)
    assert np.allclose(_peaks(w, dt, 3), torsional, rtol=2e-4), (_peaks(w, dt, 3), torsional)


@pytest.mark.parametrize("bit_mass_kg", [0.0, 2000.0])
def test_drilling_converges_in_dt_for_a_massless_and_a_heavy_bit(bit_mass_kg):
    """15 s of drilling from rest (the damped case 5: loading, tagging bottom, the
    axial-torsional oscillation): at dt = 1 and 0.5 ms the bit speed and the WOB stay within
    0.5 % of their scale of the dt = 0.1 ms run (RMS over the run), the error falling with
    dt, and the ranges over the last 8 s (bit speed, WOB: their 1st and 99th percentiles, as
    a single sample of a WOB spike is no range) within 0.5 %. A massless bit at
    1 ms needs the bit's implicit end (an explicit one would need dt << M / Z = 0)."""
    case = load_case(CASE5).with_changes(bit_mass_kg=bit_mass_kg, **DAMPED)
    t, w_ref, wob_ref, _ = run_model(case, 1e-4, 15.0)
    keep = t >= 7.0
    errors = []
    for dt in (1e-3, 5e-4):
        _, w, wob, _ = run_model(case, dt, 15.0)
        e_w = math.sqrt(np.mean((w - w_ref) ** 2)) / (2 * math.pi)
        e_wob = math.sqrt(np.mean((wob - wob_ref) ** 2)) / wob_ref[keep].mean()
        assert e_w <= 5e-3 and e_wob <= 5e-3, (dt, e_w, e_wob)
        for a, b in ((w, w_ref), (wob, wob_ref)):
            assert np.percentile(a[keep], [1, 99]) == pytest.approx(
                np.percentile(b[keep], [1, 99]), rel=5e-3)
        errors.append((e_w, e_wob))
    assert errors[1][0] < errors[0][0] and errors[1][1] < errors[0][1]
    assert wob_ref[keep].min() > 0.0            # drilling, on the rock


def test_the_hoist_speed_is_read_from_a_second_input():
    """A caller that gives two inputs sets the block speed with u[1]: bit for bit the run of
    a case whose block_speed_m_s is that speed."""
    case = load_case(CASE5).with_changes(block_speed_m_s=0.0)
    fast = case.with_changes(block_speed_m_s=0.02)
    a = Plant(fast, "multi_section", 1e-3, drive="table_speed")
    b = Plant(case, "multi_section", 1e-3, drive="table_speed")
    u = np.array([2.0 * math.pi, 0.02])
    for _ in range(4000):
        a.step_table_speed(2.0 * math.pi)
        dispatch.plant_steps(model_id("multi_section"), b.state, b.history, b.params, u,
                             1e-3, 1)
    assert np.array_equal(a.state, b.state) and np.array_equal(a.history, b.history)
    assert a.extra_outputs()["weight_on_bit_n"] > 0.0


def test_simulate_keeps_the_axial_outputs():
    """simulate() with the axial side on has the four extra columns, equal to the Plant's at
    the same steps; with it off, none."""
    case = load_case(CASE5)
    res = simulate(case, model="multi_section", table_torque_nm=10520.0, duration_s=4.0,
                   output_dt_s=0.01)
    assert tuple(res.extras) == EXTRA
    plant = Plant(case, "multi_section", 1e-3)
    for k in range(len(res)):
        got = plant.extra_outputs()
        for name in EXTRA:
            assert res.extras[name][k] == got[name], (k, name)
        if k < len(res) - 1:
            plant.step(10520.0, 10)
    off = simulate(case.with_changes(axial_dynamics=0.0), model="multi_section",
                   table_torque_nm=10520.0, duration_s=1.0)
    assert off.extras is None


def test_axial_dynamics_with_wall_friction_or_another_law_is_a_clear_error():
    with pytest.raises(ValueError, match="axial_dynamics 1.0 needs bit_rock_law: rgd"):
        Plant(load_case(CASE5).with_changes(bit_rock_law="stribeck"), "multi_section", 1e-3)
    assert rgd.NAME == "rgd"


def test_drilling_does_not_depend_on_the_surface_s_node_spacing(monkeypatch):
    """15 s of drilling at dt = 1 ms with 512 nodes of bottom-hole surface per blade passage
    (the model's) against 2048: the bit speed and the WOB within 1e-3 of their scale (RMS)."""
    from drill_twin.physics.models import multi_section_axial_lines as mal

    case = load_case(CASE5).with_changes(**DAMPED)
    assert mal.SURFACE_NODES == 512
    _, w0, wob0, _ = run_model(case, 1e-3, 15.0)
    monkeypatch.setattr(mal, "SURFACE_NODES", 2048)
    plant = Plant(case, "multi_section", 1e-3)
    assert plant.params[axial_slot(plant, "AX_NODES")] == 2048.0
    _, w1, wob1, _ = run_model(case, 1e-3, 15.0)
    assert math.sqrt(np.mean((w1 - w0) ** 2)) <= 1e-3 * 2 * math.pi
    assert math.sqrt(np.mean((wob1 - wob0) ** 2)) <= 1e-3 * wob0.mean()


def test_a_torsional_wave_start_with_the_axial_side_on_is_refused():
    """The observer's start from the torsional waves has no axial state: a clear error, not
    a state of the wrong shape for the compiled step."""
    from drill_twin.physics.models import model_named

    zero = lambda j, ages: np.zeros_like(ages)          # noqa: E731
    with pytest.raises(ValueError, match="does not cover the axial side"):
        model_named("multi_section").from_waves(load_case(CASE5), 1e-3, 1.0, 1.0, zero, zero)


def test_a_live_change_keeps_the_axial_state_or_is_refused():
    """A new block speed mid-run keeps every wave (the bit then drills at the new speed); a
    change of the axial switch or of the string is a clear error."""
    case = load_case(CASE5)
    plant = Plant(case, "multi_section", 1e-3, drive="table_speed")
    plant.step_table_speed(2.0 * math.pi, 500)
    before = plant.history.copy()
    plant.set_case(case.with_changes(block_speed_m_s=0.02))
    assert np.array_equal(plant.history, before)
    assert plant.params[axial_slot(plant, "AX_V0")] == 0.02 == plant.hoist_speed_m_s
    for change in ({"axial_dynamics": 0.0}, {"section_lengths_m": [2100.0]}):
        with pytest.raises(ValueError, match="axial_dynamics is fixed|only by drilling ahead"):
            plant.set_case(case.with_changes(**change))
