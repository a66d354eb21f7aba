"""The axial side of the multi_section model (compiled): axial waves, hook, bit and rock.

In an axial sub-line of impedance ``Z`` the waves ``D = F + Z v`` (down) and ``U = F - Z v``
(up) travel unchanged, ``F`` the force the string above a cut pushes the string below with
(compression positive; a hanging string is in tension, F < 0) and ``v`` the speed down the
hole. A massless node with the buoyed weight ``G`` and damping ``c`` of its share of the
string moves at

    v (Z1 + Z2 + c) = (d - u) + G

(the torsional node's equation, :mod:`.multi_section_kernel`, with the weight as a source)
and emits ``d - 2 Z1 v`` up and ``u + 2 Z2 v`` down. The hook (top): a rigid hook moves the
string's top at the block speed ``V_0``; an elastic one (``K_h``) holds it with
``H = K_h e``, ``de/dt = v_top - V_0``, massless, by BDF2 against the line (implicit and
L-stable: no step limit, and a stiff hook tends to the rigid one); the hook load ``H = G_top - c_top v_top - F_top``.

The bit (bottom), of mass ``M >= 0``:

    M dV/dt = F_bit + G_bit - c_bit V - W,     dU/dt = V

stepped by BDF2 against the line (``F_bit = b - Z V``, ``b`` the arriving down-wave), which is
L-stable and, for ``M = 0``, the algebraic force balance at the step's end: any bit mass
works at any step. The rock's force ``W = a zeta eps max(d, 0) + W_f`` is set-valued: with
``d = N (U - S)`` the depth of cut per revolution (``S`` the surface the previous blade left,
:mod:`.multi_section_axial_surface`) the equation is monotone in the new bit speed, and its
one solution is found exactly: moving down with ``W_f = a sigma l``, up with ``W_f = 0``, at
rest on the rock with the contact taking what is left (``W_f`` in ``[0, a sigma l]``), off the
rock (``d < 0``, bit bounce) with ``W = 0``, or landing exactly (``d = 0``).

The torsional side is the multi_section kernel's own step, unchanged: it reads the rock's
torque from the rgd law's state slots, into which this step writes the depth of cut and
contact force averaged over the step (the law is linear in both, so the torque is the
trapezoid of its start and end values). The axial solve takes the bit's angle at the step's
end as ``theta + dt w_b`` (its error is second order); the surface is then written along the
bit's actual path.
"""

from __future__ import annotations

import math

from drill_twin.compiled import njit
import drill_twin.physics.laws as laws
from drill_twin.physics.laws import rgd
from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models.multi_section_axial_lines import (
    AX_C_BIT, AX_C_TOP, AX_COL, AX_CUT, AX_G_BIT, AX_G_TOP, AX_KH, AX_M_BIT, AX_NA, AX_NB, AX_V0,
    AX_MU_C, AX_MU_S, AX_NODE_X, AX_WALL, AX_XA, BA_F, BA_G, BA_I0, BA_INV, BA_N, BA_R, BA_Z,
    N_AX_HEADER, N_NODE_STATE, S_D, S_EL, S_EL_PREV, S_HOOK, S_U, S_U_PREV,
    S_V, S_V_PREV, S_VTOP, S_WF, S_WOB)
from drill_twin.physics.models.multi_section_axial_surface import depth_of_cut, write_surface
from drill_twin.physics.models.multi_section_axial_wall import hand_to_torsional, node_solve
from drill_twin.physics.models.ring import wrap

LAW_BLOCK = laws.LAW_SLOTS + rgd.N_PARAMS
RGD_ID = float(list(laws.LAWS).index(rgd.NAME))
EXTRA = ("bit_axial_velocity_m_s", "weight_on_bit_n", "hook_load_n", "depth_of_cut_m")


@njit
def axial_block(p):
    """Offset of the axial block in ``p``, or -1 when the axial side is off."""
    o = int(p[ms.LAW_AT])
    if p[o] != RGD_ID or p[o + rgd.AXIAL] == 0.0:
        return -1
    return o + LAW_BLOCK


