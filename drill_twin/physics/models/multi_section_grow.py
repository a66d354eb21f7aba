"""Drilling ahead on the multi_section string at the cost of the change, not of the string.

When a live case change only lengthens (or shortens) the top section, the sub-lines split off
at a whole ``k`` steps from its top stay as they were, and so do all the sections below it:
only the tail of the top section (its last sub-line, or its last few when the count changes)
is new. The rule, exact in the sense of :mod:`.multi_section_remap`:

* every untouched sub-line (the leading sub-lines of the top section that keep their delay,
  and every sub-line of the sections below) keeps its two waves bit for bit, and every node
  at the top of an untouched sub-line keeps its slide mode; so the torque, speed and twist per
  metre along them are conserved exactly;
* the tail ``[a, bottom of the top section]`` (``a``: the top of its first changed sub-line,
  the same depth before and after) is stretched onto its new length, and its new sub-lines'
  waves are re-sampled from the old tail as the full re-lay does for a whole section (torque
  and speed at the stretched depth, re-split with the impedance, samples past an end from
  the waves that already passed there); a node inside the new tail takes the mode of the
  nearest old node of the tail (its ends included), in stretched depth;
* the drive, the bit and the bit-rock law's state stay as they are.

It applies to a change of the top section's length by at most one step of wave travel
(``c dt``, 3.2 m at 1 ms; drilling ahead at 30 m/h moves it by 1.7 mm per 0.2 s period). A
larger jump takes the full re-lay: stretching only the tail by a large factor concentrates on
it the mismatch between the stretched torque gradient and the wall friction per metre (30 m at
once on case 4 against the wall kicks the bit speed by 3 %), where the full re-lay spreads
the stretch over the whole section.

The full re-lay stretches the whole top section instead, so on the tail the two differ by the
re-sampling's interpolation (the test measures the bound); elsewhere the full re-lay re-reads
the same samples through a depth round trip that can move them by a rounding error, where this
path copies them. The history ring keeps its rows and head when its length stays (a memory
copy plus the tail's columns); when the longest delay crosses a whole step, the ring is
re-ordered to head 0 and an untouched column's ages beyond its old ring hold its oldest sample,
as in the full re-lay.
"""

from __future__ import annotations

import numpy as np

from drill_twin.compiled import njit
from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models.multi_section_lines import history_rows


def top_growth(old_case, old_layout, new_case, new_layout):
    """``(p, old_end, new_end)`` when only the top section's length changed, by at most one
    step of wave travel (``c dt``; drilling ahead moves it by millimetres a period): the
    first ``p`` sub-lines are untouched, the old tail is lines ``p .. old_end - 1``, the new one
    ``p .. new_end - 1``, and old line ``old_end + i`` is new line ``new_end + i``; ``None``
    for any other change (the full re-lay then)."""
    old_s, new_s = old_case.sections, new_case.sections
    if abs(new_s[0].length_m - old_s[0].length_m) > new_case.wave_speed_m_s * new_layout.dt_s:
        return None                                 # a jump, not a period's drilling ahead
    if min(old_layout.n_lines, new_layout.n_lines) < 2 or len(old_s) != len(new_s) \
            or old_s[0].impedance_nm_s_rad != new_s[0].impedance_nm_s_rad:
        return None
    p, old_end, new_end = _compare_lines(old_layout.section, old_layout.delay_steps,
                                         old_layout.impedance, old_layout.top_m,
                                         new_layout.section, new_layout.delay_steps,
                                         new_layout.impedance, new_layout.top_m)
    return None if p < 0 else (p, old_end, new_end)


