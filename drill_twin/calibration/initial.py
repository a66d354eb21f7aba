"""Starting values for a calibration, read off the observer's bit estimate (D-L strings).

The sliding fit is the case's bit-rock law's own equation-error fit (``sliding_fit``, optional
in a law: :func:`drill_twin.physics.laws.stribeck.sliding_fit`); a law without one gets the
breakaway estimate only.

The replay fit (:mod:`drill_twin.calibration.surface`) is an output-error fit of a
stick-slip system: its cost has local minima a few per cent from the truth, where a stick
comes one cycle early or late. So it starts from values the surface data give directly:
the observer's bit speed w_b and the pipe torque at the bottom T_2 = T_ab + C_eb w_b,
smoothed (Savitzky-Golay, ``smooth_s`` wide) and read through the bit's own equation
(docs/model.md):

* at each breakaway (the bit leaves a stuck spell) the torque on bit equals the static
  limit: ``mu_sb = median(T_ab at breakaway) / (R_b W_ob)``;
* while it slides forwards ``T_2 - J_eb dw_b/dt = C_eb w_b + R_b W_ob mu_b(w_b)``, linear in
  (C_eb, mu_cb) for a given gamma_b (and mu_sb): least squares over a grid of gamma_b.

These are equation-error estimates (noise in the regressors biases them a little); the
replay fit then refines them and gives the intervals.
"""

from __future__ import annotations

import numpy as np

from drill_twin.physics.laws import law_of

GAMMA_GRID = np.geomspace(0.02, 20.0, 80)


def _smooth(y, width, deriv=0, dt=1.0):
    from scipy.signal import savgol_filter

    return savgol_filter(y, width, 2, deriv=deriv, delta=dt, mode="interp")


def _breakaways(w, still, width):
    """Last samples of stuck spells (at least 4 ``width`` long) that the bit leaves for a
    slide (above 3 ``still`` within ``width`` samples); noise blips are not breakaways."""
    stuck = np.abs(w) < still
    edges = np.flatnonzero(np.diff(np.concatenate([[0], stuck.astype(np.int8), [0]])))
    starts, ends = edges[::2], edges[1::2] - 1          # inclusive stuck spells
    out = []
    for a, b in zip(starts, ends):
        after = w[b + 1:b + 1 + width]
        if b - a + 1 >= 4 * width and after.size == width and after.max() > 3 * still:
            out.append(b)
    return np.array(out, dtype=np.int64)


def friction_start(case, run, smooth_s: float = 0.05, model: str = "distributed",
                   dt_s: float | None = None) -> dict:
    """Case keys -> starting values the data support (possibly none of them).

    The bit's equation with the model's own bit end (:func:`~drill_twin.observer.
    line_for_case`): its inertia, the damping T_ab is net of (C_eb, plus the string damping
    of the last half sub-line for ``multi_section``) and the wall friction T_ab still holds
    there (``multi_section``: its static share adds to the breakaway torque, its Coulomb
    share to the sliding friction; its layout at the model step ``dt_s``)."""
    from drill_twin.observer import estimate_bit, line_for_case

    dt = run.sample_period_s
    line = line_for_case(case, model, dt_s)
    est = estimate_bit(line, run.time_s, run.table_speed_rad_s, run.surface_torque_nm, dt)
    width = max(5, int(round(smooth_s / dt)) | 1)
    if len(est) <= 4 * width:
        return {}
    w = _smooth(est.bit_speed_rad_s, width)
    noise = np.std(est.bit_speed_rad_s - w)
    still = max(4.0 * noise / np.sqrt(width), 1e-3)
    t_ab = _smooth(est.bit_torque_nm, width)
    normal = case.bit_radius_m * case.weight_on_bit_n
    wall_s, wall_c = ((line.bit_wall.static_nm, line.bit_wall.sliding_nm) if line.bit_wall
                      else (0.0, 0.0))
    extra_damping = line.bit_damping_nm_s_rad - case.bha_damping_nm_s_rad
    out = {}
    leaves = _breakaways(w, still, width)
    mu_s = None
    if leaves.size:
        mu_s = (float(np.median(t_ab[leaves])) - wall_s) / normal
        out["static_friction_coefficient"] = mu_s
    slide = w > 3 * still
    near = np.convolve(~slide, np.ones(2 * width + 1), mode="same") > 0   # away from stops
    sel = slide & ~near
    law = law_of(case)
    if sel.sum() < 10 * width or mu_s is None or not hasattr(law, "sliding_fit"):
        return out
    dwdt = _smooth(est.bit_speed_rad_s, width, deriv=1, dt=dt)
    y = t_ab + line.bit_damping_nm_s_rad * w - line.bit_inertia_kg_m2 * dwdt - wall_c
    damping, mu_c, gamma = law.sliding_fit(w[sel], y[sel], normal, mu_s, GAMMA_GRID)
    if 0.0 < mu_c <= mu_s:
        out["coulomb_friction_coefficient"] = float(mu_c)
        out["friction_decay_s_rad"] = float(gamma)
    if damping - extra_damping > 0.0:
        out["bha_damping_nm_s_rad"] = float(damping - extra_damping)
    return out


