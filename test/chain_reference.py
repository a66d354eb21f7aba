"""An N-segment lumped chain of a multi-section string, written from scratch for the tests.

Nothing of ``drill_twin.physics`` is used. The string is cut into N segments (at least one per
section, otherwise in proportion to length); the chain has N + 1 inertias: the drive (J_ms
plus half of the first segment), one between each two segments (half of each) and the bit
(J_bit plus half of the last segment), joined by springs ``G Jp / h``. Each inertia carries
its share of the string damping (``c h / 2`` per adjacent segment, against the ground, like
the mud), the wall friction of its halves of segment (soft string: buoyed weight per metre
times sin(inclination) at the half's midpoint, times the outer radius and the coefficient),
and the bit also the bit-rock friction (Stribeck, Eq 8).

Every inertia has its own Karnopp stick: a stuck inertia stays at zero speed while the torque
on it is within its static limit. RK4 steps are taken in the current modes; if one ends with
some inertia out of its mode (a sliding one moving backwards, or a stuck one whose torque
exceeds its static limit), the first such instant is found by bisection on the sub-step to
1e-12 s, the state is advanced there, the inertias concerned switch (Karnopp: a stopped one
sticks if its static limit holds it and otherwise slides the other way; a freed one slides
in the direction of its torque), and the rest of the step is taken in the new modes.
"""

import math

import numba
import numpy as np

FREE, STUCK = 2, 0          # modes: 0 stuck, +1/-1 sliding, 2 no friction at all
EVENT_S = 1e-12             # switching instants are located to this [s]
# scalar parameters
G_TORQUE, G_SB, G_CB, G_GAMMA = range(4)


@numba.njit(cache=True)
def _torques(y, n, w_index, k, c, torque, out):
    """Net spring + damping torque on each inertia (friction excluded), speeds from ``y``."""
    for i in range(n + 1):
        t = -c[i] * y[w_index + i]
        if i > 0:
            t += k[i - 1] * y[i - 1]
        if i < n:
            t -= k[i] * y[i]
        out[i] = t
    out[0] += torque


@numba.njit(cache=True)
def _friction(i, n, mode, w, ts, tc, g):
    """Sliding friction magnitude on inertia ``i`` at speed ``w``."""
    f = tc[i]
    if i == n:
        f += g[G_CB] + (g[G_SB] - g[G_CB]) * math.exp(-g[G_GAMMA] * abs(w))
    return f


@numba.njit(cache=True)
def _rhs(y, n, modes, inertia, k, c, ts, tc, g, dy, net):
    """y = [twist_0 .. twist_{n-1}, w_0 .. w_n]."""
    _torques(y, n, n, k, c, g[G_TORQUE], net)
    for i in range(n):
        dy[i] = y[n + i] - y[n + i + 1]
    for i in range(n + 1):
        m = modes[i]
        if m == STUCK:
            dy[n + i] = 0.0
        elif m == FREE:
            dy[n + i] = net[i] / inertia[i]
        else:
            dy[n + i] = (net[i] - m * _friction(i, n, m, y[n + i], ts, tc, g)) / inertia[i]