@njit
def _compare_lines(o_sec, o_delay, o_z, o_top, sec, delay, z, top):
    """:func:`top_growth`'s comparison of the sub-lines, one pass; ``p = -1``: not a growth.
    The top section's lines: those with section 0 (they come first); below them both
    layouts must have the same delays and impedances; ``p``: the first top-section line
    (before the last of the shorter top section) whose delay differs, at the same top."""
    old_end, new_end = 0, 0
    for j in range(o_sec.size):
        old_end += o_sec[j] == 0
    for j in range(sec.size):
        new_end += sec[j] == 0
    if o_sec.size - old_end != sec.size - new_end:
        return -1, old_end, new_end
    for i in range(sec.size - new_end):
        if o_delay[old_end + i] != delay[new_end + i] or o_z[old_end + i] != z[new_end + i]:
            return -1, old_end, new_end
    p = min(old_end, new_end) - 1
    for j in range(min(old_end, new_end) - 1):
        if o_delay[j] != delay[j]:
            p = j
            break
    if o_top[p] != top[p]:
        return -1, old_end, new_end
    return p, old_end, new_end


def _stretch(old_layout, new_layout, p, old_end, new_end) -> tuple[float, float]:
    """(a, stretch): the tail's top and the factor from new depth below ``a`` to old."""
    a = new_layout.top_m[p]
    return a, (old_layout.top_m[old_end - 1] + old_layout.length_m[old_end - 1] - a) / (
        new_layout.top_m[new_end - 1] + new_layout.length_m[new_end - 1] - a)


def _tail_into(old_layout, x, hist, new_layout, p, old_end, new_end, rows, out, slots,
               down_col, up_col):
    """The new tail's down and up waves, ``rows`` ages, re-sampled from the old tail stretched
    onto the new one (one compiled pass over the tail's samples), written to
    ``out[slots[age], down_col + c]`` and ``out[slots[age], up_col + c]``."""
    a, stretch = _stretch(old_layout, new_layout, p, old_end, new_end)
    _resample(hist, int(x[ms.HEAD]), old_layout.n_lines, p, old_end, old_layout.top_m,
              old_layout.length_m, old_layout.delay_steps, old_layout.impedance, new_end,
              new_layout.top_m, new_layout.length_m, new_layout.delay_steps,
              new_layout.impedance, a, stretch, rows, out, slots, down_col, up_col)


@njit
def _resample(hist, head, n_old, p, old_end, o_top, o_len, o_delay, o_z, new_end, top, length,
              delay, z, a, stretch, rows, out, slots, down_col, up_col):
    """Each new tail sample: the old tail line at its stretched depth (a sample past a line's
    end from that line's own waves), its (T, w) re-split with the new impedance."""
    m = hist.shape[0]
    last = m - 1
    for c in range(new_end - p):
        j = p + c
        step = length[j] / delay[j]
        for age in range(rows):
            for side in range(2):
                depth = top[j] + age * step if side == 0 else (top[j] + length[j]) - age * step
                inside = min(max(depth, top[j]), top[j] + length[j] * (1.0 - 1e-12))
                at_inside = a + (inside - a) * stretch
                k = old_end - 1
                while k > p and o_top[k] > at_inside:
                    k -= 1
                at = a + (depth - a) * stretch
                speed = o_len[k] / o_delay[k]
                d = _sample(hist, head, m, last, k, (at - o_top[k]) / speed)
                u = _sample(hist, head, m, last, n_old + k, (o_top[k] + o_len[k] - at) / speed)
                torque, w = 0.5 * (d + u), 0.5 * (d - u) / o_z[k]
                if side == 0:
                    out[slots[age], down_col + c] = torque + z[j] * w
                else:
                    out[slots[age], up_col + c] = torque - z[j] * w


@njit
def _sample(hist, head, m, last, col, age):
    """Column ``col`` of the ring at ``age`` steps, linearly interpolated (held beyond both
    ends of the ring)."""
    s = min(max(age, 0.0), float(last))
    i0 = min(int(np.floor(s)), last - 1)
    f = s - i0
    r = ((head - i0) % m + m) % m
    return (1.0 - f) * hist[r, col] + f * hist[(r - 1 + m) % m, col]


