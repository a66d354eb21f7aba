"""An N-segment lumped axial-torsional chain of a uniform string on an rgd bit, written from
scratch for the tests (nothing of ``drill_twin.physics`` is used).

The string of length L is cut into N segments of length h; the chain has N + 1 nodes: the top
(driven: the table speed and the block speed are prescribed, a rigid hook), N - 1 interior
nodes of one segment's mass rho A h and inertia rho Jp h, and the bit (half a segment plus the
bit's own mass and inertia). Neighbours are joined by the springs E A / h and G Jp / h; each
node carries its share of the buoyed weight q h (the bit: q h / 2 plus its own) and of the
axial and torsional string damping (h, h / 2 at the bit), the bit also the BHA damping.

The rock (Richard-Germay-Detournay): W = a zeta eps d + W_f, T = a^2 eps d / 2 + a mu gamma
W_f / 2, with the depth of cut per revolution d = N_b (U(t) - S(t')), t' the instant the bit angle
was theta(t) - 2 pi / N_b and S the surface the blade left then, max(U, the surface before),
read from the run's own history over time (the bit must not turn back: counted); W_f = a sigma l moving down, 0 moving up, and at
rest whatever is left of the push within [0, a sigma l]. The torsional contact is set-valued
the same way (at rest within [-T_f, T_c + T_f]). The table speed ramps from 0 to P_W0 over
P_RAMP seconds; the block runs at P_LOAD_X V_0 until P_LOAD_S seconds (a quick loading), then
at V_0.

RK4 steps with the bit's modes frozen; a bit whose speed crossed zero in a step is set to rest
at the step's end if the rock holds it (first order at the switch: the step must be small).
"""

import math

import numba
import numpy as np

# scalars
(P_N, P_M, P_J, P_MB, P_JB, P_KA, P_KT, P_Q, P_QB, P_CA, P_CT, P_CAB, P_CTB, P_V0, P_W0,
 P_RAMP, P_CUT, P_SL, P_TC, P_TF, P_NB, P_LOAD_S, P_LOAD_X) = range(23)


def chain_parameters(case, n_segments):
    """The chain's scalars for a uniform string ``case`` (its first section's geometry)."""
    s = case.sections[0]
    length = sum(x.length_m for x in case.sections)
    h = length / n_segments
    area = math.pi / 4 * (s.outer_diameter_m ** 2 - s.inner_diameter_m ** 2)
    jp = math.pi / 32 * (s.outer_diameter_m ** 4 - s.inner_diameter_m ** 4)
    rho = case.density_kg_m3
    q = (rho - case.mud_density_kg_m3) * 9.80665 * area
    a = case.bit_radius_m
    g = np.zeros(23)
    g[P_N] = n_segments
    g[P_M], g[P_J] = rho * area * h, rho * jp * h
    g[P_MB] = 0.5 * rho * area * h + case.bit_mass_kg
    g[P_JB] = 0.5 * rho * jp * h + case.bit_inertia_kg_m2
    g[P_KA], g[P_KT] = case.youngs_modulus_pa * area / h, case.shear_modulus_pa * jp / h
    g[P_Q] = q * h
    g[P_QB] = 0.5 * q * h + case.bit_mass_kg * 9.80665 * (1 - case.mud_density_kg_m3 / rho)
    g[P_CA], g[P_CT] = case.string_axial_damping_n_s_m2 * h, case.string_damping_nm_s_rad_m * h
    g[P_CAB] = 0.5 * g[P_CA]
    g[P_CTB] = 0.5 * g[P_CT] + case.bha_damping_nm_s_rad
    g[P_V0] = case.block_speed_m_s
    g[P_LOAD_X] = 1.0                # the block at P_LOAD_X V_0 until P_LOAD_S [s]
    g[P_CUT] = a * case.rgd_force_ratio * case.rgd_intrinsic_specific_energy_pa
    g[P_SL] = a * case.rgd_contact_strength_pa * case.rgd_wear_flat_length_m
    g[P_TC] = 0.5 * a * a * case.rgd_intrinsic_specific_energy_pa    # per m of cut
    g[P_TF] = 0.5 * a * case.rgd_contact_friction_coefficient * case.rgd_bit_constant
    g[P_NB] = case.bit_blade_count
    return g


