"""The lumped axial-torsional model: the lumped model's two inertias plus an axial BHA mass
on the string's axial spring, drilling through the rgd law (docs/model.md, Axial-torsional
lumped model).

    J_ms dw_rt/dt = T_rt - C_ms w_rt - K_dp phi - C_dp (w_rt - w_b)
    J_ds dw_b/dt  = K_dp phi + C_dp (w_rt - w_b) - C_eb w_b - T
    M    dV/dt    = W_s - K_a e - C_a V - W         de/dt = V - V_0

``e`` is the elongation of the string and hook springs in series (hook load ``K_a e``),
``W_s`` the buoyed weight of the string, ``V_0`` the block (hoist) speed, the second drive
input ``u[1]`` [m/s, down positive] (the case's ``block_speed_m_s`` is its initial value,
and the value a step given only ``u[0]`` uses), ``W`` and ``T`` the rock's
force and torque on the bit. The depth of cut per revolution ``d = N (U - S(theta - 2 pi/N))``
reads the bottom-hole surface ``S`` that the previous blade left, kept over the bit angle
(one blade passage of nodes, so a long stick adds nothing to it). With ``axial_dynamics``
0.0 the axial side is frozen and the step is the lumped model's, to round-off.
"""

import math

import numpy as np

from drill_twin.compiled import njit
import drill_twin.physics.laws as laws
from drill_twin.physics.drive import TABLE_TORQUE
from drill_twin.physics.laws import rgd
from drill_twin.physics.models.contract import AXIAL_OUTPUTS, Model, StateLayout
from drill_twin.physics.models.lumped import pipe_torque, torsional_rates

W_RT, W_B, TWIST, TH_RT, TH_B, STUCK, V, U, EL, ASTUCK, TH_MAX, S_MAX, N_MAX = range(13)
N_STATE = 13
LAYOUT = StateLayout(table_speed_rad_s=W_RT, bit_speed_rad_s=W_B, table_angle_rad=TH_RT,
                     bit_angle_rad=TH_B, bit_stuck=STUCK, bit_axial_speed_m_s=V,
                     bit_depth_m=U)
TORSIONAL_LAYOUT = LAYOUT._replace(bit_axial_speed_m_s=-1, bit_depth_m=-1)
J_MS, J_DS, K_DP, C_MS, C_DP, C_EB, M_A, K_A, C_A, W_S, AX, NB, NODES, V0, LAW = range(15)
NODES_PER_PASSAGE = 2048        # nodes of the bottom-hole surface over one blade passage
EXTRA = AXIAL_OUTPUTS


def axial_on(case) -> bool:
    return case.axial_dynamics != 0.0


def _area(do, di):
    return math.pi / 4.0 * (do * do - di * di)


def axial_constants(case) -> dict:
    """The axial lump (BHA + a third of the pipe + the bit), the string's axial spring in
    series with the hook, its damping and buoyed weight (a vertical string)."""
    rho = case.density_kg_m3
    a_dp = _area(case.pipe_outer_diameter_m, case.pipe_inner_diameter_m)
    m_bha = rho * (case.hwdp_length_m * _area(case.hwdp_outer_diameter_m,
                                              case.hwdp_inner_diameter_m)
                   + case.collar_length_m * _area(case.collar_outer_diameter_m,
                                                  case.collar_inner_diameter_m))
    m_dp = rho * case.pipe_length_m * a_dp
    k_string = case.youngs_modulus_pa * a_dp / case.pipe_length_m
    k = k_string if case.hook_stiffness_n_m == 0.0 else \
        1.0 / (1.0 / k_string + 1.0 / case.hook_stiffness_n_m)
    length = case.pipe_length_m + case.hwdp_length_m + case.collar_length_m
    buoyancy = 1.0 - case.mud_density_kg_m3 / rho
    return dict(mass_kg=m_bha + m_dp / 3.0 + case.bit_mass_kg, stiffness_n_m=k,
                damping_n_s_m=case.string_axial_damping_n_s_m2 * length,
                buoyed_weight_n=buoyancy * 9.80665 * (m_bha + m_dp))


