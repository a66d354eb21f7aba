"""Energy balance of the multi_section model with its axial side on, drilling (docs/model.md,
Axial waves in the multi_section model): the table's and gravity's work less the hook's
equals the change of the energy stored in the waves and the bit plus what the string damping
and the rock dissipate. Every sub-line is a whole number of steps here (G = 78.125 GPa: a
torsional wave speed of 3125 m/s), so the energy a line holds is that of its waves in flight,
dt / (4 Z) times the sum of D^2 + U^2 over them."""

import math

import numpy as np
import pytest

from axial_runs import LOAD_S, LOAD_X, axial_slot
from drill_twin.case import load_case
from drill_twin.physics import Plant
from drill_twin.physics.models import multi_section_axial_lines as mal
from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models.multi_section_axial_model import axial_lines_of
from drill_twin.physics.models.multi_section_lines import sub_lines


def _energy_residual(dt, duration_s=10.0):
    case = load_case("case5_axial_torsional_2000m").with_changes(
        shear_modulus_pa=78.125e9, string_axial_damping_n_s_m2=20.0,
        string_damping_nm_s_rad_m=0.05, bit_mass_kg=500.0)
    speed = 2.0 * math.pi
    tl, ax = sub_lines(case, dt), axial_lines_of(case, dt)
    assert np.all(tl.delay_steps == np.round(tl.delay_steps))
    assert np.all(ax.delay_steps == np.round(ax.delay_steps))
    plant = Plant(case, "multi_section", dt, drive="table_speed")
    x, h, p = plant.state, plant.history, plant.params
    n, na = tl.n_lines, ax.n_lines
    q = mal.axial_block_at(p)
    col, xa = int(p[q + mal.AX_COL]), int(p[q + mal.AX_XA])
    t_i0, t_f = ms.block(ms.B_I0, n), ms.block(ms.B_F, n)
    a_i0, a_f = q + mal.N_AX_HEADER + mal.BA_I0 * na, q + mal.N_AX_HEADER + mal.BA_F * na
    rows = h.shape[0]
    j_b, m_b = case.bit_inertia_kg_m2, case.bit_mass_kg
    c_bit = p[ms.C_BIT]
    a, eps = case.bit_radius_m, case.rgd_intrinsic_specific_energy_pa
    mugamma = case.rgd_contact_friction_coefficient * case.rgd_bit_constant

    def stored():
        head = int(x[ms.HEAD])
        e = 0.5 * j_b * x[ms.W_B] ** 2 + 0.5 * m_b * x[xa + mal.S_V] ** 2
        for j in range(n):
            r = [(head - k) % rows for k in range(int(tl.delay_steps[j]))]
            e += dt / (4 * tl.impedance[j]) * np.sum(h[r, j] ** 2 + h[r, n + j] ** 2)
        for j in range(na):
            r = [(head - k) % rows for k in range(int(ax.delay_steps[j]))]
            e += dt / (4 * ax.impedance[j]) * np.sum(h[r, col + j] ** 2
                                                    + h[r, col + na + j] ** 2)
        return e

    def node_speeds():
        head = int(x[ms.HEAD])
        w, v = np.zeros(n), np.zeros(na)
        for j in range(1, n):
            d = ms._arrival(h, j - 1, head, int(p[t_i0 + j - 1]), p[t_f + j - 1], 0)
            u = ms._arrival(h, n + j, head, int(p[t_i0 + j]), p[t_f + j], 0)
            w[j] = (d - u) * p[ms.block(ms.B_INV, n) + j]
        for j in range(1, na):
            d = ms._arrival(h, col + j - 1, head, int(p[a_i0 + j - 1]), p[a_f + j - 1], 0)
            u = ms._arrival(h, col + na + j, head, int(p[a_i0 + j]), p[a_f + j], 0)
            v[j] = (d - u + ax.node_weight[j]) \
                * p[q + mal.N_AX_HEADER + mal.BA_INV * na + j]
        return w, v

    e0 = stored()
    work = dissipated = rock = 0.0
    steps = int(round(duration_s / dt))
    for k in range(steps):
        plant.set_hoist_speed(case.block_speed_m_s * (LOAD_X if k * dt < LOAD_S else 1.0))
        w, v = node_speeds()                    # the nodes' speeds at the step's end
        plant.step_table_speed(min(speed, speed * (k + 1) * dt / 5.0))
        w_rt, w_b = x[ms.W_RT], x[ms.W_B]
        v_top, vb = x[xa + mal.S_VTOP], x[xa + mal.S_V]
        surface = plant.torques_nm()[0]
        d, wf = max(x[xa + mal.S_D], 0.0), x[xa + mal.S_WF]
        t_rock = 0.5 * a * a * eps * d + 0.5 * a * mugamma * wf
        gravity = ax.top_weight * v_top + np.dot(ax.node_weight, v) + ax.bit_weight * vb
        work += dt * (surface * w_rt - x[xa + mal.S_HOOK] * v_top + gravity)
        dissipated += dt * (tl.top_damping * w_rt ** 2 + np.dot(tl.node_damping, w ** 2)
                            + c_bit * w_b ** 2 + ax.top_damping * v_top ** 2
                            + np.dot(ax.node_damping, v ** 2) + ax.bit_damping * vb ** 2)
        rock += dt * (x[xa + mal.S_WOB] * vb + t_rock * w_b)
    residual = work - (stored() - e0) - dissipated - rock
    return residual, rock, dissipated


def test_energy_balances_with_cutting_and_contact_dissipation():
    """10 s of drilling from rest (500 kg bit), at dt = 1 and 0.5 ms: the residual within
    1e-5 of the rock's dissipation (measured: 0.07 J of 217 kJ at both steps, the string
    damping 34 kJ: the waves carry energy exactly, the nodes dissipate exactly c v^2)."""
    for dt in (1e-3, 5e-4):
        residual, rock, dissipated = _energy_residual(dt)
        assert rock > 1e5 and dissipated > 1e4
        assert abs(residual) <= 1e-5 * rock, (dt, residual, rock, dissipated)
