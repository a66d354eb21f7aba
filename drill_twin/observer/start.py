"""The D-L string's full state at a moment of a RUN, reconstructed from the surface alone.

For a lossless pipe the surface samples hold every wave that is in the pipe at time s: the
down-going wave that left the top ``age`` ago is ``d(s - age)``, the up-going wave that left
the bit ``age`` ago arrives at the top ``tau - age`` later, ``a(s - age + tau)``; the bit's
speed is the observer's. So a replay (or each segment of a calibration) can start at s in
the state the data imply, instead of at rest, whenever the RUN covers [s - tau - dt, s + tau].
"""

from __future__ import annotations

import math

import numpy as np

from drill_twin.physics.replay import distributed_start


def start_window(case, run, dt_s: float) -> tuple[int, int]:
    """(first, last) RUN sample index at which :func:`reconstructed_start` can start."""
    tau = case.wave_travel_time_s
    reach = (math.floor(tau / dt_s) + 1) * dt_s        # the oldest wave the plant keeps
    t = run.time_s
    first = int(np.searchsorted(t, t[0] + reach - 1e-9 * dt_s))
    last = int(np.searchsorted(t, t[-1] - tau + 1e-9 * dt_s, side="right")) - 1
    return first, last


def reconstructed_start(case, run, index: int, dt_s: float):
    """(state, history) of the D-L plant at ``run.time_s[index]`` (see the module doc)."""
    first, last = start_window(case, run, dt_s)
    if not first <= index <= last:
        raise ValueError(f"a reconstructed start needs {case.wave_travel_time_s:.4g} s of the "
                         f"RUN on either side; sample {index} is outside {first}..{last}")
    xi, tau = case.pipe_impedance_nm_s_rad, case.wave_travel_time_s
    s = run.time_s[index]
    span = int(math.ceil((tau + 2 * dt_s) / run.sample_period_s)) + 2    # the samples needed
    lo, hi = max(0, index - span), min(len(run), index + span + 1)
    t, w, torque = run.time_s[lo:hi], run.table_speed_rad_s[lo:hi], run.surface_torque_nm[lo:hi]
    d, a = torque + xi * w, torque - xi * w
    bit = (np.interp(s - tau, t, d) - np.interp(s + tau, t, a)) / (2.0 * xi)
    return distributed_start(case, dt_s, float(run.table_speed_rad_s[index]), float(bit),
                             lambda age: np.interp(s - age, t, d),
                             lambda age: np.interp(s - age + tau, t, a))
