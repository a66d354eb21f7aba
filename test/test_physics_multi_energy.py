"""Energy bookkeeping of the multi_section model: input work = dissipated + stored.

The run is case 4 with string damping, wall friction and bit-rock friction, under a
time-varying table torque. At every step the test reads the model's waves (the layout is
documented in ``drill_twin.physics.models.multi_section_kernel``) and computes, from them alone:

* each node's speed and wall torque: the down-wave it emitted, ``D_out = u + 2 Z2 w``, gives
  ``w``; the wall torque is what the balance ``d - u - (Z1 + Z2 + c) w`` leaves;
* the power into the string at the top, ``T_1 w_rt`` with ``T_1 = a + Z w_rt``, and out at the
  bit, ``T_2 w_b`` with ``T_2 = b - Z w_b`` (``a``, ``b``: the arriving waves);
* the energy in flight in each sub-line: a wave ``X`` carries ``X^2 / (4 Z)`` per second
  (``T w = (D^2 - U^2) / (4 Z)``), so a line of delay ``i + f`` steps holds
  ``dt (sum of the last i samples of X^2 + f X_i^2) / (4 Z)`` per direction; its linear
  read-out at a fractional age loses ``f (1 - f) (X_i - X_{i+1})^2 / (4 Z)`` (a numerical
  dissipation, reported and shown to be small).

Then: input work (zero-order-hold torque) = kinetic energy of the drive and the bit + wave
energy in the lines + dissipated in the drive (C_ms), along the string (damping), at the
wall, at the bit (C_eb and bit-rock friction) and by the interpolation.
"""

import math

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.physics import Plant

DURATION_S, CHECK_S = 20.0, 0.1      # the lines' energy is summed every CHECK_S


def _torque(t):
    return 30000.0 + 6000.0 * math.sin(2 * math.pi * 0.37 * t) \
        + 3000.0 * math.copysign(1.0, math.sin(2 * math.pi * 0.11 * t))


def _trapz(t, f):
    return np.concatenate([[0.0], np.cumsum(0.5 * np.diff(t) * (f[1:] + f[:-1]))])


def _sample(plant, with_energy):
    """Powers (and, if asked, the lines' energy) at the plant's current step, from its waves."""
    lay, hist, x = plant.structure, plant.history, plant.state
    n, m, head = lay.n_lines, hist.shape[0], int(x[5])
    z, delay = lay.impedance, lay.delay_steps
    i = np.floor(delay).astype(int)
    f = delay - i
    cols = np.arange(n)

    def at(age, offset):
        return hist[(head - age) % m, cols + offset]

    down_i, down_i1, up_i, up_i1 = at(i, 0), at(i + 1, 0), at(i, n), at(i + 1, n)
    d, u = (1.0 - f) * down_i + f * down_i1, (1.0 - f) * up_i + f * up_i1
    loss = f * (1.0 - f) * ((down_i - down_i1) ** 2 + (up_i - up_i1) ** 2) / (4.0 * z)
    w_node = (hist[head, 1:n] - u[1:]) / (2.0 * z[1:])
    c_node = lay.node_damping[1:]
    wall = (d[:-1] - u[1:]) - (z[:-1] + z[1:] + c_node) * w_node
    w_rt, w_b = x[0], x[1]
    out = dict(w_rt=w_rt, w_b=w_b, loss=loss.sum(), node_damping=np.sum(c_node * w_node ** 2),
               node_wall=np.sum(wall * w_node),
               flow=(u[0] + z[0] * w_rt) * w_rt - (d[-1] - z[-1] * w_b) * w_b, lines=np.nan)
    assert np.all(wall * w_node >= -1e-9 * max(1.0, np.abs(wall).max())), "wall feeds power"
    if with_energy:
        ordered = hist[(head - np.arange(m)) % m] ** 2        # row a: squares of age a
        full = np.arange(m)[:, None] < i[None, :]            # ages 0 .. i-1 of each line
        held = (ordered[:, :n] + ordered[:, n:]) * full
        edge = f * (ordered[i, cols] + ordered[i, cols + n])
        out["lines"] = plant.dt_s * np.sum((held.sum(axis=0) + edge) / (4.0 * z))
    return out


