"""The axial waveguide of the multi_section model: its sub-lines, nodes and packing.

The axial waves run in every section at ``c_a = sqrt(E / rho)`` with impedance
``Z_a = A sqrt(E rho)`` (A the steel's cross-section), in sub-lines joined by massless nodes
exactly as the torsional ones (:mod:`.multi_section_lines`), on a grid of their own: with
``k_a = round(h / (c_a dt))`` whole axial steps per node (``h`` the node spacing, at least one
step), each section gets ``m - 1`` sub-lines of ``k_a`` steps and one remainder. Without
axial string damping the nodes would carry only weight, which a linear string carries the
same wherever it is lumped (the bit, the hook load and every wave's motion are unchanged):
each section is then one sub-line (:func:`axial_steps_per_node`). The axial wave
is faster than the torsional one (by sqrt(E/G), 1.61 for steel), so the torsional grid would
give axial sub-lines shorter than a step; the axial grid of its own keeps every axial
sub-line at least one step long and whole-step (exact) except one per section. Each node
carries half of each neighbour's axial damping (``string_axial_damping_n_s_m2`` per metre)
and buoyed weight along the hole (``q cos(inclination)``, ``q`` the section's buoyed weight
per metre); the top (the hook) takes the first half sub-line's, the bit the last one's plus
its own buoyed weight.

The packing: :func:`pack` appends the axial block (``AX_*``, then ``NA``-long blocks
``BA_*``) after the law block of the torsional parameter vector, before its drive code.
The state appends ``N_AX_STATE`` slots (``S_*``) after the law's, then the bottom-hole
surface, a ring of ``SURFACE_NODES + 4`` values (at ``AX_SURF``). The history appends
``2 NA`` columns of axial waves (column ``COL + j`` the down-wave emitted at the top of
axial line ``j``, ``COL + NA + j`` the up-wave at its bottom).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import drill_twin.physics.laws as laws
from drill_twin.physics.laws import rgd
from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models.multi_section_lines import (_count, history_rows, split_delays,
                                                           pack_parameters)

GRAVITY_M_S2 = 9.80665
QUADRATURE_POINTS = 16
SURFACE_NODES = 512             # nodes of the bottom-hole surface over one blade passage
# the axial block's scalars (offsets from its start)
(AX_NA, AX_V0, AX_KH, AX_C_TOP, AX_G_TOP, AX_M_BIT, AX_C_BIT, AX_G_BIT, AX_NB, AX_NODES,
 AX_XA, AX_COL, AX_SURF, AX_SURF_R, AX_CUT, AX_WALL, AX_MU_S, AX_MU_C, AX_NODE_X) = range(19)
N_AX_HEADER = 19
# ... then blocks of NA values each (BA_N, BA_R: the wall's normal force [N] and contact
# radius [m] at each node, with the wall coupling on)
BA_I0, BA_F, BA_Z, BA_INV, BA_G, BA_N, BA_R = range(7)
N_AX_BLOCKS = 7
N_NODE_STATE = 3        # per node with the wall coupling on: stuck flag, slip direction (2)
# the axial state (offsets from S at p[AX_XA])
(S_V, S_U, S_EL, S_VTOP, S_TH_MAX, S_S_MAX, S_N_MAX, S_D, S_WF, S_V_PREV, S_U_PREV, S_WOB,
 S_HOOK, S_EL_PREV) = range(14)
N_AX_STATE = 14


def axial_on(case) -> bool:
    return getattr(case, "axial_dynamics", 0.0) != 0.0


def axial_wave_speed_m_s(case) -> float:
    return math.sqrt(case.youngs_modulus_pa / case.density_kg_m3)


def _area_m2(section) -> float:
    return math.pi / 4.0 * (section.outer_diameter_m ** 2 - section.inner_diameter_m ** 2)


@dataclass(frozen=True)
class AxialLines:
    """The axial sub-lines (index j, surface first) and nodes (at the top of line j >= 1)."""

    dt_s: float
    steps_per_node: int
    section: np.ndarray
    top_m: np.ndarray
    length_m: np.ndarray
    delay_steps: np.ndarray
    impedance: np.ndarray           # Z_a = A sqrt(E rho) [N s/m]
    node_damping: np.ndarray        # [N s/m] (index 0 unused)
    node_weight: np.ndarray         # buoyed weight along the hole [N] (index 0 unused)
    top_damping: float
    top_weight: float
    bit_damping: float
    bit_weight: float               # the last half sub-line's and the bit's own [N]
    node_normal: np.ndarray = None  # wall normal force at each node [N] (wall coupling)
    node_radius: np.ndarray = None  # ... and its contact radius [m]

    @property
    def wall(self) -> bool:
        """True when the axial nodes are the torsional ones, coupled by the wall friction."""
        return self.node_normal is not None

    @property
    def n_lines(self) -> int:
        return len(self.length_m)

    def total_weight_n(self) -> float:
        return float(self.top_weight + self.node_weight[1:].sum() + self.bit_weight)

    def total_damping_n_s_m(self) -> float:
        return float(self.top_damping + self.node_damping[1:].sum() + self.bit_damping)


def _cos_integral(case, top_m: np.ndarray, length_m: np.ndarray) -> np.ndarray:
    """integral of cos(inclination) dx over each [top, top + length] [m]."""
    if case.well_path.vertical:
        return np.asarray(length_m, dtype=float).copy()
    frac = (np.arange(QUADRATURE_POINTS) + 0.5) / QUADRATURE_POINTS
    x = top_m[:, None] + frac[None, :] * length_m[:, None]
    return np.cos(case.well_path.inclination_rad(x)).mean(axis=1) * length_m


def has_wall_friction(case) -> bool:
    return not case.well_path.vertical and (case.wall_static_friction_coefficient > 0.0
                                            or case.wall_coulomb_friction_coefficient > 0.0)


def axial_steps_per_node(case, dt_s: float) -> int:
    """Whole axial steps per sub-line: the node spacing's, or with no axial string damping
    (nothing to distribute: the nodes would carry only weight, a constant load that a linear
    string carries the same wherever it sits) whole sections, one sub-line each."""
    c = axial_wave_speed_m_s(case)
    if case.string_axial_damping_n_s_m2 == 0.0:
        longest = max(s.length_m for s in case.sections) / (c * dt_s)
        return max(1, int(math.ceil(longest)) + 1) if math.isfinite(longest) else 1
    return max(1, int(round(case.friction_node_spacing_m / (c * dt_s))))


def _sin_integral(case, top_m, length_m):
    frac = (np.arange(QUADRATURE_POINTS) + 0.5) / QUADRATURE_POINTS
    x = top_m[:, None] + frac[None, :] * length_m[:, None]
    return np.sin(case.well_path.inclination_rad(x)).mean(axis=1) * length_m


def wall_lines(case, tl) -> AxialLines:
    """The axial sub-lines on the torsional ones (the wall couples them at every node): the
    same nodes, fractional axial delays. The wall contact of the last half sub-line goes to
    the node above the bit (one combined slip at every contact; the bit's own wall share is
    then zero), the first half sub-line's to the first node, as the torsional layout does."""
    from drill_twin.case.errors import CaseError

    c = axial_wave_speed_m_s(case)
    delay = tl.length_m / (c * tl.dt_s)
    n = tl.n_lines
    if delay.min() < 1.0 or n < 2:
        raise CaseError(f"{case.case_name}: axial_dynamics 1.0 with wall friction needs every "
                        "sub-line at least one axial step long and at least one node: raise "
                        f"friction_node_spacing_m (now {case.friction_node_spacing_m:g} m) or "
                        "lower dt_s")
    sec, top, half = tl.section, tl.top_m, 0.5 * tl.length_m
    rho = case.density_kg_m3
    area = np.array([_area_m2(s) for s in case.sections])[sec]
    q = np.array([s.buoyed_weight_n_m for s in case.sections])[sec]
    radius = np.array([s.outer_radius_m for s in case.sections])[sec]
    upper, lower = _cos_integral(case, top, half) * q, _cos_integral(case, top + half, half) * q
    n_up, n_low = _sin_integral(case, top, half) * q, _sin_integral(case, top + half, half) * q
    damp = case.string_axial_damping_n_s_m2 * half
    node_damp, node_weight = np.zeros(n), np.zeros(n)
    node_damp[1:] = damp[:-1] + damp[1:]
    node_weight[1:] = lower[:-1] + upper[1:]
    normal, moment = np.zeros(n), np.zeros(n)
    normal[1:] = n_low[:-1] + n_up[1:]
    moment[1:] = n_low[:-1] * radius[:-1] + n_up[1:] * radius[1:]
    normal[1] += n_up[0]
    moment[1] += n_up[0] * radius[0]
    normal[-1] += n_low[-1]
    moment[-1] += n_low[-1] * radius[-1]
    r = np.divide(moment, normal, out=radius.copy(), where=normal > 0.0)
    bit_own = case.bit_mass_kg * GRAVITY_M_S2 * (1.0 - case.mud_density_kg_m3 / rho)
    return AxialLines(dt_s=tl.dt_s, steps_per_node=tl.steps_per_node, section=sec, top_m=top,
                      length_m=tl.length_m.copy(), delay_steps=delay,
                      impedance=area * math.sqrt(case.youngs_modulus_pa * rho),
                      node_damping=node_damp, node_weight=node_weight,
                      top_damping=float(damp[0]), top_weight=float(upper[0]),
                      bit_damping=float(damp[-1]), bit_weight=float(lower[-1] + bit_own),
                      node_normal=normal, node_radius=r)


