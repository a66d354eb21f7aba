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
from functools import lru_cache

import numpy as np

import drill_twin.physics.laws as laws
from drill_twin.physics.models import multi_section_kernel as ms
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

    @property
    def n_lines(self) -> int:
        return len(self.length_m)

    def shortest(self) -> tuple[int, float]:
        """(line index, delay in steps) of the shortest sub-line."""
        j = int(np.argmin(self.delay_steps))
        return j, float(self.delay_steps[j])


def _steps_per_node(case, dt_s: float) -> int:
    return max(1, int(round(case.friction_node_spacing_m / (case.wave_speed_m_s * dt_s))))


def _count(delay: float, k: int) -> tuple[int, float]:
    """(sub-lines, delay of the last one) of a section of ``delay`` steps."""
    m = max(1, int(math.floor(delay / k + 0.5)))
    rest = delay - (m - 1) * k
    if rest < 1.0 and m > 1:
        m, rest = m - 1, rest + k
    return m, rest


def _split(delay: float, k: int) -> list[float]:
    m, rest = _count(delay, k)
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


def max_dt_s(case) -> float:
    """Largest step: every sub-line at least one step long (the shortest section's travel
    time bounds it), and half the inverse of the ends' fastest rates (the drive's and the
    bit's impedance and damping, the bit's with the bit-rock law's steepest negative slope;
    an end's share of the string damping is at most half its section's)."""
    friction_slope = laws.steepest_slope_nm_s_rad(case)
    top, bottom = case.sections[0], case.sections[-1]
    c = case.string_damping_nm_s_rad_m
    rates = [(case.drive_damping_nm_s_rad + top.impedance_nm_s_rad + 0.5 * c * top.length_m)
             / case.drive_inertia_kg_m2,
             (bottom.impedance_nm_s_rad + case.bha_damping_nm_s_rad + 0.5 * c * bottom.length_m
              + friction_slope) / case.bit_inertia_kg_m2]
    return min(0.5 / max(rates), min(s.wave_travel_time_s for s in case.sections))


_FRACTIONS = (np.arange(QUADRATURE_POINTS) + 0.5) / QUADRATURE_POINTS


@lru_cache(maxsize=16)
def _survey(well_path) -> tuple[np.ndarray, np.ndarray]:
    """The well path's stations as arrays (``np.interp`` would convert its tuples on every
    call; drilling ahead lays the string out once per control period)."""
    return (np.asarray(well_path.measured_depths_m, dtype=float),
            np.asarray(well_path.inclinations_deg, dtype=float))


def _wall_integral(case, top_m: np.ndarray, length_m: np.ndarray) -> np.ndarray:
    """integral of sin(inclination) dx over each [top, top + length] [m]: the midpoint rule,
    each row on its own (so any rows may be stacked into one call). The mean is
    ``add.reduce / n``, as ``ndarray.mean`` computes it, without its Python overhead."""
    if case.well_path.vertical:
        return np.zeros(len(top_m))
    x = top_m[:, None] + _FRACTIONS[None, :] * length_m[:, None]
    depths, inclinations = _survey(case.well_path)
    sines = np.sin(np.radians(np.interp(x, depths, inclinations)))
    return np.add.reduce(sines, axis=1) / QUADRATURE_POINTS * length_m


_WALL_ROWS: dict = {}        # well path -> {(top, length): wall integral of that stretch}
WALL_ROWS_KEPT = 1 << 15


def _wall_rows(case, top_m: np.ndarray, length_m: np.ndarray) -> np.ndarray:
    """:func:`_wall_integral` of each row, each stretch computed once per well path (and the
    same number as computing it anew: the rows are independent). Drilling ahead lays the
    string out once per control period, and all but its few moved sub-lines (the top
    section's tail and the sections below) keep their place, so most rows are known."""
    if case.well_path.vertical:
        return np.zeros(len(top_m))
    known = _WALL_ROWS.get(case.well_path)
    if known is None or len(known) > WALL_ROWS_KEPT:
        if known is None and len(_WALL_ROWS) >= 4:
            _WALL_ROWS.clear()
        known = _WALL_ROWS[case.well_path] = {}
    keys = list(zip(top_m.tolist(), length_m.tolist()))
    values = [known.get(key) for key in keys]
    missing = [i for i, v in enumerate(values) if v is None]
    if missing:
        fresh = _wall_integral(case, top_m[missing], length_m[missing])
        for i, v in zip(missing, fresh.tolist()):
            known[keys[i]] = values[i] = v
    return np.array(values)