@numba.njit(cache=True)
def _delayed_depth(th_h, u_h, count, theta, nb):
    """U at the instant the bit angle was ``theta - 2 pi / nb`` (0 before the run)."""
    target = theta - 2.0 * math.pi / nb
    if count == 0 or target <= th_h[0]:
        return 0.0
    i = np.searchsorted(th_h[:count], target)      # th_h[i-1] < target <= th_h[i]
    if i >= count:
        return u_h[count - 1]
    f = (target - th_h[i - 1]) / (th_h[i] - th_h[i - 1])
    return u_h[i - 1] + f * (u_h[i] - u_h[i - 1])


@numba.njit(cache=True)
def _rhs(y, g, t, am, tm, th_h, u_h, count, dy, rock):
    """y = [U_1..U_N, th_1..th_N, V_1..V_N, w_1..w_N, U_top, th_top] (node 0 driven)."""
    n = int(g[P_N])
    w_top = g[P_W0] * min(1.0, t / g[P_RAMP])
    # bit's rock at this stage
    u_b, th_b = y[n - 1], y[2 * n - 1]
    d = g[P_NB] * (u_b - _delayed_depth(th_h, u_h, count, th_b, g[P_NB]))
    dpos = max(d, 0.0)
    for i in range(1, n + 1):
        k = i - 1
        u_up = y[4 * n] if i == 1 else y[k - 1]
        th_up = y[4 * n + 1] if i == 1 else y[n + k - 1]
        v, w = y[2 * n + k], y[3 * n + k]
        fa = -g[P_KA] * (y[k] - u_up)
        ft = -g[P_KT] * (y[n + k] - th_up)
        if i < n:
            fa += g[P_KA] * (y[k + 1] - y[k]) + g[P_Q] - g[P_CA] * v
            ft += g[P_KT] * (y[n + k + 1] - y[n + k]) - g[P_CT] * w
            dy[2 * n + k] = fa / g[P_M]
            dy[3 * n + k] = ft / g[P_J]
        else:
            fa += g[P_QB] - g[P_CAB] * v
            ft -= g[P_CTB] * w
            if am > 0.0:
                wf = g[P_SL]
            elif am < 0.0:
                wf = 0.0
            else:
                wf = min(max(fa - g[P_CUT] * dpos, 0.0), g[P_SL])
            if d < 0.0:
                wf = 0.0
            wob = g[P_CUT] * dpos + wf
            tob = g[P_TC] * dpos + g[P_TF] * wf
            rock[0], rock[1], rock[2], rock[3] = wob, tob, d, fa
            rock[4] = ft
            dy[2 * n + k] = 0.0 if am == 0.0 else (fa - wob) / g[P_MB]
            dy[3 * n + k] = 0.0 if tm == 0.0 else (ft - tm * tob) / g[P_JB]
        dy[k] = v
        dy[n + k] = w
    dy[4 * n] = g[P_V0] * (g[P_LOAD_X] if t < g[P_LOAD_S] else 1.0)
    dy[4 * n + 1] = w_top


