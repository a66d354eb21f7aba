"""First torsional frequency of the D-L model against the uniform-shaft frequency equation.

Derivation (no fitting). Take the pipe as a uniform shaft 0 <= x <= L with torque
``T = -G Jp d(theta)/dx``, wave speed ``c`` and impedance ``xi = G Jp / c``; a free mode is
``theta = (A cos kx + B sin kx) e^{i w t}`` with ``k = w / c``. The table inertia J_1 = J_ms sits
at x = 0 and the bit-side lump J_2 = J_eb at x = L, with no damping and no friction:

    x = 0:  J_1 theta_tt = -T(0)   ->   -J_1 w^2 A = G Jp k B      ->  B = -a A,  a = J_1 w / xi
    x = L:  J_2 theta_tt =  T(L)   ->   b (cos kL - a sin kL) = -(sin kL + a cos kL),  b = J_2 w / xi

so ``(a + b) cos kL + (1 - a b) sin kL = 0``. With ``z = w tau = kL`` and ``xi tau = J_dp``
(the pipe's inertia), ``a = mu_1 z`` and ``b = mu_2 z`` where ``mu_i = J_i / J_dp``:

    free bit:   (mu_1 mu_2 z^2 - 1) sin z = (mu_1 + mu_2) z cos z
    stuck bit (theta(L) = 0):   cos z = mu_1 z sin z

The first positive root gives ``w_1 = z_1 / tau``. The simulation is the D-L model with
C_ms = C_eb = 0 and no bit friction (W_ob = 0), or a bit held stuck (large W_ob, no Stribeck
decay), kicked by a smooth torque pulse; the frequency is measured from the zero crossings
of the free oscillation, linearly interpolated between samples.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from drill_twin.case import load_case
from drill_twin.physics import simulate

PULSE_S, PULSE_NM, DT_S = 4.0, 5000.0, 1e-3
REL_TOL = 5e-4   # measured: 3e-7 (case 1) to 1.3e-4 (case 3), limited by mode 2 leaking in


def _pulse(t):
    """A smooth (sin^2) torque kick, so that mostly the first mode rings afterwards."""
    t = np.asarray(t, dtype=float)
    return np.where(t < PULSE_S, PULSE_NM * np.sin(np.pi * t / PULSE_S) ** 2, 0.0)


def _first_root(f, upper=math.pi):
    """First positive root of ``f`` below ``upper``, bracketed on a fine grid."""
    z = np.linspace(1e-6, upper, 20001)
    v = f(z)
    i = np.flatnonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0]
    return brentq(f, z[i], z[i + 1], xtol=1e-14)


def _measured_frequency_rad_s(t, signal, after_s):
    """Mean angular frequency from upward zero crossings after ``after_s``."""
    sel = t > after_s
    t, s = t[sel], signal[sel] - np.mean(signal[sel])
    i = np.flatnonzero((s[:-1] < 0.0) & (s[1:] >= 0.0))
    crossings = t[i] - s[i] * (t[i + 1] - t[i]) / (s[i + 1] - s[i])
    assert crossings.size >= 8, "too few oscillation periods to measure"
    return 2.0 * math.pi * (crossings.size - 1) / (crossings[-1] - crossings[0])


def _undamped(name, **changes):
    return load_case(name).with_changes(drive_damping_nm_s_rad=0.0, bha_damping_nm_s_rad=0.0,
                                        **changes)


@pytest.mark.parametrize("name, duration_s", [("case1", 40.0), ("case2", 80.0),
                                              ("case3", 160.0)])
def test_free_bit_frequency_matches_the_shaft_equation(name, duration_s):
    c = _undamped(name, weight_on_bit_n=0.0)
    mu1 = c.drive_inertia_kg_m2 / c.pipe_inertia_kg_m2
    mu2 = c.bha_inertia_kg_m2 / c.pipe_inertia_kg_m2
    z1 = _first_root(lambda z: (mu1 * mu2 * z * z - 1.0) * np.sin(z) - (mu1 + mu2) * z * np.cos(z))
    expected = z1 / c.wave_travel_time_s
    res = simulate(c, model="distributed", table_torque_nm=_pulse, duration_s=duration_s,
                   dt_s=DT_S)
    # the rigid-body spin cancels in the twist rate w_rt - w_b; the first mode remains
    measured = _measured_frequency_rad_s(res.time_s, res.table_speed_rad_s - res.bit_speed_rad_s,
                                         PULSE_S)
    assert measured == pytest.approx(expected, rel=REL_TOL)
    # the 2-DOF estimate (J_ds) differs by 0.25 % (case 1) to 1.7 % (case 3): the tolerance
    # is tight enough to tell the distributed answer from it
    two_dof = math.sqrt(c.pipe_stiffness_nm_rad * (1.0 / c.drive_inertia_kg_m2
                                                   + 1.0 / c.lumped_bit_inertia_kg_m2))
    assert abs(two_dof / expected - 1.0) > 4 * REL_TOL


def test_stuck_bit_frequency_matches_the_clamped_shaft_equation():
    c = _undamped("case2", weight_on_bit_n=4.0e5, friction_decay_s_rad=0.0)
    mu1 = c.drive_inertia_kg_m2 / c.pipe_inertia_kg_m2
    z1 = _first_root(lambda z: np.cos(z) - mu1 * z * np.sin(z), upper=math.pi / 2)
    expected = z1 / c.wave_travel_time_s
    res = simulate(c, model="distributed", table_torque_nm=_pulse, duration_s=150.0, dt_s=DT_S)
    assert np.all(res.bit_speed_rad_s == 0.0), "the bit must stay stuck for this check"
    assert np.abs(res.bit_torque_nm).max() < c.static_friction_torque_nm
    measured = _measured_frequency_rad_s(res.time_s, res.table_speed_rad_s, PULSE_S)
    assert measured == pytest.approx(expected, rel=REL_TOL)


def test_lumped_model_frequency_is_the_two_inertia_value():
    """The lumped model, undamped and frictionless: w = sqrt(K (1/J_ms + 1/J_ds))."""
    c = _undamped("case2", weight_on_bit_n=0.0, pipe_damping_nm_s_rad=0.0)
    expected = math.sqrt(c.pipe_stiffness_nm_rad * (1.0 / c.drive_inertia_kg_m2
                                                    + 1.0 / c.lumped_bit_inertia_kg_m2))
    res = simulate(c, model="lumped", table_torque_nm=_pulse, duration_s=80.0, dt_s=DT_S)
    measured = _measured_frequency_rad_s(res.time_s, res.table_speed_rad_s - res.bit_speed_rad_s,
                                         PULSE_S)
    assert measured == pytest.approx(expected, rel=1e-4)