def axial_lines(case, dt_s: float, tl=None) -> AxialLines:
    if has_wall_friction(case):
        if tl is None:
            from drill_twin.physics.models.multi_section_lines import sub_lines
            tl = sub_lines(case, dt_s)
        return wall_lines(case, tl)
    c = axial_wave_speed_m_s(case)
    k = axial_steps_per_node(case, dt_s)
    section, top, length, delay = [], [], [], []
    for i, s in enumerate(case.sections):
        at = s.top_depth_m
        for d in split_delays(s.length_m / (c * dt_s), k):
            section.append(i)
            top.append(at)
            length.append(d * c * dt_s)
            delay.append(d)
            at += d * c * dt_s
        length[-1] = s.bottom_depth_m - top[-1]
    sec = np.array(section)
    top, half = np.array(top), 0.5 * np.array(length)
    rho = case.density_kg_m3
    area = np.array([_area_m2(s) for s in case.sections])[sec]
    z = area * math.sqrt(case.youngs_modulus_pa * rho)
    q = np.array([s.buoyed_weight_n_m for s in case.sections])[sec]
    upper, lower = _cos_integral(case, top, half) * q, _cos_integral(case, top + half, half) * q
    damp = case.string_axial_damping_n_s_m2 * half
    n = len(length)
    node_damp, node_weight = np.zeros(n), np.zeros(n)
    node_damp[1:] = damp[:-1] + damp[1:]
    node_weight[1:] = lower[:-1] + upper[1:]
    bit_own = case.bit_mass_kg * GRAVITY_M_S2 * (1.0 - case.mud_density_kg_m3 / rho)
    return AxialLines(dt_s=dt_s, steps_per_node=k, section=sec, top_m=top,
                      length_m=np.array(length), delay_steps=np.array(delay), impedance=z,
                      node_damping=node_damp, node_weight=node_weight,
                      top_damping=float(damp[0]), top_weight=float(upper[0]),
                      bit_damping=float(damp[-1]), bit_weight=float(lower[-1] + bit_own))