def parameters(case, drive: float = TABLE_TORQUE) -> np.ndarray:
    if case.bit_blade_count != round(case.bit_blade_count):
        raise ValueError(f"bit_blade_count must be a whole number, got {case.bit_blade_count}")
    ax = axial_constants(case)
    on = axial_on(case)
    if on and laws.law_of(case).NAME != rgd.NAME:
        raise ValueError("axial_dynamics 1.0 needs bit_rock_law: rgd (the weight on bit then "
                         f"comes from the cutting law), got {laws.law_of(case).NAME}")
    return np.concatenate([
        [case.drive_inertia_kg_m2, case.lumped_bit_inertia_kg_m2, case.pipe_stiffness_nm_rad,
         case.drive_damping_nm_s_rad, case.pipe_damping_nm_s_rad, case.bha_damping_nm_s_rad,
         ax["mass_kg"], ax["stiffness_n_m"], ax["damping_n_s_m"], ax["buoyed_weight_n"],
         1.0 if on else 0.0, case.bit_blade_count, float(NODES_PER_PASSAGE),
         case.block_speed_m_s],
        laws.law_block(case, N_STATE, LAYOUT if on else TORSIONAL_LAYOUT),
        [drive]]).astype(np.float64)


def history_bytes(case, dt_s):
    return 8.0 * (NODES_PER_PASSAGE + 4)


def _initial(case, dt_s, p):
    """At rest, untwisted, bit stuck, just touching a flat bottom (the hook holds the whole
    buoyed weight)."""
    x = np.zeros(N_STATE + laws.state_size(case))
    x[STUCK] = 1.0
    x[ASTUCK] = 1.0
    x[EL] = p[W_S] / p[K_A]
    return x, np.zeros((1, NODES_PER_PASSAGE + 4))


def _steady(case, dt_s, p, speed, torque):
    """Table and bit at ``speed``, the spring carrying ``torque``; with axial dynamics the
    bit drills steadily at the block speed (the bottom a helix of pitch 2 pi V_0 / speed)."""
    x, hist = _initial(case, dt_s, p)
    x[W_RT] = x[W_B] = speed
    x[TWIST] = torque / p[K_DP]
    x[STUCK] = 1.0 if speed == 0.0 else 0.0
    if p[AX] != 0.0 and speed > 0.0:
        v0 = p[V0]
        dth = 2.0 * math.pi / p[NB] / p[NODES]
        r = hist.shape[1]
        for j in range(-r + 1, 1):
            hist[0, j % r] = v0 * j * dth / speed
        x[V] = v0
        x[ASTUCK] = 1.0 if v0 == 0.0 else 0.0
        d = 2.0 * math.pi * v0 / speed
        wob = rgd.weight_on_bit_n(case, d, rgd.contact_limit_n(case) if v0 > 0 else 0.0)
        x[EL] = (p[W_S] - p[C_A] * v0 - wob) / p[K_A]
        _set_contact(p, x, hist, 1.0 if v0 > 0 else 0.0, 0.0)
    return x, hist


def max_dt_s(case) -> float:
    j_ms, j_b, k = case.drive_inertia_kg_m2, case.lumped_bit_inertia_kg_m2, \
        case.pipe_stiffness_nm_rad
    rates = [math.sqrt(k * (1 / j_ms + 1 / j_b)),
             case.pipe_damping_nm_s_rad * (1 / j_ms + 1 / j_b),
             case.drive_damping_nm_s_rad / j_ms,
             (case.bha_damping_nm_s_rad + laws.steepest_slope_nm_s_rad(case)) / j_b]
    if axial_on(case):
        ax = axial_constants(case)
        cut = case.bit_radius_m * case.rgd_force_ratio * case.rgd_intrinsic_specific_energy_pa
        rates += [math.sqrt((ax["stiffness_n_m"] + cut * case.bit_blade_count) / ax["mass_kg"]),
                  ax["damping_n_s_m"] / ax["mass_kg"]]
    return 0.5 / max(rates)


