"""The multi_section model (a string of sections as digital waveguides) behind the contract.

Its kernel and layouts: :mod:`.multi_section_kernel`; how the string is cut into sub-lines:
:mod:`.multi_section_lines`; its live case change: :mod:`.multi_section_remap`.
"""

from __future__ import annotations

import numpy as np

from drill_twin.physics.models import multi_section_axial as msa
from drill_twin.physics.models import multi_section_axial_model as axial
from drill_twin.physics.models import multi_section_drill as drill
from drill_twin.physics.models import multi_section_kernel as ms
from drill_twin.physics.models.contract import Model
from drill_twin.physics.models import wave_ends as ends
from drill_twin.physics.models.multi_section_grow import grow_string
from drill_twin.physics.models.multi_section_lines import (bit_damping_nm_s_rad,
                                                           history_bytes, initial_state,
                                                           max_dt_s, pack_layout,
                                                           pack_parameters, sub_lines)
from drill_twin.physics.models.multi_section_remap import remap_string


_RECENT: dict = {}          # (id(case), dt_s) -> (case, layout), the last few cases


def lines_of(case, dt_s: float):
    """The :class:`~.multi_section_lines.SubLines` of ``case`` at ``dt_s`` (kept for the
    last few cases: a live change needs the old and the new one). Kept by the case object
    (a case is frozen; the entry holds it, so its id is not reused), not by value: hashing
    all of a case's keys costs more than a cheap layout, and drilling ahead asks for each
    period's new case three times."""
    hit = _RECENT.get((id(case), dt_s))
    if hit is not None and hit[0] is case:
        return hit[1]
    return _remember(case, dt_s, sub_lines(case, dt_s))


def _remember(case, dt_s: float, layout):
    """Keep ``layout`` as the sub-lines of ``case`` at ``dt_s``; returns it."""
    if len(_RECENT) >= 8:
        try:                                # the oldest out (another thread may be at it)
            del _RECENT[next(iter(_RECENT))]
        except (RuntimeError, KeyError, StopIteration):
            pass
    _RECENT[(id(case), dt_s)] = (case, layout)
    return layout


def _grow(old_case, new_case, dt_s, x, hist, p):
    """The contract's ``grow``: drilling ahead's shortcut (:mod:`.multi_section_drill`)."""
    if not drill.growth_only(old_case, new_case, dt_s) or axial.axial_on(old_case):
        return None
    old = lines_of(old_case, dt_s)
    change = drill.grown_lines(old, new_case, hist.shape[0])
    if change is None:
        return None
    layout, growth = change
    _remember(new_case, dt_s, layout)
    new_p = p.copy()
    pack_layout(new_p, new_case, layout)
    return grow_string(old, x, hist, layout, growth) + (new_p,)


def _parameters(case, dt_s, drive):
    if axial.axial_on(case):
        return axial.parameters(case, lines_of(case, dt_s), dt_s, drive)
    return pack_parameters(case, lines_of(case, dt_s), drive)


def _initial(case, dt_s, p):
    if axial.axial_on(case):
        return axial.initial(case, lines_of(case, dt_s), dt_s, p)
    return initial_state(lines_of(case, dt_s), case)


def steady_state(case, layout, speed: float, torque: float):
    """A multi_section (state, history) turning steadily at ``speed`` with ``torque`` at the
    surface: every sub-line at that speed, each carrying the surface torque less the string
    damping and the wall friction above it (sliding: the Coulomb torque; at rest the nodes
    stand and hold the torque unchanged), the bit at that speed (stuck at rest)."""
    x, hist = initial_state(layout, case)
    n, mode = layout.n_lines, float(np.sign(speed))
    line_torque = np.empty(n)
    line_torque[0] = torque - layout.top_damping * speed
    loss = layout.node_damping[1:] * speed + mode * layout.node_coulomb_nm[1:]
    line_torque[1:] = line_torque[0] - np.cumsum(loss)
    hist[:, :n] = line_torque + layout.impedance * speed
    hist[:, n:] = line_torque - layout.impedance * speed
    x[ms.W_RT] = x[ms.W_B] = speed
    x[ms.STUCK] = 1.0 if speed == 0.0 else 0.0
    x[ms.MODES + 1:ms.MODES + n] = mode
    return x, hist


