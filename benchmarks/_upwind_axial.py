"""The peers' method for bench_axial_waves: first-order upwind on the Riemann invariants of
the axial and the torsional waves of a uniform string on an rgd bit.

N cells of length dx; each holds the axial invariants ``D = F + Z_a v``, ``U = F - Z_a v``
and the torsional ``D = T + Z_t w``, ``U = T - Z_t w``. One step (dt, Courant numbers
``nu = c dt / dx`` at most 1; the axial one sets dt) transports each by first-order upwinding
and then applies each cell's sources by operator splitting: the buoyed weight and the string
damping change only the cell's speed (the damping implicitly). The top: the table speed and
the block speed prescribed (ghost invariants by reflection). The bit: a massless axial end
solved against the line's impedance with the rock's set-valued contact, its depth of cut
``N (U - U(t'))`` from the run's own (theta, U) history (t' one blade passage back), and a
torsional inertia by explicit Euler with a Karnopp stick (the rgd torque set-valued at rest).
This is the scheme of the published axial-torsional codes (Aarsnes & van de Wouw's).
"""

from __future__ import annotations

import math

import numpy as np

from drill_twin.compiled import njit


def upwind_parameters(case, n_cells):
    s = case.sections[0]
    length = sum(x.length_m for x in case.sections)
    area = math.pi / 4 * (s.outer_diameter_m ** 2 - s.inner_diameter_m ** 2)
    rho = case.density_kg_m3
    c_a, c_t = math.sqrt(case.youngs_modulus_pa / rho), case.wave_speed_m_s
    a = case.bit_radius_m
    return np.array([
        n_cells, length / n_cells, c_a, c_t, area * math.sqrt(case.youngs_modulus_pa * rho),
        s.impedance_nm_s_rad, rho * area, rho * s.polar_moment_m4,
        (rho - case.mud_density_kg_m3) * 9.80665 * area,
        case.string_axial_damping_n_s_m2, case.string_damping_nm_s_rad_m,
        case.bit_inertia_kg_m2, case.bha_damping_nm_s_rad, case.block_speed_m_s,
        a * case.rgd_force_ratio * case.rgd_intrinsic_specific_energy_pa,
        a * case.rgd_contact_strength_pa * case.rgd_wear_flat_length_m,
        0.5 * a * a * case.rgd_intrinsic_specific_energy_pa,
        0.5 * a * case.rgd_contact_friction_coefficient * case.rgd_bit_constant,
        case.bit_blade_count])


def largest_step_s(case, n_cells):
    length = sum(x.length_m for x in case.sections)
    return min(1e-3, length / n_cells / math.sqrt(case.youngs_modulus_pa / case.density_kg_m3))


@njit
def _transport(d, u, d_in, u_in, nu, tmp_d, tmp_u):
    n = d.size
    for i in range(n):
        left = d_in if i == 0 else d[i - 1]
        right = u_in if i == n - 1 else u[i + 1]
        tmp_d[i] = d[i] - nu * (d[i] - left)
        tmp_u[i] = u[i] - nu * (u[i] - right)
    for i in range(n):
        d[i], u[i] = tmp_d[i], tmp_u[i]