def _remap(old_case, new_case, dt_s, x, hist, old_p, new_p):
    """Keep the speeds, the spring torque K_dp * twist, the hook load K_a * e and the
    bottom-hole surface (whose nodes are a blade passage apart: the blade count and the axial
    switch are fixed for a run)."""
    if new_p[NB] != old_p[NB] or new_p[AX] != old_p[AX]:
        raise ValueError("bit_blade_count and axial_dynamics are fixed for a run")
    x[TWIST] *= old_p[K_DP] / new_p[K_DP]
    x[EL] *= old_p[K_A] / new_p[K_A]
    return x, hist


# --- the bottom-hole surface: node j (unwrapped angle j dth) in slot j % R of hist[0] ---
@njit
def _node(hist, j):
    r = hist.shape[1]
    return hist[0, j % r]


@njit
def _previous_pass(p, hist, theta):
    """The surface the previous blade left at the bit angle ``theta``, S(theta - 2 pi / N)."""
    dth = 2.0 * math.pi / p[NB] / p[NODES]
    q = theta / dth - p[NODES]
    j = math.floor(q)
    f = q - j
    j = int(j)
    return (1.0 - f) * _node(hist, j) + f * _node(hist, j + 1)


@njit
def _this_pass(p, x, hist, theta):
    """The surface this blade left at ``theta`` (behind the furthest angle reached)."""
    dth = 2.0 * math.pi / p[NB] / p[NODES]
    n_max = int(x[N_MAX])
    q = theta / dth
    j = int(math.floor(q))
    j = max(j, n_max - int(p[NODES]))
    if j >= n_max:
        a0 = n_max * dth
        f = (theta - a0) / (x[TH_MAX] - a0) if x[TH_MAX] > a0 else 0.0
        return (1.0 - f) * _node(hist, n_max) + f * x[S_MAX]
    f = min(max(q - j, 0.0), 1.0)
    return (1.0 - f) * _node(hist, j) + f * _node(hist, j + 1)


@njit
def _cut_depth(p, x, hist, theta, u):
    """Depth of cut per revolution ``N (U - S)`` [m] (negative: off bottom)."""
    if theta >= x[TH_MAX]:
        s = _previous_pass(p, hist, theta)
    else:
        s = _this_pass(p, x, hist, theta)
    return p[NB] * (u - s)


@njit
def _rock(p, x, hist, theta, u, direction, down):
    """(depth of cut, cutting force, contact force) with the axial mode ``direction``
    (+1 down, -1 up, 0 stuck: then ``down`` is the force pushing the bit on the rock)."""
    o = LAW
    d = _cut_depth(p, x, hist, theta, u)
    if d < 0.0:
        return d, 0.0, 0.0
    wc = p[o + rgd.A] * p[o + rgd.ZETA] * p[o + rgd.EPS] * d
    if direction > 0.0:
        wf = p[o + rgd.SIGMA_L]
    elif direction < 0.0:
        wf = 0.0
    else:
        wf = min(max(down - wc, 0.0), p[o + rgd.SIGMA_L])
    return d, wc, wf


@njit
def _set_contact(p, x, hist, mode, down):
    """Write the law's state (depth of cut, contact force) for the axial ``mode``; return
    the weight on bit."""
    s = int(p[LAW + 1])
    direction = mode if mode != 2.0 else (1.0 if x[V] > 0.0 else -1.0)
    d, wc, wf = _rock(p, x, hist, x[TH_B], x[U], direction, down)
    x[s + rgd.D] = d
    x[s + rgd.WF] = wf
    return wc + wf