def axial_rows(ax: AxialLines) -> int:
    return int(math.floor(float(ax.delay_steps.max()))) + 2


def history_shape(tl, ax: AxialLines) -> tuple[int, int, int]:
    """(rows, axial wave column, columns) of the joint history."""
    rows = max(history_rows(tl), axial_rows(ax))
    return rows, 2 * tl.n_lines, 2 * tl.n_lines + 2 * ax.n_lines


def axial_history_bytes(case, dt_s: float) -> float:
    """Bytes the axial side adds (waves, surface, state, parameters), without building it."""
    c = axial_wave_speed_m_s(case)
    k = axial_steps_per_node(case, dt_s)
    if has_wall_friction(case):     # the torsional nodes: at most as many lines, shorter
        k = max(1, int(round(case.friction_node_spacing_m
                             / (case.wave_speed_m_s * dt_s))))
    lines, longest = 0, 0.0
    for s in case.sections:
        d = s.length_m / (c * dt_s)
        if not math.isfinite(d):
            return math.inf
        m, rest = _count(d, k)
        lines += m
        longest = max(longest, rest, float(k) if m > 1 else 0.0)
    rows = math.floor(longest) + 2
    return 8.0 * (rows * 2 * lines + SURFACE_NODES + 4 + N_AX_STATE + N_NODE_STATE * lines
                  + N_AX_HEADER + N_AX_BLOCKS * lines)