@numba.njit(cache=True)
def run_chain(g, duration_s, dt_s, out_every):
    """(bit speed [rad/s], WOB [N], bit axial speed [m/s]) every ``out_every`` steps."""
    n = int(g[P_N])
    steps = int(round(duration_s / dt_s))
    y = np.zeros(4 * n + 2)
    # hanging at rest, the bit just touching: the segment above node i stretched by the
    # weight below it
    pos = np.zeros(n + 1)           # the bit at U = 0, each node above by its segment's stretch
    below = g[P_QB]
    for i in range(n, 0, -1):
        pos[i - 1] = pos[i] - below / g[P_KA]
        below += g[P_Q]
    for i in range(1, n + 1):
        y[i - 1] = pos[i]
    y[4 * n] = pos[0]
    th_h = np.zeros(steps + 1)
    u_h = np.zeros(steps + 1)
    count = 0
    am, tm = 0.0, 0.0
    k1, k2, k3, k4 = (np.zeros(y.size), np.zeros(y.size), np.zeros(y.size),
                      np.zeros(y.size))
    tmp = np.zeros(y.size)
    rock = np.zeros(5)
    n_out = steps // out_every
    w_out, wob_out, v_out = np.zeros(n_out), np.zeros(n_out), np.zeros(n_out)
    bad = 0
    for s in range(steps):
        t = s * dt_s
        # modes at the step's start
        _rhs(y, g, t, 0.0, 0.0, th_h, u_h, count, k1, rock)
        v_b, w_b = y[3 * n - 1], y[4 * n - 1]
        d, fa, ft = rock[2], rock[3], rock[4]
        dpos = max(d, 0.0)
        if v_b > 0.0:
            am = 1.0
        elif v_b < 0.0:
            am = -1.0
        else:
            net = fa - g[P_CUT] * dpos
            if d >= 0.0 and 0.0 <= net <= g[P_SL]:
                am = 0.0
            elif d < 0.0:
                am = 1.0 if fa > 0.0 else -1.0
            else:
                am = 1.0 if net > g[P_SL] else -1.0
        wf = g[P_SL] if (am > 0.0 and d >= 0.0) else (
            min(max(fa - g[P_CUT] * dpos, 0.0), g[P_SL]) if (am == 0.0 and d >= 0.0) else 0.0)
        tc, tf = g[P_TC] * dpos, g[P_TF] * wf
        if w_b > 0.0:
            tm = 1.0
        elif w_b < 0.0:
            tm = -1.0
        else:
            if -tf <= ft <= tc + tf:
                tm = 0.0
            else:
                tm = 1.0 if ft > 0.0 else -1.0
        _rhs(y, g, t, am, tm, th_h, u_h, count, k1, rock)
        for i in range(y.size):
            tmp[i] = y[i] + 0.5 * dt_s * k1[i]
        _rhs(tmp, g, t + 0.5 * dt_s, am, tm, th_h, u_h, count, k2, rock)
        for i in range(y.size):
            tmp[i] = y[i] + 0.5 * dt_s * k2[i]
        _rhs(tmp, g, t + 0.5 * dt_s, am, tm, th_h, u_h, count, k3, rock)
        for i in range(y.size):
            tmp[i] = y[i] + dt_s * k3[i]
        _rhs(tmp, g, t + dt_s, am, tm, th_h, u_h, count, k4, rock)
        for i in range(y.size):
            y[i] += dt_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        # a speed that crossed zero: at rest (the next step's start tests the hold)
        if am != 0.0 and y[3 * n - 1] * am < 0.0:
            y[3 * n - 1] = 0.0
        if tm != 0.0 and y[4 * n - 1] * tm < 0.0:
            y[4 * n - 1] = 0.0
        if y[3 * n - 1] < 0.0:
            bad += 1
        if y[4 * n - 1] < 0.0:
            bad += 1000000
        th_h[count] = y[2 * n - 1]      # the surface the blade leaves: never above the last
        u_h[count] = max(y[n - 1], _delayed_depth(th_h, u_h, count, y[2 * n - 1], g[P_NB]))
        count += 1
        if (s + 1) % out_every == 0:
            j = (s + 1) // out_every - 1
            _rhs(y, g, t + dt_s, am, tm, th_h, u_h, count, k1, rock)
            w_out[j], wob_out[j], v_out[j] = y[4 * n - 1], rock[0], y[3 * n - 1]
    return w_out, wob_out, v_out, bad
