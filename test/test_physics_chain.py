"""The delay-line D-L model against an N-segment lumped chain of the same pipe.

The chain is written here from scratch (its own right-hand side, its own RK4 integrator and
its own stick handling); nothing of ``drill_twin.physics`` is used for it. The D-L line is
lossless, so the chain has no pipe damping: the table lump is ``J_ms``, the bit lump
``J_eb``, and the pipe's inertia ``J_dp`` is spread over the N+1 chain nodes (half a segment
at each end), joined by N springs of ``N K_dp``. As N grows the chain tends to the continuous
pipe, so its difference from the D-L model must shrink towards zero
(docs/model.md, Verification).

Stick handling here is event location, not the core's end-of-step test: each RK4 step is
tried in the current friction mode (stuck, or sliding forwards/backwards); if the mode's
guard changes sign within the step (the bit speed reaches zero while sliding, or the torque
on a stuck bit exceeds T_sb), the switching instant is found by regula falsi on the sub-step
length, the state is advanced exactly there, the mode switches (Karnopp, Eq 7) and the rest
of the step is taken in the new mode.
"""

import math

import numba
import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.physics import simulate

DURATION_S, DT_S, SUBSTEPS = 20.0, 1e-3, 4
STICK_SLIP_NM, SMOOTH_NM = 9250.0, 13700.0   # ~50 rpm (stick-slip) and ~150 rpm (smooth)
SEGMENTS = (8, 16, 32, 64)
# chain parameters
K, M, J_TOP, J_BOT, C_TOP, C_BOT, T_SB, T_CB, GAMMA = range(9)


@numba.njit(cache=True)
def _chain_rhs(y, n, mode, torque, prm, dy):
    """y = [twist_0..twist_{n-1}, w_0..w_n]; node 0 is the table, node n the bit."""
    k, m = prm[K], prm[M]
    for i in range(n):
        dy[i] = y[n + i] - y[n + i + 1]
    dy[n] = (torque - prm[C_TOP] * y[n] - k * y[0]) / (prm[J_TOP] + 0.5 * m)
    for i in range(1, n):
        dy[n + i] = k * (y[i - 1] - y[i]) / m
    if mode == 0:
        dy[2 * n] = 0.0
    else:
        w = y[2 * n]
        friction = mode * (prm[T_CB] + (prm[T_SB] - prm[T_CB]) * math.exp(-prm[GAMMA] * abs(w)))
        dy[2 * n] = (k * y[n - 1] - prm[C_BOT] * w - friction) / (prm[J_BOT] + 0.5 * m)


@numba.njit(cache=True)
def _rk4(y, n, mode, torque, prm, h, out):
    k1, k2, k3, k4 = np.empty(y.size), np.empty(y.size), np.empty(y.size), np.empty(y.size)
    _chain_rhs(y, n, mode, torque, prm, k1)
    _chain_rhs(y + 0.5 * h * k1, n, mode, torque, prm, k2)
    _chain_rhs(y + 0.5 * h * k2, n, mode, torque, prm, k3)
    _chain_rhs(y + h * k3, n, mode, torque, prm, k4)
    out[:] = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@numba.njit(cache=True)
def _guard(y, n, mode, prm):
    """Positive while the friction mode holds; its zero is the switching instant."""
    if mode == 0:
        return prm[T_SB] - abs(prm[K] * y[n - 1])   # torque on the stuck bit vs T_sb
    return mode * y[2 * n]                            # bit speed in the sliding direction


