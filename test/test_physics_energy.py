"""Energy bookkeeping on damped, frictionless runs with a time-varying table torque.

Input work = dissipated + kinetic + stored, at every sample, for both models.

Lumped model (Eqs 1-2): stored is the spring, ``K_dp phi^2 / 2``; dissipation is
``C_ms w_rt^2 + C_eb w_b^2 + C_dp (w_rt - w_b)^2``.

D-L model: the pipe's energy. Power into the pipe at the top is ``T_1 w_rt`` and out of it at
the bottom ``T_2 w_b``. With the waves ``D = T + xi w`` (going down) and ``U = T - xi w``
(going up), ``T w = (D^2 - U^2) / (4 xi)`` at either end. The down-wave leaving the top
reaches the bottom unchanged a travel time tau later, and the up-wave leaving the bottom
reaches the top tau later (Eq 21 in wave form), so everything that went in and has not yet
come out is the energy of the waves emitted during the last tau:

    E_pipe(t) = integral over [t - tau, t] of (D_top^2 + U_bottom^2) / (4 xi) ds

(the same as the integral of (GJp)^-1 T^2/2 + rho Jp w^2/2 along the pipe). Everything here
is computed from the result's arrays only: T_1 is ``surface_torque_nm`` and
``T_2 = bit_torque_nm + C_eb w_b`` (T_ab = T_2 - C_eb w_b).
"""

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.physics import simulate

DURATION_S, DT_S = 30.0, 1e-3


def _torque(t):
    """A non-trivial input: a mean, a sine and a square wave [N m]."""
    return 8000.0 + 4000.0 * np.sin(2 * np.pi * 0.37 * t) \
        + 2000.0 * np.sign(np.sin(2 * np.pi * 0.11 * t))


def _cumtrapz(t, f):
    return np.concatenate([[0.0], np.cumsum(0.5 * np.diff(t) * (f[1:] + f[:-1]))])


def _input_work(res):
    """The table torque is held over each step (zero-order hold): sum T_k (w_k + w_k+1)/2 dt."""
    t, w, u = res.time_s, res.table_speed_rad_s, res.table_torque_nm
    return np.concatenate([[0.0], np.cumsum(u[:-1] * 0.5 * (w[1:] + w[:-1]) * np.diff(t))])


@pytest.fixture(scope="module")
def case():
    return load_case("case2").with_changes(weight_on_bit_n=0.0)   # frictionless, damped


@pytest.fixture(scope="module", params=[DT_S, DT_S / 4])
def dl_run(request, case):
    return simulate(case, model="distributed", table_torque_nm=_torque,
                    duration_s=DURATION_S, dt_s=request.param)


def _pipe_waves(case, res):
    xi = case.pipe_impedance_nm_s_rad
    w_rt, w_b = res.table_speed_rad_s, res.bit_speed_rad_s
    t1 = res.surface_torque_nm
    t2 = res.bit_torque_nm + case.bha_damping_nm_s_rad * w_b
    return t1 + xi * w_rt, t1 - xi * w_rt, t2 + xi * w_b, t2 - xi * w_b


def test_distributed_energy_balance(case, dl_run):
    res, xi, tau = dl_run, case.pipe_impedance_nm_s_rad, case.wave_travel_time_s
    t, w_rt, w_b = res.time_s, res.table_speed_rad_s, res.bit_speed_rad_s
    d_top, _, _, u_bottom = _pipe_waves(case, res)
    emitted = _cumtrapz(t, (d_top ** 2 + u_bottom ** 2) / (4.0 * xi))
    pipe = emitted - np.interp(t - tau, t, emitted, left=0.0)
    dissipated = _cumtrapz(t, case.drive_damping_nm_s_rad * w_rt ** 2
                           + case.bha_damping_nm_s_rad * w_b ** 2)
    kinetic = 0.5 * case.drive_inertia_kg_m2 * w_rt ** 2 + 0.5 * case.bha_inertia_kg_m2 * w_b ** 2
    work = _input_work(res)
    residual = work - dissipated - kinetic - pipe
    tol = 1e-6 * work.max()
    assert np.abs(residual).max() < tol
    # each term is far above the tolerance: dropping or mis-scaling any one would show
    for part in (dissipated, kinetic, pipe):
        assert part.max() > 100 * tol
    # the wave formula is the pipe's energy: it equals the net power that went into the pipe
    t1 = res.surface_torque_nm
    t2 = res.bit_torque_nm + case.bha_damping_nm_s_rad * w_b
    flux = _cumtrapz(t, t1 * w_rt - t2 * w_b)
    assert np.abs(flux - pipe).max() < tol


def test_distributed_waves_cross_the_pipe_unchanged_in_one_travel_time(case, dl_run):
    """Eq 21 in wave form, checked on the outputs: D at the bit(t) = D at the top(t - tau)."""
    res, tau = dl_run, case.wave_travel_time_s
    t = res.time_s
    d_top, u_top, d_bottom, u_bottom = _pipe_waves(case, res)
    scale = np.abs(d_top).max()
    late = t >= tau
    assert np.abs(d_bottom - np.interp(t - tau, t, d_top, left=0.0))[late].max() < 1e-9 * scale
    assert np.abs(u_top - np.interp(t - tau, t, u_bottom, left=0.0))[late].max() < 1e-9 * scale
    # before the first arrival the far end has seen nothing: the line starts at rest
    assert np.abs(d_bottom[~late]).max() < 1e-9 * scale


@pytest.mark.parametrize("dt_s", [DT_S, DT_S / 4])
def test_lumped_energy_balance(case, dt_s):
    res = simulate(case, model="lumped", table_torque_nm=_torque, duration_s=DURATION_S,
                   dt_s=dt_s)
    t, w_rt, w_b = res.time_s, res.table_speed_rad_s, res.bit_speed_rad_s
    twist = res.table_angle_rad - res.bit_angle_rad
    dissipated = _cumtrapz(t, case.drive_damping_nm_s_rad * w_rt ** 2
                           + case.bha_damping_nm_s_rad * w_b ** 2
                           + case.pipe_damping_nm_s_rad * (w_rt - w_b) ** 2)
    kinetic = 0.5 * case.drive_inertia_kg_m2 * w_rt ** 2 \
        + 0.5 * case.lumped_bit_inertia_kg_m2 * w_b ** 2
    spring = 0.5 * case.pipe_stiffness_nm_rad * twist ** 2
    work = _input_work(res)
    residual = work - dissipated - kinetic - spring
    tol = 1e-6 * work.max()
    assert np.abs(residual).max() < tol
    for part in (dissipated, kinetic, spring):
        assert part.max() > 100 * tol
    # the torque on the bit is the spring-damper torque minus the BHA damping (T_ab)
    t_ab = case.pipe_stiffness_nm_rad * twist + case.pipe_damping_nm_s_rad * (w_rt - w_b) \
        - case.bha_damping_nm_s_rad * w_b
    assert np.abs(res.bit_torque_nm - t_ab).max() < 1e-6 * np.abs(t_ab).max()