def law_layout(n_torsional: int):
    """The StateLayout the law block is built with: the bit's axial speed and depth where
    the axial state keeps them (so the rgd law reads its depth of cut from the state)."""
    xa = ms.MODES + n_torsional + rgd.N_STATE
    return ms.LAYOUT._replace(bit_axial_speed_m_s=xa + S_V, bit_depth_m=xa + S_U)


def pack(case, tl, ax: AxialLines, drive: float) -> np.ndarray:
    """The torsional parameter vector (its law block built with the axial layout), the axial
    block, the drive code last."""
    if laws.law_of(case).NAME != rgd.NAME:
        raise ValueError("axial_dynamics 1.0 needs bit_rock_law: rgd (the weight on bit then "
                         f"comes from the cutting law), got {laws.law_of(case).NAME}")
    if case.bit_blade_count != round(case.bit_blade_count) or case.bit_blade_count < 1:
        raise ValueError(f"bit_blade_count must be a whole number >= 1, got "
                         f"{case.bit_blade_count}")
    n, na = tl.n_lines, ax.n_lines
    pt = pack_parameters(_axial_off(case), tl, drive)
    at = int(pt[ms.LAW_AT])
    law = laws.law_block(case, ms.MODES + n, law_layout(n))
    pt[at:at + law.size] = law
    rows, col, _ = history_shape(tl, ax)
    head = np.zeros(N_AX_HEADER)
    head[AX_NA] = na
    head[AX_V0] = case.block_speed_m_s
    head[AX_KH] = case.hook_stiffness_n_m
    head[AX_C_TOP], head[AX_G_TOP] = ax.top_damping, ax.top_weight
    head[AX_M_BIT], head[AX_C_BIT], head[AX_G_BIT] = case.bit_mass_kg, ax.bit_damping, \
        ax.bit_weight
    head[AX_NB], head[AX_NODES] = case.bit_blade_count, SURFACE_NODES
    head[AX_XA] = ms.MODES + n + rgd.N_STATE
    head[AX_COL], head[AX_SURF_R] = col, SURFACE_NODES + 4
    head[AX_SURF] = head[AX_XA] + N_AX_STATE
    head[AX_CUT] = case.bit_radius_m * case.rgd_force_ratio * case.rgd_intrinsic_specific_energy_pa
    head[AX_NODE_X] = head[AX_SURF] + SURFACE_NODES + 4
    if ax.wall:
        head[AX_WALL] = 1.0
        head[AX_MU_S] = case.wall_static_friction_coefficient
        head[AX_MU_C] = case.wall_coulomb_friction_coefficient
        pt[ms.T_WS_BIT] = pt[ms.T_WC_BIT] = 0.0      # the bit's wall share is on the node above
    arriving = ax.delay_steps - 1.0
    i0 = np.floor(arriving)
    z = ax.impedance
    inv = np.zeros(na)
    inv[1:] = 1.0 / (z[:-1] + z[1:] + ax.node_damping[1:])
    blocks = np.zeros(N_AX_BLOCKS * na)
    for b, values in ((BA_I0, i0), (BA_F, arriving - i0), (BA_Z, z), (BA_INV, inv),
                      (BA_G, ax.node_weight),
                      (BA_N, ax.node_normal if ax.wall else np.zeros(na)),
                      (BA_R, ax.node_radius if ax.wall else np.zeros(na))):
        blocks[b * na:(b + 1) * na] = values
    return np.concatenate([pt[:-1], head, blocks, pt[-1:]])


def _axial_off(case):
    """``case`` with ``axial_dynamics`` 0.0, without re-validating it (a copy of a valid
    case with a valid value of one key; drilling ahead packs a case every period)."""
    off = object.__new__(type(case))
    off.__dict__.update(case.__dict__)
    off.__dict__["axial_dynamics"] = 0.0
    return off


