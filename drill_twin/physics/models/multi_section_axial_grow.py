"""Drilling ahead on the multi_section string with its axial side on: the torsional and the
axial waves carried over a growth of the top section by one rule.

A live change that lengthens (or shortens) only the top section, by at most one step of
torsional wave travel (``c dt``: drilling ahead moves it by millimetres a control period),
is carried over exactly as the torsional growth of :mod:`.multi_section_grow` carries the
torsional waves, on each of the two grids:

* every untouched sub-line (torsional or axial: the leading sub-lines of the top section
  that keep their delay, and every sub-line of the sections below) keeps its two waves bit
  for bit; so do the node modes of the untouched torsional nodes and, with the wall coupling,
  the stuck flags and slip directions of the untouched wall nodes;
* the top section's tail on each grid (``[a, bottom of the top section]``, ``a`` the top of
  its first changed sub-line, the same depth before and after) is stretched onto its new
  length and its new sub-lines' waves are re-sampled from the old tail (the torque and speed,
  or the axial force and speed, at the stretched depth, re-split with the new impedance;
  samples past an end from the waves that already passed there); a node inside the new tail
  takes the state of the nearest old node of the tail;
* the drive, the hook (its stretch), the bit (its depth, speed and their previous values),
  the bottom-hole surface and the rgd law's state stay as they are: the bit's depth and the
  surface are measured from the bit's start, so the string growing at the top moves neither.

Unlike the torsional growth, a single axial sub-line (an undamped axial string is one
sub-line per section) is a tail too: the whole line is then re-sampled. The joint history
ring keeps its rows and head when its length stays (the longest delay of either grid decides
it), else it is re-ordered to head 0, an untouched column's ages beyond its old ring holding
its oldest sample. Any other change of the string (a jump in length, new sections or
diameters) is refused with the axial side on.
"""

from __future__ import annotations

import numpy as np

from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models.multi_section_axial_lines import N_NODE_STATE, history_shape
from drill_twin.physics.models.multi_section_grow import _compare_lines, _stretch, _tail_into


def lines_growth(old_case, old_layout, new_case, new_layout):
    """``(p, old_end, new_end)`` as :func:`.multi_section_grow.top_growth` for one grid
    (torsional sub-lines or axial ones), a single sub-line included; ``None`` if the change
    is not such a growth."""
    old_s, new_s = old_case.sections, new_case.sections
    if len(old_s) != len(new_s) \
            or abs(new_s[0].length_m - old_s[0].length_m) > new_case.wave_speed_m_s * \
            new_layout.dt_s \
            or any(o.outer_diameter_m != s.outer_diameter_m
                   or o.inner_diameter_m != s.inner_diameter_m for o, s in zip(old_s, new_s)) \
            or any(o.length_m != s.length_m for o, s in zip(old_s[1:], new_s[1:])):
        return None
    p, old_end, new_end = _compare_lines(old_layout.section, old_layout.delay_steps,
                                         old_layout.impedance, old_layout.top_m,
                                         new_layout.section, new_layout.delay_steps,
                                         new_layout.impedance, new_layout.top_m)
    return None if p < 0 else (p, old_end, new_end)


def _kept(growth, n_old, n):
    """(new, old) indices of the untouched sub-lines."""
    if growth is None:                      # the grid did not change
        return np.arange(n), np.arange(n_old)
    p, old_end, new_end = growth
    return np.r_[0:p, new_end:n], np.r_[0:p, old_end:n_old]


def _nearest_nodes(old_layout, new_layout, growth):
    """(new node indices inside the tail, the old node each takes its state from)."""
    p, old_end, new_end = growth
    if new_end - p <= 1:
        return np.zeros(0, int), np.zeros(0, int)
    a, stretch = _stretch(old_layout, new_layout, p, old_end, new_end)
    cand = np.arange(max(p, 1), min(old_end, old_layout.n_lines - 1) + 1)
    depth = a + (new_layout.top_m[p + 1:new_end] - a) * stretch
    k = cand[np.argmin(np.abs(old_layout.top_m[cand][None, :] - depth[:, None]), axis=1)]
    return np.arange(p + 1, new_end), k


