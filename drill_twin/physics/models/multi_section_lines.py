"""How the multi_section model cuts the string into sub-lines and nodes, and its packing.

:func:`sub_lines` gives the :class:`SubLines` of a case at a step.

With the node spacing ``h`` (``friction_node_spacing_m``) rounded to ``k = round(h / (c dt))``
whole steps of wave travel (at least one), a section of delay ``D = l / (c dt)`` steps gets
``m = round(D / k)`` sub-lines (at least one): ``m - 1`` of exactly ``k`` steps and, at its
bottom, one of the remaining ``D - (m - 1) k`` steps (between ``k/2`` and ``3k/2``, and at
least one step). Each node between two sub-lines carries half of each one's damping and wall
friction; the drive takes the damping of the first half sub-line, the bit the damping and
the wall friction of the last one. The wall friction of the first half sub-line goes to the
first node below it (the surface hole is vertical in practice, where it is zero).

Wall friction of a stretch of section ``s`` (soft string): the normal force per
metre is the buoyed weight per metre times ``sin(inclination)``, the torque acts at the
section's outer radius, so ``T = mu q_s r_s integral of sin(inclination) dx`` with ``mu`` the
static or the Coulomb coefficient (the integral by a 16-point midpoint rule per stretch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drill_twin.compiled import njit
import drill_twin.physics.laws as laws
from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models import wave_ends as ends
from drill_twin.physics.drive import TABLE_TORQUE

QUADRATURE_POINTS = 16


@dataclass(frozen=True)
class SubLines:
    """The sub-lines (index j, surface first) and nodes (at the top of line j, j >= 1)."""

    dt_s: float
    steps_per_node: int             # k
    section: np.ndarray             # section index of each line
    top_m: np.ndarray               # measured depth of each line's top
    length_m: np.ndarray
    delay_steps: np.ndarray         # D_j = length / (c dt)
    impedance: np.ndarray           # Z_j [N m s/rad]
    node_damping: np.ndarray        # c_n of the node at the top of line j (index 0 unused)
    node_static_nm: np.ndarray
    node_coulomb_nm: np.ndarray
    top_damping: float              # string damping lumped on the drive
    bit_damping: float              # ... and on the bit
    bit_static_nm: float            # wall friction of the last half sub-line, at the bit
    bit_coulomb_nm: float
    sections: np.ndarray            # the section_table() it was laid out from

    @property
    def n_lines(self) -> int:
        return len(self.length_m)

    def shortest(self) -> tuple[int, float]:
        """(line index, delay in steps) of the shortest sub-line."""
        j = int(np.argmin(self.delay_steps))
        return j, float(self.delay_steps[j])


def _steps_per_node(case, dt_s: float) -> int:
    return max(1, int(round(case.friction_node_spacing_m / (case.wave_speed_m_s * dt_s))))


@njit
def _count(delay: float, k: int) -> tuple[int, float]:
    """(sub-lines, delay of the last one) of a section of ``delay`` steps."""
    m = max(1, int(math.floor(delay / k + 0.5)))
    rest = delay - (m - 1) * k
    if rest < 1.0 and m > 1:
        m, rest = m - 1, rest + k
    return m, rest


def split_delays(delay: float, k: int) -> list[float]:
    """The delays [steps] of the sub-lines of a section of ``delay`` steps (``k`` steps per
    node), by the rule of :func:`_count` (the axial grid's lines follow it too)."""
    m, rest = _count(float(delay), int(k))
    return [float(k)] * (m - 1) + [rest]


def history_bytes(case, dt_s: float) -> float:
    """Bytes of the wave history, state and parameters at ``dt_s``, without building the
    layout (a float, so the memory budget can refuse an absurd size first)."""
    steps = [s.length_m / (case.wave_speed_m_s * dt_s) for s in case.sections]
    if not all(math.isfinite(d) for d in steps):
        return math.inf
    k = _steps_per_node(case, dt_s)
    lines, longest = 0, 0.0
    for d in steps:
        m, rest = _count(d, k)
        lines += m
        longest = max(longest, rest, float(k) if m > 1 else 0.0)
    rows = math.floor(longest) + 2
    return 8.0 * (rows * 2 * lines + (ms.MODES + lines) + ms.N_HEADER + ms.N_BLOCKS * lines
                  + laws.block_size(case) + 1)


def bit_damping_nm_s_rad(case) -> float:
    """The bit's impedance plus damping as the step limit counts it: the bottom section's
    impedance and ``C_eb`` (its share of the string damping, which depends on the step, left
    out: the limit is the stricter for it)."""
    return case.sections[-1].impedance_nm_s_rad + case.bha_damping_nm_s_rad


def max_dt_s(case) -> float:
    """Largest step: every sub-line at least one step long (the shortest section's travel
    time bounds it), and the bit's implicit equation with one root
    (:func:`~.wave_ends.bit_max_dt_s`: no bound unless the bit-rock law's steepest negative
    slope exceeds the bit's impedance plus damping). The ends are integrated against the
    line impedance (:mod:`.wave_ends`): a small inertia sets no limit."""
    return min(min(s.wave_travel_time_s for s in case.sections),
               ends.bit_max_dt_s(case.bit_inertia_kg_m2, bit_damping_nm_s_rad(case),
                                 laws.steepest_slope_nm_s_rad(case)))


_FRACTIONS = (np.arange(QUADRATURE_POINTS) + 0.5) / QUADRATURE_POINTS


_SURVEY: tuple = (None, None)    # the last well path and its stations as arrays


def _survey(well_path) -> tuple[np.ndarray, np.ndarray]:
    """The well path's stations as arrays (drilling ahead lays the string out once per
    control period, and its cases share one well path object). One tuple, read and replaced
    whole: safe across threads."""
    global _SURVEY
    last = _SURVEY
    if last[0] is not well_path:
        last = _SURVEY = (well_path, (np.asarray(well_path.measured_depths_m, dtype=float),
                                      np.asarray(well_path.inclinations_deg, dtype=float)))
    return last[1]


@njit
def _midpoint_sines(depths, inclinations, fractions, top, length):
    """integral of sin(inclination) dx over [top, top + length] [m] by the midpoint rule at
    ``fractions`` of the stretch (the inclination interpolated linearly between the survey
    stations, held beyond them). Its sixteen sines are summed as numpy sums sixteen values
    (eight running sums folded pairwise), so that this equals the numpy expression
    ``np.add.reduce(np.sin(np.radians(np.interp(x, depths, inclinations)))) / 16 * length``
    bit for bit (``test/test_physics_wall_integral.py``)."""
    x = np.empty(QUADRATURE_POINTS)
    for q in range(QUADRATURE_POINTS):
        x[q] = top + fractions[q] * length
    sines = np.sin(np.radians(np.interp(x, depths, inclinations)))
    r = np.empty(8)
    for q in range(8):
        r[q] = sines[q] + sines[q + 8]
    total = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    return total / QUADRATURE_POINTS * length


@njit
def _fresh_wall(depths, inclinations, fractions, top, length, last_top, last_length,
                last_wall, out):
    """``out``: the wall integral of each row (:func:`_midpoint_sines`); a row whose top and
    length equal the same row of the last layout's (``last_*``, empty: none) keeps its
    value, the same number as computing it anew (the rows are independent)."""
    same_size = last_top.size == top.size
    for r in range(top.size):
        if same_size and last_top[r] == top[r] and last_length[r] == length[r]:
            out[r] = last_wall[r]
        else:
            out[r] = _midpoint_sines(depths, inclinations, fractions, top[r], length[r])


_LAST_WALL: dict = {}        # well path -> (tops, lengths, integrals) of its last layout
_NONE = np.empty(0)


def _wall_rows(case, top_m: np.ndarray, length_m: np.ndarray) -> np.ndarray:
    """integral of sin(inclination) dx over each row's [top, top + length] (one compiled
    pass, :func:`_fresh_wall`): drilling ahead lays the string out once per control period,
    and all but its few moved sub-lines (the top section's tail and the sections below) keep
    the place they had in the well path's last layout, so only those are integrated. The
    arrays are kept: the caller must not change them."""
    if case.well_path.vertical:
        return np.zeros(len(top_m))
    last = _LAST_WALL.get(case.well_path)
    depths, inclinations = _survey(case.well_path)
    wall = np.empty(top_m.size)
    _fresh_wall(depths, inclinations, _FRACTIONS, top_m, length_m,
                *(last if last is not None else (_NONE, _NONE, _NONE)), wall)
    if last is None and len(_LAST_WALL) >= 4:
        _LAST_WALL.clear()
    _LAST_WALL[case.well_path] = (top_m, length_m, wall)
    return wall


@njit
def _lines(sec_top, sec_length, sec_bottom, c, dt_s, k):
    """(section, top, length, delay) of every sub-line and the (top, length) of each one's
    upper then lower half (the wall integral's rows), by the module's rule."""
    n = 0
    for i in range(sec_top.size):
        n += _count(sec_length[i] / (c * dt_s), k)[0]
    section, top = np.empty(n, np.int64), np.empty(n)
    length, delay = np.empty(n), np.empty(n)
    j = 0
    for i in range(sec_top.size):
        m, rest = _count(sec_length[i] / (c * dt_s), k)
        at = sec_top[i]
        for q in range(m):
            d = float(k) if q < m - 1 else rest
            section[j], top[j], length[j], delay[j] = i, at, d * c * dt_s, d
            at += d * c * dt_s
            j += 1
        length[j - 1] = sec_bottom[i] - top[j - 1]   # no round-off drift down the string
    wall_top, wall_length = np.empty(2 * n), np.empty(2 * n)
    for j in range(n):
        half = 0.5 * length[j]
        wall_top[j], wall_top[n + j] = top[j], top[j] + half
        wall_length[j] = wall_length[n + j] = half
    return section, top, length, delay, wall_top, wall_length


@njit
def _nodes(section, length, wall, z_of, q_r_of, c_string, mu_s, mu_c):
    """Each line's impedance, each node's damping and wall friction, and the ends' shares
    (``wall``: the upper halves' integrals, then the lower halves')."""
    n = length.size
    z, node_damp = np.empty(n), np.zeros(n)
    node_static, node_coulomb = np.empty(n), np.empty(n)
    for j in range(n):
        z[j] = z_of[section[j]]
        wall_j = 0.0
        if j > 0:
            node_damp[j] = c_string * (0.5 * length[j - 1]) + c_string * (0.5 * length[j])
            wall_j = wall[n + j - 1] * q_r_of[section[j - 1]] + wall[j] * q_r_of[section[j]]
            if j == 1:
                wall_j += wall[0] * q_r_of[section[0]]
        node_static[j], node_coulomb[j] = mu_s * wall_j, mu_c * wall_j
    bit_wall = wall[2 * n - 1] * q_r_of[section[n - 1]]
    if n == 1:
        bit_wall += wall[0] * q_r_of[section[0]]
    return (z, node_damp, node_static, node_coulomb, c_string * (0.5 * length[0]),
            c_string * (0.5 * length[n - 1]), mu_s * bit_wall, mu_c * bit_wall)


def section_table(case) -> np.ndarray:
    """Per section (rows, surface first): top, length, bottom [m], impedance [N m s/rad],
    buoyed weight per metre times outer radius [N]: what the layout reads of the sections."""
    return np.array([(s.top_depth_m, s.length_m, s.bottom_depth_m, s.impedance_nm_s_rad,
                      s.buoyed_weight_n_m * s.outer_radius_m) for s in case.sections])


def sub_lines(case, dt_s: float) -> SubLines:
    return lay_out(case, dt_s, section_table(case))


def lay_out(case, dt_s: float, per: np.ndarray) -> SubLines:
    """The sub-lines of ``case`` from its :func:`section_table` ``per``."""
    k = _steps_per_node(case, dt_s)
    section, top, length, delay, wall_top, wall_length = _lines(
        per[:, 0], per[:, 1], per[:, 2], case.wave_speed_m_s, dt_s, k)
    # each line's upper and lower half: damping c*l/2, wall integral with its own section
    z, node_damp, node_static, node_coulomb, top_damp, bit_damp, bit_static, bit_coulomb = \
        _nodes(section, length, _wall_rows(case, wall_top, wall_length), per[:, 3],
               per[:, 4], case.string_damping_nm_s_rad_m, case.wall_static_friction_coefficient,
               case.wall_coulomb_friction_coefficient)
    return SubLines(dt_s=dt_s, steps_per_node=k, section=section, top_m=top, length_m=length,
                    delay_steps=delay, impedance=z, node_damping=node_damp,
                    node_static_nm=node_static, node_coulomb_nm=node_coulomb,
                    top_damping=float(top_damp), bit_damping=float(bit_damp),
                    bit_static_nm=float(bit_static), bit_coulomb_nm=float(bit_coulomb),
                    sections=per)


def pack_parameters(case, layout: SubLines, drive: float = TABLE_TORQUE) -> np.ndarray:
    """The kernel's parameter vector (layout in :mod:`drill_twin.physics.models.multi_section_kernel`);
    ``drive``: a :mod:`~drill_twin.physics.drive` code, kept in the last slot."""
    n = layout.n_lines
    law = laws.law_block(case, ms.MODES + n, ms.LAYOUT)
    at = ms.N_HEADER + ms.N_BLOCKS * n
    p = np.zeros(at + law.size + 1)
    p[-1] = drive
    p[at:at + law.size] = law
    p[ms.LAW_AT] = at
    p[ms.J_MS] = case.drive_inertia_kg_m2
    p[ms.J_B] = case.bit_inertia_kg_m2
    pack_layout(p, case, layout)
    return p


def pack_layout(p: np.ndarray, case, layout: SubLines) -> None:
    """Write into ``p`` every slot that depends on the sub-lines: the ends' damping and wall
    friction, the line count, the per-line blocks (the rest of ``p`` is the case's alone)."""
    n = layout.n_lines
    p[ms.C_TOP] = case.drive_damping_nm_s_rad + layout.top_damping
    p[ms.C_BIT] = case.bha_damping_nm_s_rad + layout.bit_damping
    p[ms.T_WS_BIT] = layout.bit_static_nm
    p[ms.T_WC_BIT] = layout.bit_coulomb_nm
    p[ms.N_LINES] = n
    p[ms.C_STRING_TOP] = layout.top_damping
    _pack_blocks(p, ms.block(ms.B_I0, n), ms.block(ms.B_F, n), ms.block(ms.B_Z, n),
                 ms.block(ms.B_INV, n), ms.block(ms.B_TS, n), ms.block(ms.B_TC, n),
                 ms.block(ms.B_C, n), layout.delay_steps, layout.impedance,
                 layout.node_damping, layout.node_static_nm, layout.node_coulomb_nm)


@njit
def _pack_blocks(p, at_i0, at_f, at_z, at_inv, at_ts, at_tc, at_c, delay, z, damping, static,
                 coulomb):
    """The per-line blocks: the arrival's whole and fractional rows (arrival at t + dt, read
    from the row of t), the impedance, the node's inverse admittance, its wall friction and
    damping."""
    for j in range(delay.size):
        arriving = delay[j] - 1.0
        i0 = np.floor(arriving)
        p[at_i0 + j], p[at_f + j], p[at_z + j] = i0, arriving - i0, z[j]
        p[at_inv + j] = 0.0 if j == 0 else 1.0 / (z[j - 1] + z[j] + damping[j])
        p[at_ts + j], p[at_tc + j], p[at_c + j] = static[j], coulomb[j], damping[j]


def history_rows(layout: SubLines) -> int:
    """Ring length that holds every sample up to age ``max D + 1``."""
    return int(math.floor(float(layout.delay_steps.max()))) + 2


def initial_state(layout: SubLines, case=None) -> tuple[np.ndarray, np.ndarray]:
    """At rest, untwisted, bit and every node stuck: zero waves everywhere (and the bit-rock
    law's own state of ``case``, if it keeps any, zero)."""
    x = np.zeros(ms.MODES + layout.n_lines + (0 if case is None else laws.state_size(case)))
    x[ms.STUCK] = 1.0
    return x, np.zeros((history_rows(layout), 2 * layout.n_lines))