def bit_depth_at(p) -> int:
    """The state slot of the bit's depth from its start [m] (-1: the axial side off)."""
    q = axial_block(p)
    return -1 if q < 0 else int(p[q + AX_XA]) + S_U


@njit
def _ab(q, b, na):
    return q + N_AX_HEADER + b * na


@njit
def bit_solve(alpha, beta, d0, dk, cut, contact):
    """(V, W_f) with ``alpha V + cut max(d0 + dk V, 0) + W_f = beta``, W_f the set-valued
    contact (``contact`` moving down on the rock, 0 moving up or off it, anything between at
    rest on the rock or landing exactly); the left side is monotone in V, so this is the one
    solution."""
    if d0 >= 0.0:                                   # on the rock at V = 0
        low = cut * d0
        if beta < low:                              # pulled up
            v = (beta - cut * d0) / (alpha + cut * dk)
            if d0 + dk * v >= 0.0:
                return v, 0.0
            return beta / alpha, 0.0                # ... off the rock
        if beta <= low + contact:
            return 0.0, beta - low                  # at rest, the contact takes the rest
        return (beta - contact - cut * d0) / (alpha + cut * dk), contact
    if beta <= 0.0:                                 # off the rock, moving up
        return beta / alpha, 0.0
    v = beta / alpha
    if d0 + dk * v < 0.0:                           # still in flight
        return v, 0.0
    v = (beta - contact - cut * d0) / (alpha + cut * dk)
    if d0 + dk * v >= 0.0:                          # lands and cuts
        return v, contact
    v = -d0 / dk                                    # lands exactly
    return v, beta - alpha * v


