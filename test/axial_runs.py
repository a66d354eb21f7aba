"""Shared runs of the multi_section model with its axial side on, and the limit-cycle metrics
the axial tests compare (no tolerances here)."""

import math

import numpy as np

from drill_twin.physics import Plant
from drill_twin.physics.models import multi_section_axial_lines as mal

RAMP_S = 5.0            # the table speed ramps from rest over this
LOAD_S, LOAD_X = 3.0, 10.0   # the block at LOAD_X times its speed until LOAD_S: a quick loading


def axial_slot(plant, name):
    """Index in the plant's parameters (``AX_*``) or state (``S_*``) of an axial quantity."""
    q = mal.axial_block_at(plant.params)
    if name.startswith("AX_"):
        return q + getattr(mal, name)
    return int(plant.params[q + mal.AX_XA]) + getattr(mal, name)


def run_model(case, dt_s, duration_s, speed_rad_s=2.0 * math.pi, load=True):
    """From rest: the table speed ramped to ``speed_rad_s`` over RAMP_S and held, the block
    (at LOAD_X V_0 for LOAD_S if ``load``, then) at V_0; (t, bit speed, WOB, bit axial
    speed) every 1 ms."""
    sub = int(round(1e-3 / dt_s))
    plant = Plant(case, "multi_section", dt_s, drive="table_speed")
    if load:
        plant.set_hoist_speed(LOAD_X * case.block_speed_m_s)
    n = int(round(duration_s / 1e-3))
    w, wob, v = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        if load and k == int(round(LOAD_S / 1e-3)):
            plant.set_hoist_speed(case.block_speed_m_s)
        if k * 1e-3 < RAMP_S:
            for i in range(sub):
                plant.step_table_speed(min(speed_rad_s, speed_rad_s * (k * 1e-3 + (i + 1)
                                                                       * dt_s) / RAMP_S))
        else:
            plant.step_table_speed(speed_rad_s, sub)
        out = plant.extra_outputs()
        w[k], wob[k], v[k] = plant.bit_speed_rad_s, out["weight_on_bit_n"], \
            out["bit_axial_velocity_m_s"]
    return np.arange(1, n + 1) * 1e-3, w, wob, v


def cycle_metrics(t, w, wob, t0):
    """(period [s] from the up-crossings of the window's mean bit speed, re-armed only below
    the mean less a tenth of the range; bit speed min and max; WOB min and max) over
    t >= t0, and the number of crossings."""
    keep = t >= t0
    t, w, wob = t[keep], w[keep], wob[keep]
    mid, band = w.mean(), 0.1 * (w.max() - w.min())
    ups, armed = [], False
    for i in range(1, len(w)):
        if w[i] < mid - band:
            armed = True
        elif armed and w[i - 1] < mid <= w[i]:
            ups.append(t[i - 1] + (mid - w[i - 1]) / (w[i] - w[i - 1]) * (t[i] - t[i - 1]))
            armed = False
    ups = np.array(ups)
    period = np.mean(np.diff(ups)) if len(ups) > 2 else math.nan
    return np.array([period, w.min(), w.max(), wob.min(), wob.max()]), len(ups)
