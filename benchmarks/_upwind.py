"""The peers' method, for bench_multi_section: first-order upwind on the Riemann invariants.

The string is cut into cells (in proportion to the section lengths, at least one per
section); each cell holds the invariants ``D = T + Z w`` (moving down at c) and
``U = T - Z w`` (moving up). A step transports each by first-order upwinding,
``D_i <- D_i - nu (D_i - D_{i-1})`` with the Courant number ``nu = c dt / dx`` (at most 1),
then applies the cell's sources by operator splitting: the string damping and the wall
friction change only the cell's speed, ``rho Jp dw/dt = -c w - f``, implicitly for the
damping and with a Karnopp stick (a cell whose friction impulse over the step can stop it is
stuck). At a section junction the cells exchange the scattered invariants (continuity of T
and w); the drive and the bit are Heun and explicit-Euler-with-stick ends as in the D-L model.
This is the kind of scheme open-source drill-string simulators use with ~1000 cells.
"""

from __future__ import annotations

import math

import numpy as np

from drill_twin.compiled import njit


def upwind_cells(case, n_cells: int):
    """Per-cell arrays (impedance, mass per metre, dx, damping and wall force per metre)."""
    total = case.string_length_m
    z, m, dx, fs, fc, top = [], [], [], [], [], []
    for s in case.sections:
        n = max(1, int(round(n_cells * s.length_m / total)))
        h = s.length_m / n
        for i in range(n):
            mid = s.top_depth_m + (i + 0.5) * h
            q = s.buoyed_weight_n_m * s.outer_radius_m * math.sin(
                math.radians(float(case.well_path.inclination_deg(mid))))
            z.append(s.impedance_nm_s_rad)
            m.append(case.density_kg_m3 * s.polar_moment_m4)
            dx.append(h)
            fs.append(case.wall_static_friction_coefficient * q)
            fc.append(case.wall_coulomb_friction_coefficient * q)
            top.append(s.top_depth_m + i * h)
    return tuple(np.array(a) for a in (z, m, dx, fs, fc))


@njit
def upwind_run(z, m, dx, fs, fc, c, damping, ends, torque, dt, n_steps, every):
    """(table speed, bit speed) every ``every`` steps from rest, all stuck.

    ``ends``: J_ms, C_ms, J_bit, C_eb, T_sb, T_cb, gamma (bit-rock friction, Eq 8).
    """
    n = z.size
    d, u = np.zeros(n), np.zeros(n)
    d_new, u_new = np.zeros(n), np.zeros(n)
    nu = c * dt / dx
    w_rt, w_b, bit_stuck = 0.0, 0.0, True
    out = np.empty((n_steps // every + 1, 2))
    j_ms, c_ms, j_b, c_eb, t_sb, t_cb, gamma = ends[0], ends[1], ends[2], ends[3], ends[4], \
        ends[5], ends[6]
    for k in range(n_steps):
        if k % every == 0:
            out[k // every, 0], out[k // every, 1] = w_rt, w_b
        # ends: the drive reads the up-wave leaving the first cell, the bit the down-wave
        a = u[0]
        r1 = (torque - (c_ms + z[0]) * w_rt - a) / j_ms
        r2 = (torque - (c_ms + z[0]) * (w_rt + dt * r1) - a) / j_ms
        w_rt += 0.5 * dt * (r1 + r2)
        b = d[n - 1]
        applied = b - (z[n - 1] + c_eb) * w_b
        if bit_stuck:
            if abs(applied) > t_sb:
                bit_stuck = False
                direction = 1.0 if applied > 0.0 else -1.0
                w_b = dt * (applied - direction * t_sb) / j_b
        else:
            direction = 1.0 if w_b > 0.0 else -1.0
            friction = t_cb + (t_sb - t_cb) * math.exp(-gamma * abs(w_b))
            w_new = w_b + dt * (applied - direction * friction) / j_b
            if w_new * direction <= 0.0 and abs(b) <= t_sb:
                w_new, bit_stuck = 0.0, True
            w_b = w_new
        # transport (upwind); the ghost values are the waves the ends and junctions emit
        for i in range(n):
            if i == 0:
                left = a + 2.0 * z[0] * w_rt
            elif z[i - 1] != z[i]:        # junction: continuity of T and w
                wj = (d[i - 1] - u[i]) / (z[i - 1] + z[i])
                left = d[i - 1] - z[i - 1] * wj + z[i] * wj
            else:
                left = d[i - 1]
            if i == n - 1:
                right = b - 2.0 * z[n - 1] * w_b
            elif z[i + 1] != z[i]:
                wj = (d[i] - u[i + 1]) / (z[i] + z[i + 1])
                right = d[i] - z[i] * wj - z[i] * wj
            else:
                right = u[i + 1]
            d_new[i] = d[i] - nu[i] * (d[i] - left)
            u_new[i] = u[i] - nu[i] * (u[i] - right)
        # sources: damping (implicit) and wall friction with a Karnopp stick, per cell
        for i in range(n):
            t = 0.5 * (d_new[i] + u_new[i])
            w = 0.5 * (d_new[i] - u_new[i]) / z[i]
            if fs[i] > 0.0 and abs(m[i] * w / dt) <= fs[i]:
                w = 0.0
            else:
                s = 1.0 if w > 0.0 else -1.0
                w2 = (m[i] * w - dt * s * fc[i]) / (m[i] + dt * damping)
                w = 0.0 if w2 * s < 0.0 else w2
            d[i] = t + z[i] * w
            u[i] = t - z[i] * w
    out[n_steps // every, 0], out[n_steps // every, 1] = w_rt, w_b
    return out


def upwind_speeds(case, n_cells, torque_nm, duration_s, dt_s, every):
    z, m, dx, fs, fc = upwind_cells(case, n_cells)
    c = case.wave_speed_m_s
    if c * dt_s > dx.min() * (1.0 + 1e-12):
        raise ValueError(f"Courant number {c * dt_s / dx.min():.3f} > 1")
    ends = np.array([case.drive_inertia_kg_m2, case.drive_damping_nm_s_rad,
                     case.bit_inertia_kg_m2, case.bha_damping_nm_s_rad,
                     case.static_friction_torque_nm, case.coulomb_friction_torque_nm,
                     case.friction_decay_s_rad])
    return upwind_run(z, m, dx, fs, fc, c, case.string_damping_nm_s_rad_m, ends,
                      float(torque_nm), dt_s, int(round(duration_s / dt_s)), every)


def largest_step_s(case, n_cells, output_dt_s=1e-3, courant=1.0):
    """The largest dt <= output_dt_s with Courant number <= ``courant`` that divides the
    output interval."""
    _, _, dx, _, _ = upwind_cells(case, n_cells)
    limit = courant * dx.min() / case.wave_speed_m_s
    return output_dt_s / max(1, math.ceil(output_dt_s / limit - 1e-9))