@njit
def _write_surface(p, x, hist, th0, th1, u0, u1):
    """Record the surface the bit leaves while turning forwards beyond the furthest angle."""
    if th1 <= x[TH_MAX]:
        return
    dth = 2.0 * math.pi / p[NB] / p[NODES]
    r = hist.shape[1]
    j = int(x[N_MAX]) + 1
    while j * dth <= th1:
        phi = j * dth
        f = (phi - th0) / (th1 - th0) if th1 > th0 else 1.0
        hist[0, j % r] = max(u0 + (u1 - u0) * f, _previous_pass(p, hist, phi))
        x[N_MAX] = j
        j += 1
    x[S_MAX] = max(u1, _previous_pass(p, hist, th1))
    x[TH_MAX] = th1


@njit
def _axial_push(p, v, el):
    """The force pushing the bit mass down, without the rock's [N]."""
    return p[W_S] - p[K_A] * el - p[C_A] * v


@njit
def _axial_mode(p, x, hist):
    """+1 down, -1 up, 0 stuck, 2 off bottom, at a step's start."""
    d = _cut_depth(p, x, hist, x[TH_B], x[U])
    v = x[V]
    if d < 0.0:
        return 2.0
    if x[ASTUCK] != 0.0 or v == 0.0:
        net = _axial_push(p, 0.0, x[EL]) - p[LAW + rgd.A] * p[LAW + rgd.ZETA] \
            * p[LAW + rgd.EPS] * d
        if 0.0 <= net <= p[LAW + rgd.SIGMA_L]:
            return 0.0
        return 1.0 if net > 0.0 else -1.0
    return 1.0 if v > 0.0 else -1.0


@njit
def _axial_rate(p, x, hist, mode, theta, u, v, el):
    """(dV/dt, rock force) for the axial ``mode`` at a stage."""
    if mode == 0.0:
        return 0.0, 0.0
    direction = mode if mode != 2.0 else (1.0 if v > 0.0 else -1.0)
    d, wc, wf = _rock(p, x, hist, theta, u, direction, 0.0)
    s = int(p[LAW + 1])
    x[s + rgd.D] = d
    x[s + rgd.WF] = wf
    return (_axial_push(p, v, el) - wc - wf) / p[M_A], wc + wf


