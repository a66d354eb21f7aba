"""Drilling ahead at the cost of the tail: the multi_section model's shortcut (the contract's
``grow``) for a live change that only lengthens the top section.

Drilling ahead hands the plant a longer string every control period (1.7 mm at 30 m/h and
5 Hz, 83 um at 100 Hz). The general change (``Plant.set_case``: the checks, the sections and a
layout of every sub-line from them, a new parameter vector, the remap) spends about 0.2 ms in
Python on a change that moves the length of one sub-line and the depth of the sub-lines below
it. The shortcut takes the change when

* the new case differs from the old one in ``pipe_length_m`` and the top section's length
  only (every other key, the bit-rock law's among them, the same), the top section is longer
  by at most one step of wave travel (``c dt``) and never shorter (so the step limit and the
  memory budget hold as they did), and the axial side is off;
* the sub-lines stay as many, the history ring keeps its rows, and only the top section's
  last sub-line changes its delay (:func:`.multi_section_grow.top_growth` with a tail of one
  line).

It then lays out the new string from the old one's section table (the sections' tops, lengths
and bottoms summed as :func:`drill_twin.case.string.build_sections` sums them; impedances and
weights kept), through the same compiled passes as the general layout (the sub-lines, the wall
rows that moved, the nodes), packs the sub-lines' slots into a copy of the parameter vector
(:func:`.multi_section_lines.pack_layout`; the case's own slots and the law's block stay) and
carries the waves over by :func:`.multi_section_grow.grow_string`, as the general path does. So
its numbers are those of the general path bit for bit
(``test/test_physics_drill_ahead_shortcut.py``: parameters, state, history and the layout over
drilling ahead, period by period). Anything else returns None: the general path then.
"""

from __future__ import annotations

from functools import cached_property
from operator import itemgetter

from drill_twin.case.string import section_geometry

from drill_twin.physics.models.multi_section_grow import _compare_lines
from drill_twin.physics.models.multi_section_lines import history_rows, lay_out

GROWTH_KEYS = frozenset({"pipe_length_m", "section_lengths_m"})
_KEYS: dict = {}           # case class -> (what is skipped, a getter of the compared keys, count)


def _keys(cls, d: dict):
    """What :func:`growth_only` compares in a case's ``__dict__`` ``d``: every key the case
    holds but the growth's and the class's cached properties (the sections, the well path:
    computed from the keys, present once read), as one getter (a C-level tuple compare)."""
    keys = _KEYS.get(cls)
    if keys is None:
        caches = {n for k in cls.__mro__ for n, v in vars(k).items()
                  if isinstance(v, cached_property)}
        skip = GROWTH_KEYS | frozenset(caches)
        names = [n for n in d if n not in skip]
        keys = _KEYS[cls] = (skip, itemgetter(*names), len(names))
    return keys


def _lengths(case) -> tuple:
    """The section lengths, surface first, as the case defines them (its sections' rule)."""
    return tuple(length for _name, length, _do, _di in section_geometry(case))


def growth_only(old_case, new_case, dt_s: float) -> bool:
    """``new_case`` is ``old_case`` with a longer top section, by at most ``c dt``, and no
    other change (the lengths of the sections below and every other key alike)."""
    if type(old_case) is not type(new_case):
        return False
    od, nd = old_case.__dict__, new_case.__dict__
    skip, values, count = _keys(type(new_case), od)
    try:
        if values(od) != values(nd):    # the same objects, mostly: compared by identity
            return False
    except KeyError:
        return False
    if len(od.keys() - skip) != count or len(nd.keys() - skip) != count:
        return False
    old, new = _lengths(old_case), _lengths(new_case)
    return len(old) == len(new) and old[1:] == new[1:] \
        and old[0] < new[0] <= old[0] + new_case.wave_speed_m_s * dt_s


def grown_lines(old_layout, new_case, rows: int):
    """``(layout, growth)`` of ``new_case`` from ``old_layout`` (the old case's sub-lines at
    the same step) when the change keeps the sub-lines' count and the ring's ``rows`` and moves
    one tail line (``growth`` as :func:`.multi_section_grow.top_growth` gives it); else None.
    The caller has checked :func:`growth_only`."""
    per = old_layout.sections.copy()
    top = 0.0
    for i, length in enumerate(_lengths(new_case)):
        per[i, 0], per[i, 1], per[i, 2] = top, length, top + length
        top += length
    layout = lay_out(new_case, old_layout.dt_s, per)
    if layout.n_lines != old_layout.n_lines or layout.n_lines < 2 \
            or history_rows(layout) != rows:
        return None
    p, old_end, new_end = _compare_lines(old_layout.section, old_layout.delay_steps,
                                         old_layout.impedance, old_layout.top_m,
                                         layout.section, layout.delay_steps, layout.impedance,
                                         layout.top_m)
    if p < 0 or new_end - p != 1 or old_end - p != 1:
        return None
    return layout, (p, old_end, new_end)