def start_case(case, guess: dict):
    """``case`` with the guessed keys set, each clipped into its schema range (and mu_cb
    kept at most mu_sb)."""
    from dataclasses import replace

    from drill_twin.case.schema import keys_by_name

    values = {}
    for name, value in guess.items():
        key = keys_by_name()[name]
        lo = -np.inf if key.minimum is None else key.minimum
        hi = np.inf if key.maximum is None else key.maximum
        values[name] = float(np.clip(value, lo, hi))
    trial = replace(case, **values)
    if trial.coulomb_friction_coefficient > trial.static_friction_coefficient:
        trial = replace(trial, coulomb_friction_coefficient=trial.static_friction_coefficient)
    return trial


# The breakaway estimate runs high: a bit leaving a stuck spell speeds up slowly at first,
# so the smoothed speed clears its noise band 0.05-0.1 s after the true breakaway, while the
# torque on bit still rises (by 1-5 % of the static limit in the shipped cases).
SCAN_STATIC = np.linspace(0.88, 1.02, 15)


SCAN_S = 60.0     # the scan replays the first minute only: enough stick-slip cycles


def scan_static_friction(case, residuals):
    """``case`` with mu_sb replaced by the best of a scan below the breakaway estimate
    (the surface-torque residual of a replay of the first SCAN_S seconds per value)."""
    from dataclasses import replace

    residuals = residuals.head(SCAN_S) if hasattr(residuals, "head") else residuals
    best = None
    for f in SCAN_STATIC:
        mu = case.static_friction_coefficient * f
        if mu < case.coulomb_friction_coefficient or mu > 2.0:
            continue
        trial = replace(case, static_friction_coefficient=float(mu))
        cost = float(np.mean(residuals(trial)["surface torque"] ** 2))
        if best is None or cost < best[0]:
            best = (cost, trial)
    return case if best is None else best[1]


# each key's scan around its current value: 0.8 to 1.2 times it, then 0.95 to 1.05
SCAN_FACTORS = (np.linspace(0.8, 1.2, 9), np.linspace(0.95, 1.05, 9))


def scan_keys(case, keys, residuals, seconds: float = SCAN_S):
    """``case`` with each of ``keys`` in turn set to the best of a scan of 0.8 to 1.2 times
    its current value (the surface-torque residual over the first ``seconds``), then again
    with a finer scan of 0.95 to 1.05.

    For strings whose bit the observer cannot see well enough for :func:`friction_start`
    (multi_section with wall friction: the standing bottom hides the bit's stops), this puts
    the fit in the basin of the optimum: the stick-slip cost rises steeply and unevenly a few
    per cent away from it, where a local step of the least-squares fit stalls."""
    from dataclasses import replace

    from drill_twin.case.schema import keys_by_name

    view = residuals.head(seconds) if hasattr(residuals, "head") else residuals

    def cost(trial):
        return float(np.mean(view(trial)["surface torque"] ** 2))

    best_cost = cost(case)
    for factors in SCAN_FACTORS:
        for name in keys:
            key, value = keys_by_name()[name], getattr(case, name)
            for f in factors:
                v = float(value * f)
                if f == 1.0 or (key.minimum is not None and v < key.minimum) or \
                        (key.maximum is not None and v > key.maximum):
                    continue
                trial = replace(case, **{name: v})
                c = cost(trial)
                if c < best_cost:
                    best_cost, case = c, trial
    return case