def grow_string(old_layout, x, hist, new_layout, growth):
    """(state, history) for ``new_layout`` after a change of the top section's length only
    (``growth`` from :func:`top_growth`), by the rule of this module."""
    p, old_end, new_end = growth
    n_old, n = old_layout.n_lines, new_layout.n_lines
    m_old, m = hist.shape[0], history_rows(new_layout)
    head = int(x[ms.HEAD])
    new_hist = np.empty((m, 2 * n))
    if m == m_old:                   # the ring keeps its rows and head: one compiled pass
        a, stretch = _stretch(old_layout, new_layout, p, old_end, new_end)
        _carry_ring(hist, head, n_old, p, old_end, new_end, old_layout.top_m,
                    old_layout.length_m, old_layout.delay_steps, old_layout.impedance,
                    new_layout.top_m, new_layout.length_m, new_layout.delay_steps,
                    new_layout.impedance, a, stretch, new_hist)
        new_head = head
    else:                                               # re-ordered, head 0 holds age 0
        keep_old = np.r_[0:p, old_end:n_old]            # untouched lines, old indices
        keep_new = np.r_[0:p, new_end:n]                # ... and new ones
        ordered = hist[(head - np.arange(m_old)) % m_old]
        ages = np.minimum(np.arange(m), m_old - 1)      # held beyond the old ring
        by_age = np.empty((m, 2 * n))
        by_age[:, keep_new] = ordered[ages][:, keep_old]
        by_age[:, n + keep_new] = ordered[ages][:, n_old + keep_old]
        _tail_into(old_layout, x, hist, new_layout, p, old_end, new_end, m, by_age,
                   np.arange(m), p, n + p)
        new_hist[(-np.arange(m)) % m] = by_age
        new_head = 0
    new_x = _carry_nodes(x, n_old, n, p, old_end, new_end, float(new_head))
    if new_end - p > 1:                                 # nodes inside the new tail
        a, stretch = _stretch(old_layout, new_layout, p, old_end, new_end)
        cand = np.arange(max(p, 1), min(old_end, n_old - 1) + 1)   # old tail's nodes, ends too
        depth = a + (new_layout.top_m[p + 1:new_end] - a) * stretch
        k = cand[np.argmin(np.abs(old_layout.top_m[cand][None, :] - depth[:, None]), axis=1)]
        new_x[ms.MODES + p + 1:ms.MODES + new_end] = x[ms.MODES + k]
    return new_x, new_hist


@njit
def _carry_ring(hist, head, n_old, p, old_end, new_end, o_top, o_len, o_delay, o_z, top,
                length, delay, z, a, stretch, out):
    """The ring of the same rows and head: the untouched lines' columns copied, the new
    tail's re-sampled (:func:`_resample`) into ``out``."""
    m, n = hist.shape[0], out.shape[1] // 2
    for r in range(m):
        for j in range(p):
            out[r, j] = hist[r, j]
            out[r, n + j] = hist[r, n_old + j]
        for i in range(n - new_end):
            out[r, new_end + i] = hist[r, old_end + i]
            out[r, n + new_end + i] = hist[r, n_old + old_end + i]
    slots = np.empty(m, np.int64)
    for age in range(m):
        slots[age] = ((head - age) % m + m) % m
    _resample(hist, head, n_old, p, old_end, o_top, o_len, o_delay, o_z, new_end, top, length,
              delay, z, a, stretch, m, out, slots, p, n + p)


@njit
def _carry_nodes(x, n_old, n, p, old_end, new_end, head):
    """The new state: the drive's, the bit's and the law's own entries kept, the untouched
    lines' node modes kept, the node at the tail's top kept, ``head`` the ring's; the nodes
    inside a new tail of more than one line NaN (the caller sets them)."""
    kept = x.size - (ms.MODES + n_old)                 # the bit-rock law's own state
    new_x = np.full(ms.MODES + n + kept, np.nan)
    new_x[:ms.MODES] = x[:ms.MODES]
    new_x[ms.HEAD] = head
    new_x[ms.MODES + n:] = x[ms.MODES + n_old:]
    new_x[ms.MODES:ms.MODES + p] = x[ms.MODES:ms.MODES + p]      # the untouched lines' nodes
    new_x[ms.MODES + new_end:ms.MODES + n] = x[ms.MODES + old_end:ms.MODES + n_old]
    new_x[ms.MODES + p] = x[ms.MODES + p]               # the node at the tail's top stays
    return new_x