@njit
def lumped_axial_step(x, hist, p, u, dt_s):
    """One Heun step of the axial-torsional lump (the lumped model's step when the axial
    side is off); modes frozen over the step, stick tests at its end."""
    drive_input = u[0]
    v0 = u[1] if u.size > 1 else p[V0]       # the hoist speed [m/s], down positive
    law = int(p[LAW])
    axial = p[AX] != 0.0
    w_rt, w_b, twist = x[W_RT], x[W_B], x[TWIST]
    v, z, el, th_b = x[V], x[U], x[EL], x[TH_B]
    amode = 0.0
    if axial:
        amode = _axial_mode(p, x, hist)
        _set_contact(p, x, hist, amode, _axial_push(p, 0.0, el))
        if amode == 0.0:
            v = 0.0
    t_ab = pipe_torque(p, w_rt, w_b, twist) - p[C_EB] * w_b
    d = laws.slip_direction(law, p, LAW, x, x[STUCK] != 0.0, w_b, t_ab, 0.0)
    if d == 0.0:
        w_b = 0.0
    a_v1 = 0.0
    if axial and amode != 0.0:
        a_v1, _ = _axial_rate(p, x, hist, amode, th_b, z, v, el)
    a_rt1, a_b1 = torsional_rates(p, x, LAW, drive_input, d, w_rt, w_b, twist)
    w_rt_p = w_rt + dt_s * a_rt1
    speed_given = p[p.size - 1] != TABLE_TORQUE
    if speed_given:
        w_rt_p = drive_input
    w_b_p = w_b + dt_s * a_b1
    twist_p = twist + dt_s * (w_rt - w_b)
    if axial:
        v_p = v + dt_s * a_v1
        z_p = z + dt_s * v
        el_p = el + dt_s * (v - v0)
        th_p = th_b + dt_s * w_b
        if amode != 0.0:
            a_v2, _ = _axial_rate(p, x, hist, amode, th_p, z_p, v_p, el_p)
        else:
            a_v2 = 0.0
            _rock_stuck(p, x, hist, th_p, z, el_p)
    a_rt2, a_b2 = torsional_rates(p, x, LAW, drive_input, d, w_rt_p, w_b_p, twist_p)
    w_rt_n = w_rt + 0.5 * dt_s * (a_rt1 + a_rt2)
    if speed_given:
        w_rt_n = drive_input
    w_b_n = w_b + 0.5 * dt_s * (a_b1 + a_b2)
    twist_n = twist + 0.5 * dt_s * ((w_rt - w_b) + (w_rt_p - w_b_p))
    if axial:
        v_n = v + 0.5 * dt_s * (a_v1 + a_v2)
        z_n = z + 0.5 * dt_s * (v + v_p)
        el_n = el + 0.5 * dt_s * (v + v_p) - dt_s * v0
        th_n = th_b + 0.5 * dt_s * (w_b + w_b_n)
        _write_surface(p, x, hist, th_b, th_n, z, z_n)
        x[TH_B] = th_n
        x[U] = z_n
        x[EL] = el_n
        astuck = amode == 0.0
        if (amode == 1.0 and v_n <= 0.0) or (amode == -1.0 and v_n >= 0.0):
            x[V] = 0.0
            x[ASTUCK] = 1.0
            if _axial_mode(p, x, hist) == 0.0:
                v_n = 0.0
                astuck = True
        x[V] = v_n
        x[ASTUCK] = 1.0 if astuck else 0.0
        _set_contact(p, x, hist, _axial_mode(p, x, hist), _axial_push(p, 0.0, el_n))
    stuck = d == 0.0
    if laws.sticks(law, p, LAW, x, d, w_b_n, pipe_torque(p, w_rt_n, 0.0, twist_n), 0.0):
        w_b_n = 0.0
        stuck = True
    x[TH_RT] += 0.5 * dt_s * (w_rt + w_rt_n)
    if not axial:
        x[TH_B] += 0.5 * dt_s * (w_b + w_b_n)
    x[W_RT] = w_rt_n
    x[W_B] = w_b_n
    x[TWIST] = twist_n
    x[STUCK] = 1.0 if stuck else 0.0
    laws.advance(law, p, LAW, x, w_b_n, dt_s)


@njit
def _rock_stuck(p, x, hist, theta, u, el):
    """The law's state at a stage with the bit axially stuck (the contact takes the push)."""
    s = int(p[LAW + 1])
    d, wc, wf = _rock(p, x, hist, theta, u, 0.0, _axial_push(p, 0.0, el))
    x[s + rgd.D] = d
    x[s + rgd.WF] = wf


@njit
def lumped_axial_outputs(x, hist, p):
    pipe = pipe_torque(p, x[W_RT], x[W_B], x[TWIST])
    return pipe, pipe - p[C_EB] * x[W_B]


@njit
def lumped_axial_extra(x, hist, p, out):
    """bit axial velocity [m/s], weight on bit [N], hook load [N], depth of cut [m/rev]."""
    if p[AX] == 0.0:        # the weight on bit is the case's; no hook, no cutting state
        out[0] = out[1] = out[2] = out[3] = math.nan
        return
    s = int(p[LAW + 1])
    d, wf = x[s + rgd.D], x[s + rgd.WF]
    out[0] = x[V]
    out[1] = p[LAW + rgd.A] * p[LAW + rgd.ZETA] * p[LAW + rgd.EPS] * max(d, 0.0) + \
        (wf if d >= 0.0 else 0.0)
    out[2] = p[K_A] * x[EL]
    out[3] = d


MODEL = Model(name="lumped_axial", layout=LAYOUT, step=lumped_axial_step,
              outputs=lumped_axial_outputs,
              parameters=lambda case, dt_s, drive: parameters(case, drive),
              initial=_initial, steady=_steady, history_bytes=history_bytes,
              max_dt_s=max_dt_s, remap=_remap, n_inputs=2, extra_outputs=EXTRA,
              extra_outputs_fn=lumped_axial_extra, law_offset=lambda p: LAW,
              description="two inertias and an axial BHA mass, drilling through rgd")
