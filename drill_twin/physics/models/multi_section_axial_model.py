"""The multi_section model's contract functions with the axial side on (``axial_dynamics``
1.0): :mod:`.multi_section` calls these when :func:`axial_on` holds, and its own otherwise."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from drill_twin.physics.laws import rgd
from drill_twin.physics.models import multi_section_axial_grow as grow
from drill_twin.physics.models import multi_section_axial_lines as mal
from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models.multi_section_lines import history_bytes as torsional_bytes
from drill_twin.physics.models.multi_section_lines import sub_lines

axial_on = mal.axial_on


@lru_cache(maxsize=8)
def axial_lines_of(case, dt_s: float) -> mal.AxialLines:
    return mal.axial_lines(case, dt_s, sub_lines(case, dt_s))


def parameters(case, tl, dt_s, drive):
    return mal.pack(case, tl, axial_lines_of(case, dt_s), drive)


def initial(case, tl, dt_s, p):
    return mal.initial(case, tl, axial_lines_of(case, dt_s), p)


def steady(case, tl, dt_s, p, torsional, torque, steady_state):
    """The torsional steady state ``torsional`` = (x, hist) in the joint layout, plus the
    axial side's steady drilling at the bit's speed (``steady_state``: the torsional one of
    :mod:`.multi_section`, for the torque profile of the combined wall slip)."""
    xt, ht = torsional
    ax = axial_lines_of(case, dt_s)
    speed = float(xt[ms.W_B])
    if ax.wall and speed > 0.0 and case.block_speed_m_s > 0.0:
        # the wall's Coulomb force lies along the combined slip (V_0, r Omega): its
        # torsional part is the torque profile's loss
        from dataclasses import replace

        slip = np.hypot(case.block_speed_m_s, ax.node_radius * speed)
        loss = case.wall_coulomb_friction_coefficient * ax.node_normal * ax.node_radius \
            * (ax.node_radius * speed) / slip
        xt, ht = steady_state(case, replace(tl, node_coulomb_nm=loss, bit_coulomb_nm=0.0),
                              speed, torque)
    x, hist = initial(case, tl, dt_s, p)
    x[:ms.MODES + tl.n_lines] = xt[:ms.MODES + tl.n_lines]
    hist[:, :ht.shape[1]] = ht[0]           # steady waves: every row the same
    x[ms.HEAD] = 0.0
    return mal.steady(case, tl, axial_lines_of(case, dt_s), p, x, hist, float(xt[ms.W_B]))


def history_bytes(case, dt_s):
    return torsional_bytes(case, dt_s) + mal.axial_history_bytes(case, dt_s)


def max_dt_s(case, torsional_dt_s: float) -> float:
    """The torsional limit and every axial section at least one step of axial travel (the
    hook and the bit are implicit: no limit from their stiffness or the bit's mass)."""
    c = mal.axial_wave_speed_m_s(case)
    return min(torsional_dt_s, min(s.length_m / c for s in case.sections))


def remap(old_case, new_case, dt_s, x, hist, old_tl, new_tl):
    """A live change that keeps every sub-line (torsional and axial) keeps every wave and
    mode; drilling ahead (the top section's length, by at most one step of wave travel)
    carries the waves of both grids over by :mod:`.multi_section_axial_grow`; any other
    change of the string is refused."""
    if axial_on(old_case) != axial_on(new_case):
        raise ValueError("axial_dynamics is fixed for a run")
    old_ax, new_ax = axial_lines_of(old_case, dt_s), axial_lines_of(new_case, dt_s)
    same_t, same_a = _same(old_tl, new_tl), _same(old_ax, new_ax)
    if same_t and same_a:
        return x, hist
    tg = None if same_t else grow.lines_growth(old_case, old_tl, new_case, new_tl)
    ag = None if same_a else grow.lines_growth(old_case, old_ax, new_case, new_ax)
    if (tg is None and not same_t) or (ag is None and not same_a) or old_ax.wall != new_ax.wall:
        raise ValueError(
            "the multi_section model with axial_dynamics 1.0 changes its string only by "
            "drilling ahead: the top section's length by at most one step of wave travel "
            f"({new_case.wave_speed_m_s * dt_s:.4g} m at dt_s {dt_s:g}), the other sections "
            "and every diameter kept; start a new run for another string")
    return grow.grow_joint(old_tl, new_tl, old_ax, new_ax, x, hist, tg, ag,
                           _node_x(old_tl) if old_ax.wall else None,
                           _node_x(new_tl) if new_ax.wall else None)


def _same(a, b) -> bool:
    return a.n_lines == b.n_lines and np.array_equal(a.delay_steps, b.delay_steps) \
        and np.array_equal(a.impedance, b.impedance)


def _node_x(tl) -> int:
    """Where the wall nodes' state starts (after the law's, the axial state, the surface)."""
    return ms.MODES + tl.n_lines + rgd.N_STATE + mal.N_AX_STATE + mal.SURFACE_NODES + 4