@numba.njit(cache=True)
def _rk4(y, h, n, modes, inertia, k, c, ts, tc, g, out, k1, k2, k3, k4, tmp, net):
    size = y.size
    _rhs(y, n, modes, inertia, k, c, ts, tc, g, k1, net)
    for i in range(size):
        tmp[i] = y[i] + 0.5 * h * k1[i]
    _rhs(tmp, n, modes, inertia, k, c, ts, tc, g, k2, net)
    for i in range(size):
        tmp[i] = y[i] + 0.5 * h * k2[i]
    _rhs(tmp, n, modes, inertia, k, c, ts, tc, g, k3, net)
    for i in range(size):
        tmp[i] = y[i] + h * k3[i]
    _rhs(tmp, n, modes, inertia, k, c, ts, tc, g, k4, net)
    for i in range(size):
        out[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@numba.njit(cache=True)
def _violated(y, n, modes, k, c, ts, g, net):
    """True if some inertia left its mode: a sliding one moves against its direction, or the
    torque on a stuck one exceeds its static limit."""
    _torques(y, n, n, k, c, g[G_TORQUE], net)
    for i in range(n + 1):
        m = modes[i]
        if m == STUCK:
            if abs(net[i]) > ts[i]:
                return True
        elif m != FREE and m * y[n + i] < 0.0:
            return True
    return False


@numba.njit(cache=True)
def _switch(y, n, modes, k, c, ts, g, net):
    """Karnopp at an event: stop the inertias that crossed zero (stuck if the static limit
    holds them, else sliding the other way) and free the stuck ones beyond their limit."""
    _torques(y, n, n, k, c, g[G_TORQUE], net)
    for i in range(n + 1):
        m = modes[i]
        if m == FREE:
            continue
        if m != STUCK and m * y[n + i] < 0.0:
            y[n + i] = 0.0
            m = STUCK
        if m == STUCK and abs(net[i]) > ts[i]:
            m = 1 if net[i] > 0.0 else -1
        modes[i] = m


@numba.njit(cache=True)
def chain_run(n, inertia, k, c, ts, tc, g, h, n_steps, every):
    """(drive speed, bit speed) every ``every`` steps of ``h`` from rest, all stuck; and the
    number of mode switches."""
    ts = ts.copy()
    ts[n] += g[G_SB]                      # the bit's static limit: rock plus wall
    y = np.zeros(2 * n + 1)
    trial, k1, k2, k3 = np.empty_like(y), np.empty_like(y), np.empty_like(y), np.empty_like(y)
    k4, tmp = np.empty_like(y), np.empty_like(y)
    net = np.empty(n + 1)
    modes = np.zeros(n + 1, dtype=np.int64)
    for i in range(n + 1):
        if ts[i] == 0.0:
            modes[i] = FREE
    out = np.empty((n_steps // every + 1, 2))
    events = 0
    for j in range(n_steps):
        if j % every == 0:
            out[j // every, 0], out[j // every, 1] = y[n], y[2 * n]
        rest = h
        while rest > 0.0:
            _rk4(y, rest, n, modes, inertia, k, c, ts, tc, g, trial, k1, k2, k3, k4, tmp, net)
            if not _violated(trial, n, modes, k, c, ts, g, net):
                y[:] = trial
                break
            lo, hi = 0.0, rest            # bisect for the first switch, to EVENT_S
            while hi - lo > EVENT_S:
                mid = 0.5 * (lo + hi)
                _rk4(y, mid, n, modes, inertia, k, c, ts, tc, g, trial, k1, k2, k3, k4, tmp,
                     net)
                if _violated(trial, n, modes, k, c, ts, g, net):
                    hi = mid
                else:
                    lo = mid
            _rk4(y, hi, n, modes, inertia, k, c, ts, tc, g, trial, k1, k2, k3, k4, tmp, net)
            y[:] = trial
            rest -= hi
            _switch(y, n, modes, k, c, ts, g, net)
            events += 1
    if n_steps % every == 0:
        out[n_steps // every, 0], out[n_steps // every, 1] = y[n], y[2 * n]
    return out, events


def segment_counts(case, n_base, level):
    """Segments per section: about ``n_base`` in all (at least one per section), each then
    halved ``level`` times, so that the chains of successive levels are nested."""
    total = sum(s.length_m for s in case.sections)
    return [max(1, int(round(n_base * s.length_m / total))) * 2 ** level for s in case.sections]


def chain_parameters(case, counts):
    """Arrays for :func:`chain_run` from the case's string (``counts`` segments per
    section), well path and ends."""
    lengths, jps, tops, secs = [], [], [], []
    for s, m in zip(case.sections, counts):
        for q in range(m):
            lengths.append(s.length_m / m)
            tops.append(s.top_depth_m + q * s.length_m / m)
            jps.append(s.polar_moment_m4)
            secs.append(s)
    h, jp = np.array(lengths), np.array(jps)
    n = len(h)
    rho, shear = case.density_kg_m3, case.shear_modulus_pa
    half_inertia = 0.5 * rho * h * jp
    inertia = np.zeros(n + 1)
    inertia[:-1] += half_inertia
    inertia[1:] += half_inertia
    inertia[0] += case.drive_inertia_kg_m2
    inertia[-1] += case.bit_inertia_kg_m2
    damping = np.zeros(n + 1)
    damping[:-1] += 0.5 * case.string_damping_nm_s_rad_m * h
    damping[1:] += 0.5 * case.string_damping_nm_s_rad_m * h
    damping[0] += case.drive_damping_nm_s_rad
    damping[-1] += case.bha_damping_nm_s_rad
    wall = np.zeros(n + 1)
    for j in range(n):
        s, top = secs[j], tops[j]
        for node, mid in ((j, top + 0.25 * h[j]), (j + 1, top + 0.75 * h[j])):
            inc = math.radians(float(np.interp(mid, case.survey_measured_depths_m,
                                               case.survey_inclinations_deg))
                               if case.survey_measured_depths_m else 0.0)
            wall[node] += s.buoyed_weight_n_m * s.outer_radius_m * math.sin(inc) * 0.5 * h[j]
    ts = case.wall_static_friction_coefficient * wall
    tc = case.wall_coulomb_friction_coefficient * wall
    return n, inertia, shear * jp / h, damping, ts, tc


def chain_speeds(case, counts, torque_nm, duration_s, h_s, every=1):
    """(drive speed, bit speed) [rad/s] every ``every`` steps of ``h_s`` from rest, and the
    number of mode switches."""
    n, inertia, k, c, ts, tc = chain_parameters(case, counts)
    g = np.array([torque_nm, case.static_friction_torque_nm, case.coulomb_friction_torque_nm,
                  case.friction_decay_s_rad])
    return chain_run(n, inertia, k, c, ts, tc, g, h_s, int(round(duration_s / h_s)), every)