@numba.njit(cache=True)
def _chain_run(n, prm, torque, h, n_steps):
    """(table speed, bit speed) at every step of ``h`` from rest with the bit stuck."""
    y = np.zeros(2 * n + 1)
    trial, at = np.empty_like(y), np.empty_like(y)
    out = np.empty((n_steps + 1, 2))
    mode = 0
    for j in range(n_steps):
        out[j, 0], out[j, 1] = y[n], y[2 * n]
        rest = h
        for _ in range(16):
            _rk4(y, n, mode, torque, prm, rest, trial)
            g_hi = _guard(trial, n, mode, prm)
            if g_hi > 0.0:
                y[:] = trial
                break
            lo, g_lo, hi, side, t = 0.0, _guard(y, n, mode, prm), rest, 0, 0.0
            for _ in range(60):           # Illinois regula falsi on the sub-step length
                t = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
                _rk4(y, n, mode, torque, prm, t, at)
                g = _guard(at, n, mode, prm)
                if abs(g) < 1e-11 or hi - lo < 1e-15:
                    break
                if g > 0.0:
                    lo, g_lo = t, g
                    if side == 1:
                        g_hi *= 0.5
                    side = 1
                else:
                    hi, g_hi = t, g
                    if side == -1:
                        g_lo *= 0.5
                    side = -1
            y[:] = at
            rest -= t
            torque_on_bit = prm[K] * y[n - 1]
            if mode != 0:
                y[2 * n] = 0.0            # the bit reached zero speed
                if abs(torque_on_bit) <= prm[T_SB]:
                    mode = 0              # static friction holds it
                    continue
            mode = 1 if torque_on_bit > 0.0 else -1   # breaks free (or reverses)
            if rest <= 0.0:
                break
    out[n_steps, 0], out[n_steps, 1] = y[n], y[2 * n]
    return out


def chain_speeds(case, n, torque_nm, duration_s, h_s):
    prm = np.zeros(9)
    prm[K], prm[M] = n * case.pipe_stiffness_nm_rad, case.pipe_inertia_kg_m2 / n
    prm[J_TOP], prm[J_BOT] = case.drive_inertia_kg_m2, case.bha_inertia_kg_m2
    prm[C_TOP], prm[C_BOT] = case.drive_damping_nm_s_rad, case.bha_damping_nm_s_rad
    prm[T_SB], prm[T_CB] = case.static_friction_torque_nm, case.coulomb_friction_torque_nm
    prm[GAMMA] = case.friction_decay_s_rad
    return _chain_run(n, prm, float(torque_nm), h_s, int(round(duration_s / h_s)))


def _rms(a, b, scale):
    return float(np.sqrt(np.mean((a - b) ** 2)) / scale)


@pytest.fixture(scope="module")
def case2():
    return load_case("case2")


@pytest.mark.parametrize("torque_nm, regime", [(STICK_SLIP_NM, "stick_slip"),
                                               (SMOOTH_NM, "smooth")])
def test_chain_converges_to_the_delay_line_model(case2, torque_nm, regime):
    dl = simulate(case2, model="distributed", table_torque_nm=torque_nm,
                  duration_s=DURATION_S, dt_s=DT_S)
    assert dl.summary().regime == regime
    scale = float(np.mean(dl.table_speed_rad_s))
    bit, table = [], []
    for n in SEGMENTS:
        speeds = chain_speeds(case2, n, torque_nm, DURATION_S, DT_S / SUBSTEPS)[::SUBSTEPS]
        table.append(_rms(speeds[:, 0], dl.table_speed_rad_s, scale))
        bit.append(_rms(speeds[:, 1], dl.bit_speed_rad_s, scale))
    lumped = simulate(case2, model="lumped", table_torque_nm=torque_nm,
                      duration_s=DURATION_S, dt_s=DT_S)
    model_gap = _rms(lumped.bit_speed_rad_s, dl.bit_speed_rad_s, scale)
    report = f"bit {bit}, table {table}, lumped-vs-D-L {model_gap:.3g}"
    assert all(b2 < b1 for b1, b2 in zip(bit, bit[1:])), report
    assert all(t2 < t1 for t1, t2 in zip(table, table[1:])), report
    assert bit[0] / bit[-1] > 8.0, report          # about first order or better in 1/N
    assert bit[-1] < 1e-3 and table[-1] < 1e-3, report   # < 0.1 % of the mean speed
    assert bit[-1] < 0.05 * model_gap, report      # far closer than the 2-DOF model is


def test_chain_itself_is_converged_in_its_time_step(case2):
    """The reference must not carry its own integration error into the comparison."""
    n = SEGMENTS[-1]
    coarse = chain_speeds(case2, n, STICK_SLIP_NM, DURATION_S, DT_S / SUBSTEPS)[::SUBSTEPS]
    fine = chain_speeds(case2, n, STICK_SLIP_NM, DURATION_S, DT_S / (2 * SUBSTEPS))[::2 * SUBSTEPS]
    scale = float(np.mean(coarse[:, 0]))
    assert _rms(coarse[:, 1], fine[:, 1], scale) < 1e-5