@njit
def axial_torsional_step(x, hist, p, u, dt_s, q):
    """One step of the axial side, then the torsional kernel's, then the surface."""
    na = int(p[q + AX_NA])
    xa, col = int(p[q + AX_XA]), int(p[q + AX_COL])
    o = int(p[ms.LAW_AT])
    s = int(p[o + 1])
    v0 = u[1] if u.size > 1 else p[q + AX_V0]
    head = int(x[ms.HEAD])
    new = wrap(head + 1, hist.shape[0])
    bi0, bf, bz = _ab(q, BA_I0, na), _ab(q, BA_F, na), _ab(q, BA_Z, na)
    binv, bg = _ab(q, BA_INV, na), _ab(q, BA_G, na)
    last = na - 1
    a1 = ms._arrival(hist, col + na, head, int(p[bi0]), p[bf], 0)
    b1 = ms._arrival(hist, col + last, head, int(p[bi0 + last]), p[bf + last], 0)
    wall = p[q + AX_WALL] != 0.0
    if wall:
        n = int(p[ms.N_LINES])
        ti0, tf, tinv = ms.block(ms.B_I0, n), ms.block(ms.B_F, n), ms.block(ms.B_INV, n)
        bn, br, xn = _ab(q, BA_N, na), _ab(q, BA_R, na), int(p[q + AX_NODE_X])
    for j in range(1, na):
        d = ms._arrival(hist, col + j - 1, head, int(p[bi0 + j - 1]), p[bf + j - 1], 0)
        w = ms._arrival(hist, col + na + j, head, int(p[bi0 + j]), p[bf + j], 0)
        if wall:
            s_t = ms._arrival(hist, j - 1, head, int(p[ti0 + j - 1]), p[tf + j - 1], 0) \
                - ms._arrival(hist, n + j, head, int(p[ti0 + j]), p[tf + j], 0)
            v, w_t = node_solve(d - w + p[bg + j], s_t, p[binv + j], p[tinv + j], p[bn + j],
                                p[br + j], p[q + AX_MU_S], p[q + AX_MU_C], x,
                                xn + N_NODE_STATE * j)
            hand_to_torsional(p, x, n, j, s_t, w_t)
        else:
            v = (d - w + p[bg + j]) * p[binv + j]
        hist[new, col + na + j - 1] = d - 2.0 * p[bz + j - 1] * v
        hist[new, col + j] = w + 2.0 * p[bz + j] * v
    # the hook
    z0, c0, g0, kh = p[bz], p[q + AX_C_TOP], p[q + AX_G_TOP], p[q + AX_KH]
    if kh == 0.0:
        vt = v0
    else:                       # BDF2 on the stretch: L-stable for any hook stiffness
        el, el_p = x[xa + S_EL], x[xa + S_EL_PREV]
        ebar = (4.0 * el - el_p) / 3.0 - 2.0 * dt_s / 3.0 * v0
        vt = (g0 - a1 - kh * ebar) / (z0 + c0 + 2.0 * dt_s / 3.0 * kh)
        x[xa + S_EL_PREV] = el
        x[xa + S_EL] = ebar + 2.0 * dt_s / 3.0 * vt
    x[xa + S_HOOK] = g0 - c0 * vt - (a1 + z0 * vt)
    x[xa + S_VTOP] = vt
    hist[new, col] = a1 + 2.0 * z0 * vt
    # the bit: BDF2 against the line, the rock set-valued
    zl, m = p[bz + last], p[q + AX_M_BIT]
    v, z, vp, zp = x[xa + S_V], x[xa + S_U], x[xa + S_V_PREV], x[xa + S_U_PREV]
    alpha = zl + p[q + AX_C_BIT] + 1.5 * m / dt_s
    beta = b1 + p[q + AX_G_BIT] + m * (4.0 * v - vp) / (2.0 * dt_s)
    ubar, kap = (4.0 * z - zp) / 3.0, 2.0 * dt_s / 3.0
    nb = p[q + AX_NB]
    theta_b = x[ms.TH_B]
    th_pred = theta_b + dt_s * x[ms.W_B]
    d0 = depth_of_cut(p, q, x, xa, hist, th_pred, ubar)
    cut = p[q + AX_CUT]
    v_n, wf = bit_solve(alpha, beta, d0, nb * kap, cut, p[o + rgd.SIGMA_L])
    z_n = ubar + kap * v_n
    d_n = d0 + nb * kap * v_n
    hist[new, col + na + last] = b1 - 2.0 * zl * v_n
    # the torsional step, reading the rock's torque averaged over the step
    d_old, wf_old = x[xa + S_D], x[xa + S_WF]
    x[s + rgd.D] = 0.5 * (max(d_old, 0.0) + max(d_n, 0.0))
    x[s + rgd.WF] = 0.5 * (wf_old + wf)
    ms.multi_section_step(x, hist, p, u, dt_s)
    write_surface(p, q, x, xa, hist, theta_b, x[ms.TH_B], z, z_n)
    x[xa + S_V_PREV], x[xa + S_U_PREV] = v, z
    x[xa + S_V], x[xa + S_U] = v_n, z_n
    x[xa + S_D], x[xa + S_WF] = d_n, wf
    x[s + rgd.D], x[s + rgd.WF] = d_n, wf
    x[xa + S_WOB] = cut * max(d_n, 0.0) + wf


@njit
def step(x, hist, p, u, dt_s):
    """The multi_section model's step: the torsional kernel's alone when the axial side is
    off (bit for bit as before), else the axial-torsional step."""
    q = axial_block(p)
    if q < 0:
        ms.multi_section_step(x, hist, p, u, dt_s)
    else:
        axial_torsional_step(x, hist, p, u, dt_s, q)


@njit
def extra(x, hist, p, out):
    """bit axial velocity [m/s], weight on bit [N], hook load [N], depth of cut [m/rev];
    NaN with the axial side off."""
    q = axial_block(p)
    if q < 0:
        out[0] = out[1] = out[2] = out[3] = math.nan
        return
    xa = int(p[q + AX_XA])
    out[0] = x[xa + S_V]
    out[1] = x[xa + S_WOB]
    out[2] = x[xa + S_HOOK]
    out[3] = x[xa + S_D]