def axial_block_at(p: np.ndarray) -> int:
    """Where the axial block starts in ``p`` (right after the law block)."""
    return int(p[ms.LAW_AT]) + laws.LAW_SLOTS + rgd.N_PARAMS


def initial(case, tl, ax: AxialLines, p: np.ndarray):
    """At rest, untwisted, every node stuck, the bit just touching a flat bottom with no
    weight on it: the string hangs from the hook (each axial sub-line carries the buoyed
    weight below it as tension), the hook stretched by the whole buoyed weight."""
    rows, col, cols = history_shape(tl, ax)
    n, na = tl.n_lines, ax.n_lines
    xa = ms.MODES + n + rgd.N_STATE
    x = np.zeros(xa + N_AX_STATE + SURFACE_NODES + 4 + (N_NODE_STATE * na if ax.wall else 0))
    x[ms.STUCK] = 1.0
    hist = np.zeros((rows, cols))
    below = np.concatenate([np.cumsum(ax.node_weight[1:][::-1])[::-1], [0.0]]) + ax.bit_weight
    force = -below                          # compression positive: the lines hang in tension
    hist[:, col:col + na] = force
    hist[:, col + na:col + 2 * na] = force
    if ax.wall:                     # every wall node stuck
        x[int(p[axial_block_at(p) + AX_NODE_X]) + N_NODE_STATE * np.arange(na)] = 1.0
    hook = ax.total_weight_n()
    x[xa + S_HOOK] = hook
    if case.hook_stiffness_n_m > 0.0:
        x[xa + S_EL] = x[xa + S_EL_PREV] = hook / case.hook_stiffness_n_m
    return x, hist


def steady(case, tl, ax: AxialLines, p: np.ndarray, x: np.ndarray, hist: np.ndarray,
           speed: float):
    """The axial side of steady drilling at the block speed and the bit speed ``speed`` (the
    torsional side already in ``x``, ``hist``): every axial line moving at V_0, each carrying
    the weight on bit less the weight and damping below it, the bottom a helix of pitch
    2 pi V_0 / speed."""
    q = axial_block_at(p)
    xa, col, na = int(p[q + AX_XA]), int(p[q + AX_COL]), ax.n_lines
    v0 = case.block_speed_m_s
    if speed <= 0.0 or v0 <= 0.0:
        return x, hist
    d = 2.0 * math.pi * v0 / speed
    wf = rgd.contact_limit_n(case)
    wob = rgd.weight_on_bit_n(case, d, wf)
    drag = np.zeros(na)
    if ax.wall:                     # every node sliding along (V_0, r Omega)
        slip = np.hypot(v0, ax.node_radius * speed)
        drag = case.wall_coulomb_friction_coefficient * ax.node_normal * v0 / slip
        k = int(p[q + AX_NODE_X]) + N_NODE_STATE * np.arange(na)
        x[k], x[k + 1], x[k + 2] = 0.0, v0 / slip, ax.node_radius * speed / slip
    force = np.empty(na)
    force[-1] = wob - ax.bit_weight + ax.bit_damping * v0
    for j in range(na - 1, 0, -1):
        force[j - 1] = force[j] - ax.node_weight[j] + ax.node_damping[j] * v0 + drag[j]
    hist[:, col:col + na] = force + ax.impedance * v0
    hist[:, col + na:col + 2 * na] = force - ax.impedance * v0
    hook = ax.top_weight - ax.top_damping * v0 - force[0]
    r, surf = int(p[q + AX_SURF_R]), int(p[q + AX_SURF])
    dth = 2.0 * math.pi / p[q + AX_NB] / p[q + AX_NODES]
    for j in range(-r + 1, 1):
        x[surf + j % r] = v0 * j * dth / speed
    x[xa + S_V] = x[xa + S_V_PREV] = x[xa + S_VTOP] = v0
    x[xa + S_U_PREV] = -v0 * tl.dt_s
    x[xa + S_D], x[xa + S_WF], x[xa + S_WOB], x[xa + S_HOOK] = d, wf, wob, hook
    if case.hook_stiffness_n_m > 0.0:
        x[xa + S_EL] = x[xa + S_EL_PREV] = hook / case.hook_stiffness_n_m
    s = int(p[int(p[ms.LAW_AT]) + 1])
    x[s + rgd.D], x[s + rgd.WF] = d, wf
    return x, hist