def _bit_friction_nm(case, lay, w_b):
    """Sliding friction on the bit: Stribeck cutting torque plus its wall share."""
    if w_b == 0.0:
        return 0.0
    cutting = case.coulomb_friction_torque_nm + (case.static_friction_torque_nm
                                                 - case.coulomb_friction_torque_nm) \
        * math.exp(-case.friction_decay_s_rad * abs(w_b))
    return cutting, lay.bit_coulomb_nm


# (dt [s], bit inertia [kg m^2] or None for case 4's): the light bit at 1 ms is what the ends
# integrated against the line impedance allow (the earlier Heun ends needed dt <= 66 us)
@pytest.fixture(scope="module", params=[(1e-3, None), (2.5e-4, None), (1e-3, 1.0)],
                ids=["dt1ms", "dt0.25ms", "dt1ms-light-bit"])
def run(request):
    dt_s, bit_inertia = request.param
    case = load_case("case4").with_changes(string_damping_nm_s_rad_m=0.1)
    if bit_inertia is not None:
        case = case.with_changes(bit_inertia_kg_m2=bit_inertia)
    plant = Plant(case, "multi_section", dt_s)
    dt = plant.dt_s
    every = int(round(CHECK_S / dt))
    rows, torques = [_sample(plant, True)], []
    for k in range(int(round(DURATION_S / dt))):
        torques.append(_torque((k + 0.5) * dt))
        plant.step(torques[-1])
        rows.append(_sample(plant, (k + 1) % every == 0))
    cols = {key: np.array([r[key] for r in rows]) for key in rows[0]}
    cols["t"] = np.arange(len(rows)) * dt
    cols["torque"] = np.array(torques)
    return case, plant, cols


def test_input_work_is_dissipated_plus_stored(run):
    case, plant, s = run
    lay, dt, t = plant.structure, plant.dt_s, s["t"]
    w_rt, w_b = s["w_rt"], s["w_b"]
    work = np.concatenate([[0.0], np.cumsum(s["torque"] * 0.5 * (w_rt[1:] + w_rt[:-1]) * dt)])
    kinetic = 0.5 * case.drive_inertia_kg_m2 * w_rt ** 2 + 0.5 * case.bit_inertia_kg_m2 * w_b ** 2
    # the samples are the step's emissions: the lines' energy at t_n is half a step earlier
    lines = s["lines"] - 0.5 * dt * (s["flow"] - s["node_damping"] - s["node_wall"] - s["loss"])
    friction = [_bit_friction_nm(case, lay, w) for w in w_b]
    rock = np.array([0.0 if f == 0.0 else f[0] for f in friction]) * np.abs(w_b)
    bit_wall = np.array([0.0 if f == 0.0 else f[1] for f in friction]) * np.abs(w_b)
    parts = {
        "drive": _trapz(t, case.drive_damping_nm_s_rad * w_rt ** 2),
        "string damping": _trapz(t, lay.top_damping * w_rt ** 2 + s["node_damping"]
                                 + lay.bit_damping * w_b ** 2),
        "wall": _trapz(t, s["node_wall"] + bit_wall),
        "bit": _trapz(t, case.bha_damping_nm_s_rad * w_b ** 2 + rock),
        "interpolation": _trapz(t, s["loss"]),
    }
    residual = (work - kinetic - lines - sum(parts.values()))[np.isfinite(lines)]
    scale = work.max()
    report = (f"dt {dt:g} s: max |residual| {np.abs(residual).max() / scale:.2e} of the input "
              f"work {scale:.4g} J; parts (share of the work) " + ", ".join(
                  f"{k} {v[-1] / scale:.3g}" for k, v in parts.items())
              + f", kinetic {kinetic[-1] / scale:.3g}, lines {lines[-1] / scale:.3g}")
    assert np.abs(residual).max() < 1e-6 * scale, report   # measured 9e-8 (1 ms), 3e-9
    for name in ("drive", "string damping", "wall", "bit"):
        assert parts[name][-1] > 1e-2 * scale, report     # each term is there to be missed
    assert np.nanmax(lines) > 1e-3 * scale, report
    assert parts["interpolation"][-1] < 1e-4 * scale, report
    assert np.any(w_b == 0.0) and np.any(w_b > 0.0), "the run must stick and slip"