def sub_lines(case, dt_s: float) -> SubLines:
    c = case.wave_speed_m_s
    k = _steps_per_node(case, dt_s)
    section, top, length, delay = [], [], [], []
    for i, s in enumerate(case.sections):
        at = s.top_depth_m
        for d in _split(s.length_m / (c * dt_s), k):
            section.append(i)
            top.append(at)
            length.append(d * c * dt_s)
            delay.append(d)
            at += d * c * dt_s
        length[-1] = s.bottom_depth_m - top[-1]   # no round-off drift down the string
    n = len(length)
    sec = np.array(section)
    z = np.array([s.impedance_nm_s_rad for s in case.sections])[sec]
    half = 0.5 * np.array(length)
    # each line's upper and lower half: damping c*l/2, wall integral with its own section
    damp = case.string_damping_nm_s_rad_m * half
    q_r = np.array([s.buoyed_weight_n_m * s.outer_radius_m for s in case.sections])[sec]
    top = np.array(top)
    # each line's upper and lower halves in one call (the rows are independent)
    wall = _wall_rows(case, np.concatenate((top, top + half)), np.concatenate((half, half)))
    upper, lower = wall[:n] * q_r, wall[n:] * q_r
    node_damp, node_wall = np.zeros(n), np.zeros(n)
    node_damp[1:] = damp[:-1] + damp[1:]
    node_wall[1:] = lower[:-1] + upper[1:]
    bit_wall = lower[-1]
    if n > 1:
        node_wall[1] += upper[0]
    else:
        bit_wall += upper[0]
    mu_s, mu_c = case.wall_static_friction_coefficient, case.wall_coulomb_friction_coefficient
    return SubLines(dt_s=dt_s, steps_per_node=k, section=sec, top_m=top,
                  length_m=np.array(length), delay_steps=np.array(delay), impedance=z,
                  node_damping=node_damp, node_static_nm=mu_s * node_wall,
                  node_coulomb_nm=mu_c * node_wall, top_damping=float(damp[0]),
                  bit_damping=float(damp[-1]), bit_static_nm=float(mu_s * bit_wall),
                  bit_coulomb_nm=float(mu_c * bit_wall))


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
    p[ms.C_TOP] = case.drive_damping_nm_s_rad + layout.top_damping
    p[ms.C_BIT] = case.bha_damping_nm_s_rad + layout.bit_damping
    p[ms.T_WS_BIT] = layout.bit_static_nm
    p[ms.T_WC_BIT] = layout.bit_coulomb_nm
    p[ms.N_LINES] = n
    p[ms.C_STRING_TOP] = layout.top_damping
    arriving = layout.delay_steps - 1.0       # arrival at t + dt, read from the row of t
    i0 = np.floor(arriving)
    z = layout.impedance
    inv = np.zeros(n)
    inv[1:] = 1.0 / (z[:-1] + z[1:] + layout.node_damping[1:])
    for b, values in ((ms.B_I0, i0), (ms.B_F, arriving - i0), (ms.B_Z, z), (ms.B_INV, inv),
                      (ms.B_TS, layout.node_static_nm), (ms.B_TC, layout.node_coulomb_nm),
                      (ms.B_C, layout.node_damping)):
        p[ms.block(b, n):ms.block(b, n) + n] = values
    return p


def history_rows(layout: SubLines) -> int:
    """Ring length that holds every sample up to age ``max D + 1``."""
    return int(math.floor(float(layout.delay_steps.max()))) + 2


def initial_state(layout: SubLines, case=None) -> tuple[np.ndarray, np.ndarray]:
    """At rest, untwisted, bit and every node stuck: zero waves everywhere (and the bit-rock
    law's own state of ``case``, if it keeps any, zero)."""
    x = np.zeros(ms.MODES + layout.n_lines + (0 if case is None else laws.state_size(case)))
    x[ms.STUCK] = 1.0
    return x, np.zeros((history_rows(layout), 2 * layout.n_lines))