@njit
def upwind_run(g, w0, ramp_s, load_s, load_x, duration_s, dt, every):
    """(bit speed, WOB) every ``every`` steps, from rest hanging, the bit touching bottom."""
    n, dx, c_a, c_t, z_a, z_t = int(g[0]), g[1], g[2], g[3], g[4], g[5]
    m_a, m_t, q, c_ax, c_tor, j_b, c_eb, v0 = g[6], g[7], g[8], g[9], g[10], g[11], g[12], \
        g[13]
    cut, sl, tcut, tf, nb = g[14], g[15], g[16], g[17], g[18]
    steps = int(round(duration_s / dt))
    da, ua, dt_, ut = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    tmp1, tmp2 = np.zeros(n), np.zeros(n)
    for i in range(n):                  # hanging: the tension of the weight below the cell
        f = -q * dx * (n - i - 0.5)
        da[i] = ua[i] = f
    th_h, u_h = np.zeros(steps + 1), np.zeros(steps + 1)
    count = 0
    w_b, theta, depth, wob = 0.0, 0.0, 0.0, 0.0
    stuck = True
    nu_a, nu_t = c_a * dt / dx, c_t * dt / dx
    out_w, out_wob = np.zeros(steps // every), np.zeros(steps // every)
    for k in range(steps):
        t = (k + 1) * dt
        w_top = w0 * min(1.0, t / ramp_s)
        vb = v0 * (load_x if t <= load_s else 1.0)
        # ends: the ghost invariants the boundaries send in
        a_in = ua[0] + 2.0 * z_a * vb
        t_in = ut[0] + 2.0 * z_t * w_top
        b = da[n - 1]
        # massless bit: z_a v = b + q dx/2 - W, W = cut max(d, 0) + W_f, d = nb (U + dt v - S)
        target = theta - 2.0 * math.pi / nb
        s = 0.0
        if count > 0 and target > th_h[0]:
            i = np.searchsorted(th_h[:count], target)
            if i >= count:
                s = u_h[count - 1]
            else:
                f = (target - th_h[i - 1]) / (th_h[i] - th_h[i - 1])
                s = u_h[i - 1] + f * (u_h[i] - u_h[i - 1])
        beta = b + 0.5 * q * dx
        d0, dk = nb * (depth - s), nb * dt
        low = cut * max(d0, 0.0)
        if d0 >= 0.0 and low <= beta <= low + sl:
            v, wf = 0.0, beta - low
        elif beta > low + sl:
            v = (beta - sl - cut * max(d0, 0.0)) / (z_a + cut * dk)
            wf = sl
        else:
            v = (beta - cut * d0) / (z_a + cut * dk)
            wf = 0.0
        depth += dt * v
        d = nb * (depth - s)
        wob = cut * max(d, 0.0) + wf
        # torsional bit, explicit Euler with a Karnopp stick
        applied = dt_[n - 1] - (z_t + c_eb) * w_b
        tc, tfr = tcut * max(d, 0.0), tf * wf
        if stuck:
            if applied > tc + tfr or applied < -tfr:
                stuck = False
                direction = 1.0 if applied > 0.0 else -1.0
                lim = tc + tfr if direction > 0.0 else tfr
                w_b = dt * (applied - direction * lim) / j_b
        else:
            direction = 1.0 if w_b > 0.0 else -1.0
            lim = tc + tfr if direction > 0.0 else tfr
            w_new = w_b + dt * (applied - direction * lim) / j_b
            if w_new * direction <= 0.0:
                w_new, stuck = 0.0, True
            w_b = w_new
        theta += dt * w_b
        th_h[count], u_h[count] = theta, depth
        count += 1
        a_out = b - 2.0 * z_a * v
        t_out = dt_[n - 1] - 2.0 * z_t * w_b
        # transport, then the sources of each cell (weight; damping implicitly)
        _transport(da, ua, a_in, a_out, nu_a, tmp1, tmp2)
        _transport(dt_, ut, t_in, t_out, nu_t, tmp1, tmp2)
        for i in range(n):
            va = (da[i] - ua[i]) / (2.0 * z_a)
            vn = (va + dt * q / m_a) / (1.0 + dt * c_ax / m_a)
            da[i] += z_a * (vn - va)
            ua[i] -= z_a * (vn - va)
            wt = (dt_[i] - ut[i]) / (2.0 * z_t)
            wn = wt / (1.0 + dt * c_tor / m_t)
            dt_[i] += z_t * (wn - wt)
            ut[i] -= z_t * (wn - wt)
        if (k + 1) % every == 0:
            out_w[(k + 1) // every - 1], out_wob[(k + 1) // every - 1] = w_b, wob
    return out_w, out_wob
