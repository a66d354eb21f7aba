"""The wall friction of a deviated string with the multi_section model's axial side on
(docs/model.md, Axial waves in the multi_section model): one Coulomb force along the combined
axial and tangential slip, the torsional node's stick rule in one dimension, steady drilling
of case 4 on the rgd bit against its closed form, the shipped case drilling."""

import math

import numpy as np
import pytest

from axial_runs import run_model
from drill_twin.case import load_case
from drill_twin.physics import Plant
from drill_twin.physics.laws import rgd
from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models.multi_section_axial_model import axial_lines_of
from drill_twin.physics.models.multi_section_axial_wall import node_solve

CASE = "case4_deviated_rgd_4700m"


def test_the_wall_node_without_axial_force_is_the_torsional_node():
    """Random wave differences (stick, breakaway, slide, reversal, re-stick): with no axial
    force the coupled node gives the torsional node's speed and mode at every step."""
    rng = np.random.default_rng(7)
    inv_t, inv_a, normal, r, mu_s, mu_c = 1.0 / 900.0, 1.0 / 9e4, 5000.0, 0.0635, 0.25, 0.2
    t_s, t_c = mu_s * normal * r, mu_c * normal * r
    k = np.arange(4000)
    s_t = 1.5 * t_s * np.sin(2 * np.pi * k / 500) + rng.normal(0.0, 0.2 * t_s, k.size)
    mode, x = 0.0, np.array([1.0, 0.0, 0.0])
    kinds = set()
    for s in s_t:
        w_ref, mode = ms._node_speed(s, inv_t, t_s, t_c, mode)
        v, w = node_solve(0.0, s, inv_a, inv_t, normal, r, mu_s, mu_c, x, 0)
        assert v == 0.0
        assert w == pytest.approx(w_ref, rel=1e-12, abs=1e-15)
        assert (x[0] == 1.0) == (mode == 0.0)
        kinds.add(mode)
    assert kinds == {-1.0, 0.0, 1.0}


def test_a_sliding_wall_node_takes_one_coulomb_force_along_its_combined_slip():
    """Sliding both ways at once: the force is mu_c N in magnitude, opposite to (v, r w),
    and the node's two balances hold (residuals at round-off)."""
    inv_t, inv_a, normal, r, mu_s, mu_c = 1.0 / 900.0, 1.0 / 9e4, 5000.0, 0.0635, 0.25, 0.2
    for fa, st in ((3000.0, 40.0), (-1500.0, 200.0), (900.0, -90.0), (5000.0, 1e-3)):
        x = np.array([1.0, 0.0, 0.0])
        v, w = node_solve(fa, st, inv_a, inv_t, normal, r, mu_s, mu_c, x, 0)
        y = r * w
        fx, fy = fa - v / inv_a, st / r - y / (inv_t * r * r)     # the wall's force
        assert math.hypot(fx, fy) == pytest.approx(mu_c * normal, rel=1e-10)
        slip = math.hypot(v, y)
        assert fx * slip == pytest.approx(mu_c * normal * v, rel=1e-9, abs=1e-9)
        assert fy * slip == pytest.approx(mu_c * normal * y, rel=1e-9, abs=1e-9)
    x = np.array([1.0, 0.0, 0.0])                                  # held: |f| <= mu_s N
    assert node_solve(1000.0, 0.05, inv_a, inv_t, normal, r, mu_s, mu_c, x, 0) == (0.0, 0.0)


