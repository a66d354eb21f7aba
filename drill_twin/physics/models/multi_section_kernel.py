"""The multi_section model: a string of sections as digital waveguides.

The string is cut into sub-lines: lossless torsional delay lines (the exact travelling-wave
form of :mod:`drill_twin.physics.models.distributed`) joined by massless nodes. All steel has
one wave speed ``c``, so the sub-lines are a whole number of steps of delay, except one
remainder sub-line per section that carries the fractional part (one linear interpolation per
section and direction). :mod:`drill_twin.physics.models.multi_section_lines` does that split.

In a sub-line of impedance ``Z`` the waves ``D = T + Z w`` (going down) and ``U = T - Z w``
(going up) travel unchanged. A node between a sub-line of impedance ``Z1`` above and ``Z2``
below carries the string damping ``c_n`` of its share of length and the wall friction of
that share; with the arriving waves ``d`` (from above) and ``u`` (from below), its speed
``w`` solves exactly (Kelly-Lochbaum scattering when ``Z1 != Z2``, a section junction)

    w (Z1 + Z2 + c_n) = (d - u) - T_wall

where a stuck node (``w = 0``) holds while ``|d - u| <= T_static``, breaks away beyond it and
slides with ``T_coulomb sign(w)``; a sliding node sticks when the Coulomb solution would
reverse. It emits ``d - 2 Z1 w`` up and ``u + 2 Z2 w`` down. The top end is the drive inertia
of the D-L model, the bottom end a lumped bit inertia with the bit-rock friction (plus the
wall friction of the last half sub-line) under the case's bit-rock law
(:mod:`drill_twin.physics.laws`); both are integrated against their sub-line's impedance
with the linear part exact and the bit's friction implicit, set-valued at rest
(:mod:`.wave_ends`, as the D-L model's ends), so any inertia, a massless bit included, takes
any step the shortest sub-line allows.

Layouts (all float64):

* state ``x``: ``W_RT, W_B, TH_RT, TH_B, STUCK, HEAD`` (as the D-L model), then one slide
  mode per line index ``j`` (``x[MODES + j]``: 0 stuck, +1/-1 sliding) for the node at the top
  of line ``j`` (``j = 1 .. n-1``; ``j = 0`` is the drive and unused); then the bit-rock
  law's own state, if it keeps any;
* parameters ``p``: the header ``J_MS .. C_STRING_TOP``, then blocks of ``n`` values each:
  ``B_I0``/``B_F`` (the arriving-wave delay ``D - 1 = i0 + f`` steps of each line), ``B_Z``
  (impedance), and per node ``j``: ``B_INV = 1/(Z_{j-1} + Z_j + c_n)``, ``B_TS``/``B_TC``
  (static / Coulomb wall torque), ``B_C`` (damping ``c_n``); then the law block at
  ``p[LAW_AT]`` (:func:`drill_twin.physics.laws.law_block`); and last the drive mode (a
  :mod:`~drill_twin.physics.drive` code, ``p[-1]``, the convention of every model);
* history ``hist[slot, column]``: a ring over time (row ``HEAD`` is the newest sample), column
  ``j`` the down-wave emitted at the top of line ``j``, column ``n + j`` the up-wave emitted
  at its bottom.
"""

from drill_twin.compiled import njit
import drill_twin.physics.laws as laws
from drill_twin.physics.drive import TABLE_TORQUE
from drill_twin.physics.models.ring import wrap as _wrap
from drill_twin.physics.models import wave_ends as ends
from drill_twin.physics.models.contract import StateLayout

# state vector layout (the first six as in the D-L model)
W_RT, W_B, TH_RT, TH_B, STUCK, HEAD = range(6)
MODES = 6
LAYOUT = StateLayout(table_speed_rad_s=W_RT, bit_speed_rad_s=W_B, table_angle_rad=TH_RT,
                     bit_angle_rad=TH_B, bit_stuck=STUCK)
# parameter header (LAW_AT: where the law block starts)
J_MS, J_B, C_TOP, C_BIT, LAW_AT, T_WS_BIT, T_WC_BIT, N_LINES, C_STRING_TOP = range(9)
N_HEADER = 9
# per-line / per-node blocks, each N_LINES long
B_I0, B_F, B_Z, B_INV, B_TS, B_TC, B_C = range(7)
N_BLOCKS = 7


@njit
def block(b, n_lines):
    """Offset in ``p`` of block ``b`` (``B_*``) for a string of ``n_lines`` sub-lines."""
    return N_HEADER + b * n_lines


@njit
def _arrival(hist, col, head, i0, f, extra):
    """Wave in ``col`` of age ``i0 + f + extra`` steps from the newest row (linear interp)."""
    m = hist.shape[0]
    j = _wrap(head - i0 - extra, m)
    if f == 0.0:            # a whole number of steps: most sub-lines
        return hist[j, col]
    return (1.0 - f) * hist[j, col] + f * hist[_wrap(j - 1, m), col]


@njit
def _node_speed(s, inv, t_static, t_coulomb, mode):
    """(w, new mode) of a massless node with wave difference ``s = d - u`` (exact)."""
    if t_static == 0.0:
        return s * inv, mode
    if mode != 0.0:
        w = (s - mode * t_coulomb) * inv
        if w * mode > 0.0:
            return w, mode
    if abs(s) <= t_static:
        return 0.0, 0.0
    mode = 1.0 if s > 0.0 else -1.0
    return (s - mode * t_coulomb) * inv, mode


