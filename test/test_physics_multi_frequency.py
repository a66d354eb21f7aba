"""First two torsional frequencies of a multi-section string: transfer matrices vs the model.

Derivation (STYLE lesson 14; no fitting). In a uniform section the twist angle theta(x) and
the torque T = -G Jp d(theta)/dx carried down it, at frequency w (k = w / c), are

    theta(x) = theta_0 cos kx - T_0 sin kx / (Z w),     T(x) = Z w theta_0 sin kx + T_0 cos kx

since G Jp k = Z w with the impedance Z = G Jp / c. So (theta, T) at the bottom of a section
is its transfer matrix [[cos kl, -sin kl / (Z w)], [Z w sin kl, cos kl]] times (theta, T) at
its top, and at a junction (massless, frictionless) theta and T are continuous: the string's
matrix is the product of its sections' matrices, surface first. The drive inertia J_1 at the
top takes T(0) from the string, J_1 theta_tt = -T(0), so T_0 = J_1 w^2 theta_0; the bit
inertia J_2 at the bottom receives T(L), J_2 theta_tt = T(L):

    f(w) = T(L) + J_2 w^2 theta(L) = 0     with theta_0 = 1, T_0 = J_1 w^2

whose positive roots are the free modes (f / w^2 drops the rigid-body root at w = 0).

The model: multi_section, undamped (C_ms = C_eb = c = 0), no bit-rock or wall friction, rung
by a short torque pulse for 400 s. The frequencies are the peaks of the surface torque's
spectrum (Hann window, 16-fold zero padding, parabolic interpolation of the log magnitude).
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from drill_twin.case import load_case
from drill_twin.physics import simulate

DURATION_S, DT_S, OUT_DT_S, PAD = 400.0, 1e-3, 0.01, 16
REL_TOL = 1e-6   # measured: 2.9e-8, 4.1e-9 (case 4); 3.6e-8, 2.9e-8 (case 2 sections)


def _transfer_residual(w, sections, j_top, j_bit, c):
    theta, torque = 1.0, j_top * w * w
    for length, z in sections:
        kl, zw = w * length / c, z * w
        theta, torque = (math.cos(kl) * theta - math.sin(kl) / zw * torque,
                         zw * math.sin(kl) * theta + math.cos(kl) * torque)
    return (torque + j_bit * w * w * theta) / (w * w)


def transfer_matrix_modes(sections, j_top, j_bit, c, n=2, w_max=60.0):
    """The first ``n`` roots of the frequency equation [rad/s]."""
    grid = np.linspace(1e-3, w_max, 60001)
    vals = np.array([_transfer_residual(w, sections, j_top, j_bit, c) for w in grid])
    idx = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[:n]
    return [brentq(_transfer_residual, grid[i], grid[i + 1], args=(sections, j_top, j_bit, c),
                   xtol=1e-13) for i in idx]


def _pulse(t):
    t = np.asarray(t, dtype=float)
    return np.where(t < 0.5, 5000.0 * np.sin(np.pi * t / 0.5) ** 2, 0.0)


def spectrum_peaks(t, y, n, floor=0.05):
    """The ``n`` lowest spectral peaks above ``floor`` of the largest (Hann side lobes are
    below 0.03), each refined by a parabola through the log magnitudes [rad/s]."""
    y = (y - y.mean()) * np.hanning(y.size)
    mag = np.abs(np.fft.rfft(y, n=PAD * y.size))
    step = 2.0 * math.pi / (PAD * y.size * (t[1] - t[0]))
    peaks = [i for i in range(1, mag.size - 1) if mag[i - 1] < mag[i] >= mag[i + 1]
             and mag[i] > floor * mag.max()][:n]
    out = []
    for i in peaks:
        a, b, c = np.log(mag[i - 1:i + 2])
        out.append((i + 0.5 * (a - c) / (a - 2.0 * b + c)) * step)
    return out


def _undamped(name):
    return load_case(name).with_changes(
        weight_on_bit_n=0.0, drive_damping_nm_s_rad=0.0, bha_damping_nm_s_rad=0.0,
        string_damping_nm_s_rad_m=0.0, wall_static_friction_coefficient=0.0,
        wall_coulomb_friction_coefficient=0.0)


@pytest.mark.parametrize("name", ["case4", "case2"])
def test_first_two_modes_match_the_transfer_matrix_equation(name):
    case = _undamped(name)
    sections = [(s.length_m, s.impedance_nm_s_rad) for s in case.sections]
    c = case.wave_speed_m_s
    expected = transfer_matrix_modes(sections, case.drive_inertia_kg_m2,
                                     case.bit_inertia_kg_m2, c)
    res = simulate(case, model="multi_section", table_torque_nm=_pulse, duration_s=DURATION_S,
                   dt_s=DT_S, output_dt_s=OUT_DT_S)
    after = res.time_s > 1.0
    measured = spectrum_peaks(res.time_s[after], res.surface_torque_nm[after], 2)
    errors = [m / e - 1.0 for m, e in zip(measured, expected)]
    report = f"expected {expected} rad/s, measured {measured}, relative errors {errors}"
    assert len(measured) == 2, report
    assert max(abs(e) for e in errors) < REL_TOL, report
    # the paper's D-L string (the pipe as a line, HWDP and collars lumped with the bit) has
    # other frequencies: the check can tell the multi-section answer from it
    lumped = transfer_matrix_modes(sections[:1], case.drive_inertia_kg_m2,
                                   case.bha_inertia_kg_m2 + case.bit_inertia_kg_m2, c)
    assert min(abs(lo / e - 1.0) for lo, e in zip(lumped, expected)) > 100 * REL_TOL, \
        (lumped, expected)


def test_the_frequency_equation_reduces_to_the_uniform_shaft():
    """One section: (mu_1 mu_2 z^2 - 1) sin z = (mu_1 + mu_2) z cos z (the D-L test's form)."""
    case = load_case("case2")
    j_dp, tau = case.pipe_inertia_kg_m2, case.wave_travel_time_s
    mu1, mu2 = case.drive_inertia_kg_m2 / j_dp, case.bha_inertia_kg_m2 / j_dp
    w = transfer_matrix_modes([(case.pipe_length_m, case.pipe_impedance_nm_s_rad)],
                              case.drive_inertia_kg_m2, case.bha_inertia_kg_m2,
                              case.wave_speed_m_s, n=2)
    for wi in w:
        z = wi * tau
        assert abs((mu1 * mu2 * z * z - 1.0) * math.sin(z) - (mu1 + mu2) * z * math.cos(z)) \
            < 1e-9 * (mu1 * mu2 * z * z)