@pytest.mark.parametrize("damping", [0.0, 20.0])
def test_deviated_steady_drilling_is_the_closed_form_and_the_step_keeps_it(damping):
    """Case 4 on the rgd bit at 60 rpm and 30 m/h: every wall node slides along
    (V_0, r Omega); the hook load is the buoyed weight along the hole less the string's axial
    damping, the wall's axial drag sum(mu_c N V_0 / |slip|) and the WOB; the surface torque
    the TOB plus damping plus sum(mu_c N r (r Omega) / |slip|); kept to 1e-9 over 2 s."""
    case = load_case(CASE).with_changes(string_axial_damping_n_s_m2=damping)
    speed, v0 = 2.0 * math.pi, case.block_speed_m_s
    d = 2.0 * math.pi * v0 / speed
    wf = rgd.contact_limit_n(case)
    wob, tob = rgd.weight_on_bit_n(case, d, wf), rgd.torque_on_bit_nm(case, d, wf)
    ax = axial_lines_of(case, 1e-3)
    # the buoyed weight along the hole, integrated independently (fine midpoint rule)
    weight = 0.0
    for s in case.sections:
        x = s.top_depth_m + (np.arange(20000) + 0.5) / 20000 * s.length_m
        weight += s.buoyed_weight_n_m * np.cos(case.well_path.inclination_rad(x)).mean() \
            * s.length_m
    assert ax.total_weight_n() == pytest.approx(weight, rel=1e-6)
    slip = np.hypot(v0, ax.node_radius * speed)
    mu = case.wall_coulomb_friction_coefficient
    wall_torque = np.sum(mu * ax.node_normal * ax.node_radius ** 2 * speed / slip)
    drag = np.sum(mu * ax.node_normal * v0 / slip)
    length = sum(s.length_m for s in case.sections)
    surface = tob + (case.bha_damping_nm_s_rad + case.string_damping_nm_s_rad_m * length) \
        * speed + wall_torque
    hook = ax.total_weight_n() - damping * length * v0 - drag - wob
    plant = Plant(case, "multi_section", 1e-3, drive="table_speed")
    plant.start_steady(speed, surface)
    plant.step_table_speed(speed, 2000)
    out = plant.extra_outputs()
    assert plant.bit_speed_rad_s == pytest.approx(speed, rel=1e-9)
    assert out["bit_axial_velocity_m_s"] == pytest.approx(v0, rel=1e-9)
    assert out["weight_on_bit_n"] == pytest.approx(wob, rel=1e-9)
    assert out["hook_load_n"] == pytest.approx(hook, rel=1e-9)
    assert plant.torques_nm()[0] == pytest.approx(surface, rel=1e-9)
    # turning, the string drags axially with ~V_0 / (r Omega) of its sliding drag (2 %)
    assert 0.0 < drag < 0.05 * np.sum(mu * ax.node_normal)


def test_the_shipped_deviated_rgd_case_drills():
    """From rest, 60 s at dt = 1 ms (the block at ten times its speed for the first 3 s): the
    static wall friction holds the first push back (nothing reaches the bit for seconds),
    then the block loads the bit through the wall's drag, the bit turns, and once the WOB
    exceeds the wear flats' a sigma l plus the cut it drills; WOB never negative."""
    case = load_case(CASE)
    t, w, wob, v = run_model(case, 1e-3, 60.0)
    assert np.all(wob >= 0.0) and np.all(wob[t < 5.0] == 0.0)
    assert w[-1000:].mean() > 1.0
    assert v[t < 40.0].max() == 0.0 and v[t > 50.0].max() > 0.0
    assert wob[-1] > rgd.contact_limit_n(case)


def _spin_up(case, dt_s, duration_s=10.0):
    """From steady drilling at 60 rpm the table speed raised 30 % over 0.5 s and held: the
    wall nodes' combined slip turns as the string accelerates. (bit speed, WOB, hook load)
    every 1 ms."""
    speed, v0 = 2.0 * math.pi, case.block_speed_m_s
    d = 2.0 * math.pi * v0 / speed
    wf = rgd.contact_limit_n(case)
    tob = rgd.torque_on_bit_nm(case, d, wf)
    ax = axial_lines_of(case, dt_s)
    slip = np.hypot(v0, ax.node_radius * speed)
    wall = np.sum(case.wall_coulomb_friction_coefficient * ax.node_normal
                  * ax.node_radius ** 2 * speed / slip)
    plant = Plant(case, "multi_section", dt_s, drive="table_speed")
    plant.start_steady(speed, tob + (case.bha_damping_nm_s_rad + case.string_damping_nm_s_rad_m
                                     * 4700.0) * speed + wall)
    sub, out = int(round(1e-3 / dt_s)), []
    for k in range(int(round(duration_s / 1e-3))):
        plant.step_table_speed(speed * (1.0 + 0.3 * min(1.0, k * 1e-3 / 0.5)), sub)
        e = plant.extra_outputs()
        out.append((plant.bit_speed_rad_s, e["weight_on_bit_n"], e["hook_load_n"]))
    return np.array(out).T


def test_the_deviated_coupling_converges_in_dt():
    """The spin-up at dt = 1 and 0.5 ms against 0.1 ms: bit speed, WOB and hook load within
    1e-3 of their mean (RMS; measured 5.5e-5, 3.0e-6, 3.4e-7 at 1 ms), the bit speed's and
    the WOB's gaps falling with dt."""
    case = load_case(CASE)
    ref = _spin_up(case, 1e-4)
    gaps = []
    for dt in (1e-3, 5e-4):
        got = _spin_up(case, dt)
        gaps.append([math.sqrt(np.mean((a - b) ** 2)) / np.mean(np.abs(b))
                     for a, b in zip(got, ref)])
    gaps = np.array(gaps)
    assert np.all(gaps <= 1e-3), gaps
    assert np.all(gaps[1, :2] < gaps[0, :2]), gaps
    assert ref[0].max() > 1.5 * ref[0].min()          # the string really accelerated