def grow_joint(old_tl, new_tl, old_ax, new_ax, x, hist, tg, ag, node_x_old, node_x_new):
    """(state, history) after a growth of the top section; ``tg``, ``ag``: the growth of the
    torsional and of the axial grid (:func:`lines_growth`, ``None``: that grid unchanged);
    ``node_x_old``/``node_x_new``: where the wall nodes' state starts in the old and new
    state (``None``: no wall coupling)."""
    n_old, n, na_old, na = old_tl.n_lines, new_tl.n_lines, old_ax.n_lines, new_ax.n_lines
    col_old, col = 2 * n_old, 2 * n
    m_old = hist.shape[0]
    m, _, cols = history_shape(new_tl, new_ax)
    head = int(x[ms.HEAD])
    t_new, t_old = _kept(tg, n_old, n)
    a_new, a_old = _kept(ag, na_old, na)
    keep_new = np.concatenate([t_new, n + t_new, col + a_new, col + na + a_new])
    keep_old = np.concatenate([t_old, n_old + t_old, col_old + a_old,
                               col_old + na_old + a_old])
    if m == m_old:                                      # the ring keeps its rows and head
        out = np.empty((m, cols))
        out[:, keep_new] = hist[:, keep_old]
        slots, new_head = (head - np.arange(m)) % m, head
    else:                                               # by age, then head 0
        ordered = hist[(head - np.arange(m_old)) % m_old]
        out = np.empty((m, cols))
        out[:, keep_new] = ordered[np.minimum(np.arange(m), m_old - 1)][:, keep_old]
        slots, new_head = np.arange(m), 0
    if tg is not None:
        p, old_end, new_end = tg
        _tail_into(old_tl, x, hist, new_tl, p, old_end, new_end, m, out, slots, p, n + p)
    if ag is not None:
        p, old_end, new_end = ag
        axial = np.ascontiguousarray(hist[:, col_old:])
        _tail_into(old_ax, x, axial, new_ax, p, old_end, new_end, m, out, slots, col + p,
                   col + na + p)
    if m != m_old:
        ring = np.empty_like(out)
        ring[(-np.arange(m)) % m] = out
        out = ring
    # the state: drive and bit as they were, the node modes by the rule, the rest kept
    rest = x[ms.MODES + n_old:]
    wall = node_x_old is not None
    tail_at = ms.MODES + n_old
    size = n + rest.size + (N_NODE_STATE * (na - na_old) if wall else 0)
    new_x = np.full(ms.MODES + size, np.nan)
    new_x[:ms.MODES] = x[:ms.MODES]
    new_x[ms.HEAD] = new_head
    new_x[ms.MODES + t_new] = x[ms.MODES + t_old]
    if tg is not None:
        p = tg[0]
        new_x[ms.MODES + p] = x[ms.MODES + p]           # the node at the tail's top stays
        inner, k = _nearest_nodes(old_tl, new_tl, tg)
        new_x[ms.MODES + inner] = x[ms.MODES + k]
    if not wall:
        new_x[ms.MODES + n:] = rest
        return new_x, out
    new_x[ms.MODES + n:node_x_new] = x[tail_at:node_x_old]
    for j_new, j_old in zip(a_new, a_old):
        new_x[node_x_new + N_NODE_STATE * j_new:node_x_new + N_NODE_STATE * (j_new + 1)] = \
            x[node_x_old + N_NODE_STATE * j_old:node_x_old + N_NODE_STATE * (j_old + 1)]
    if ag is not None:
        p = ag[0]
        inner, k = _nearest_nodes(old_ax, new_ax, ag)
        for j_new, j_old in [(p, p)] + list(zip(inner, k)):
            new_x[node_x_new + N_NODE_STATE * j_new:node_x_new + N_NODE_STATE * (j_new + 1)] \
                = x[node_x_old + N_NODE_STATE * j_old:node_x_old + N_NODE_STATE * (j_old + 1)]
    return new_x, out