def _steady(case, dt_s, p, speed, torque):
    state = steady_state(case, lines_of(case, dt_s), speed, torque)
    if axial.axial_on(case):
        return axial.steady(case, lines_of(case, dt_s), dt_s, p, state, torque, steady_state)
    return state


def _history_bytes(case, dt_s):
    if axial.axial_on(case):
        return axial.history_bytes(case, dt_s)
    return history_bytes(case, dt_s)


def _max_dt_s(case):
    if axial.axial_on(case):
        return axial.max_dt_s(case, max_dt_s(case))
    return max_dt_s(case)


def _dt_advice(case, dt_s: float) -> str | None:
    """The shortest section's own message when ``dt_s`` exceeds its travel time, or the
    bit's when its implicit equation would have more than one root."""
    short = min(case.sections, key=lambda s: s.wave_travel_time_s)
    return ends.dt_advice(case, "multi_section", dt_s, short.wave_travel_time_s,
                          f"section '{short.name}' ({short.length_m:g} m)",
                          case.bit_inertia_kg_m2, bit_damping_nm_s_rad(case),
                          "bit_inertia_kg_m2")


def _from_waves(case, dt_s, table_speed_rad_s, bit_speed_rad_s, down, up, modes=None):
    """(state, history) from the waves along every sub-line (the contract's ``from_waves``)."""
    if axial.axial_on(case):
        raise ValueError("a start from the torsional waves does not cover the axial side: "
                         "use axial_dynamics 0.0 for a reconstructed (observer) start")
    layout = lines_of(case, dt_s)
    x, hist = initial_state(layout, case)
    n, rows = layout.n_lines, hist.shape[0]
    ages = np.arange(rows) * dt_s
    slot = (-np.arange(rows)) % rows                       # HEAD = 0 holds age 0
    for j in range(n):
        hist[slot, j] = down(j, ages)
        hist[slot, n + j] = up(j, ages)
    if modes is not None:
        x[ms.MODES + 1:ms.MODES + n] = np.asarray(modes, dtype=float)[1:n]
    x[ms.W_RT], x[ms.W_B] = float(table_speed_rad_s), float(bit_speed_rad_s)
    x[ms.STUCK] = 1.0 if bit_speed_rad_s == 0.0 else 0.0
    x[ms.HEAD] = 0
    return x, hist


def _remap(old_case, new_case, dt_s, x, hist, old_p, new_p):
    if axial.axial_on(old_case) or axial.axial_on(new_case):
        return axial.remap(old_case, new_case, dt_s, x, hist, lines_of(old_case, dt_s),
                           lines_of(new_case, dt_s))
    return remap_string(old_case, lines_of(old_case, dt_s), x, hist, new_case,
                        lines_of(new_case, dt_s))


MODEL = Model(name="multi_section", layout=ms.LAYOUT, step=msa.step,
              outputs=ms.multi_section_outputs, parameters=_parameters, initial=_initial,
              steady=_steady, history_bytes=_history_bytes, max_dt_s=_max_dt_s, remap=_remap,
              grow=_grow,
              n_inputs=2, extra_outputs=msa.EXTRA, extra_outputs_fn=msa.extra,
              dt_advice=_dt_advice, structure=lines_of, from_waves=_from_waves,
              law_offset=lambda p: int(p[ms.LAW_AT]), inversion="sub_lines",
              bit_depth_at=msa.bit_depth_at, grows_from_bit=True,
              key_notes={"pipe_damping_nm_s_rad": "C_dp belongs to the lumped model; the "
                         "multi_section string's damping is string_damping_nm_s_rad_m"},
              description="a string of sections as digital waveguides, with wall friction")