@njit
def _drive_speed(p, drive_input, w_rt, a0, a1, z_top, dt_s):
    """The table speed at the end of the step. With the table torque as input, the drive
    inertia's J dw/dt = T_rt - (C + Z) w - a (a: the arriving up-wave), exact over the step
    (:func:`.wave_ends.drive_end`); with a prescribed table speed (``p[-1]``), the input
    itself. The down-wave the top emits, ``a1 + 2 Z w``, follows from whatever speed the top
    has.
    """
    if p[p.size - 1] != TABLE_TORQUE:
        return drive_input
    return ends.drive_end(drive_input, w_rt, a0, a1, p[J_MS], p[C_TOP] + z_top, dt_s)


@njit
def _bit_speed(p, x, b0, b1, z_bit, dt_s):
    """(bit speed at the end of the step, stuck): the bit's J dw/dt = b - (Z + C) w - F with
    the law's friction plus the wall's share at the bit, implicit at the step's end
    (:func:`.wave_ends.bit_end`; the law block at ``p[LAW_AT]``)."""
    return ends.bit_end(p, int(p[LAW_AT]), x, x[STUCK] != 0.0, x[W_B], b0, b1, p[J_B],
                        z_bit + p[C_BIT], p[T_WS_BIT], p[T_WC_BIT], dt_s)


@njit
def multi_section_step(x, hist, p, u, dt_s):
    """Advance the state ``x`` and the wave history ``hist`` in place by one step.

    ``u[0]``: the table torque T_rt [N m], or with a prescribed table speed (the drive mode,
    ``p[-1]``) the table speed at the end of the step [rad/s]."""
    drive_input = u[0]
    n = int(p[N_LINES])
    bi0, bf, bz = block(B_I0, n), block(B_F, n), block(B_Z, n)
    binv, bts, btc = block(B_INV, n), block(B_TS, n), block(B_TC, n)
    head = int(x[HEAD])
    new = _wrap(head + 1, hist.shape[0])
    last = n - 1
    # the ends first: stage 1 reads the oldest row, which this step overwrites
    i0, f = int(p[bi0]), p[bf]
    a0 = _arrival(hist, n, head, i0, f, 1)
    a1 = _arrival(hist, n, head, i0, f, 0)
    i0, f = int(p[bi0 + last]), p[bf + last]
    b0 = _arrival(hist, last, head, i0, f, 1)
    b1 = _arrival(hist, last, head, i0, f, 0)
    # interior nodes at t + dt, from waves that left their neighbours >= one step ago
    for j in range(1, n):
        d = _arrival(hist, j - 1, head, int(p[bi0 + j - 1]), p[bf + j - 1], 0)
        u = _arrival(hist, n + j, head, int(p[bi0 + j]), p[bf + j], 0)
        w, mode = _node_speed(d - u, p[binv + j], p[bts + j], p[btc + j], x[MODES + j])
        x[MODES + j] = mode
        hist[new, n + j - 1] = d - 2.0 * p[bz + j - 1] * w
        hist[new, j] = u + 2.0 * p[bz + j] * w
    # drive (top)
    z_top, z_bit = p[bz], p[bz + last]
    w_rt = x[W_RT]
    w_rt_n = _drive_speed(p, drive_input, w_rt, a0, a1, z_top, dt_s)
    # bit (bottom): against its line's impedance, the law's friction implicit
    o = int(p[LAW_AT])
    law = int(p[o])
    w_b = 0.0 if x[STUCK] != 0.0 else x[W_B]
    w_b_n, stuck = _bit_speed(p, x, b0, b1, z_bit, dt_s)
    x[TH_RT] += 0.5 * dt_s * (w_rt + w_rt_n)
    x[TH_B] += 0.5 * dt_s * (w_b + w_b_n)
    x[W_RT] = w_rt_n
    x[W_B] = w_b_n
    x[STUCK] = 1.0 if stuck else 0.0
    hist[new, 0] = a1 + 2.0 * z_top * w_rt_n
    hist[new, n + last] = b1 - 2.0 * z_bit * w_b_n
    x[HEAD] = new
    laws.advance(law, p, o, x, w_b_n, dt_s)


@njit
def multi_section_outputs(x, hist, p):
    """(surface pipe torque, torque on bit T_ab) [N m].

    The surface torque is what the string takes from the table, ``a + (Z + c_top) w_rt``
    (``c_top``: the string damping of the first half sub-line, lumped on the drive); the bit
    torque is what the string applies to the bit, ``b - (Z + C_bit) w_b``, with ``C_bit`` the
    bit's viscous damping ``C_eb`` plus the string damping of the last half sub-line (as
    ``T_ab`` is net of ``C_eb`` in the D-L model).
    """
    n = int(p[N_LINES])
    head = int(x[HEAD])
    bi0, bf, bz = block(B_I0, n), block(B_F, n), block(B_Z, n)
    a = _arrival(hist, n, head, int(p[bi0]), p[bf], 1)
    b = _arrival(hist, n - 1, head, int(p[bi0 + n - 1]), p[bf + n - 1], 1)
    return (p[bz] + p[C_STRING_TOP]) * x[W_RT] + a, b - (p[bz + n - 1] + p[C_BIT]) * x[W_B]
