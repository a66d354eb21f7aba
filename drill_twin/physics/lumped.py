"""The lumped two-inertia drill-string model (Eqs 1-4; docs/model.md, Lumped model).

    J_ms dw_rt/dt = T_rt - C_ms w_rt - K_dp phi - C_dp (w_rt - w_b)
    J_ds dw_b/dt  = K_dp phi + C_dp (w_rt - w_b) - C_eb w_b - T_fb
    dphi/dt       = w_rt - w_b

One fixed step is Heun's method (explicit trapezoid, 2nd order) with the friction mode frozen
over the step and explicit stick detection at its end (docs/model.md, Friction).
"""

import numpy as np

from drill_twin.compiled import njit
from drill_twin.physics.drive import TABLE_TORQUE
from drill_twin.physics.friction import bit_acceleration, slip_direction, sticks_at_crossing
from drill_twin.physics.layout import StateLayout

# state vector layout
W_RT, W_B, TWIST, TH_RT, TH_B, STUCK = range(6)
N_STATE = 6
LAYOUT = StateLayout(table_speed_rad_s=W_RT, bit_speed_rad_s=W_B, table_angle_rad=TH_RT,
                     bit_angle_rad=TH_B, bit_stuck=STUCK)
# parameter vector layout
J_MS, J_DS, K_DP, C_MS, C_DP, C_EB, T_SB, T_CB, GAMMA, DRIVE = range(10)


def lumped_parameters(case, drive: float = TABLE_TORQUE) -> np.ndarray:
    """Pack a :class:`~drill_twin.case.Case` into the kernel's parameter vector
    (``drive``: a :mod:`~drill_twin.physics.drive` code)."""
    return np.array([
        case.drive_inertia_kg_m2, case.lumped_bit_inertia_kg_m2, case.pipe_stiffness_nm_rad,
        case.drive_damping_nm_s_rad, case.pipe_damping_nm_s_rad, case.bha_damping_nm_s_rad,
        case.static_friction_torque_nm, case.coulomb_friction_torque_nm,
        case.friction_decay_s_rad, drive,
    ], dtype=np.float64)


def history_bytes(case, dt_s: float) -> float:
    """The lumped model keeps no wave history (a 2 x 1 placeholder array)."""
    return 16.0


def lumped_initial_state() -> np.ndarray:
    """At rest, untwisted, bit stuck."""
    x = np.zeros(N_STATE)
    x[STUCK] = 1.0
    return x


@njit
def _pipe_torque(p, w_rt, w_b, twist):
    return p[K_DP] * twist + p[C_DP] * (w_rt - w_b)


@njit
def _rates(p, table_torque_nm, direction, w_rt, w_b, twist):
    pipe = _pipe_torque(p, w_rt, w_b, twist)
    dw_rt = (table_torque_nm - p[C_MS] * w_rt - pipe) / p[J_MS]
    dw_b = bit_acceleration(direction, w_b, pipe - p[C_EB] * w_b, p[J_DS],
                            p[T_SB], p[T_CB], p[GAMMA])
    return dw_rt, dw_b


@njit
def lumped_step(x, p, drive_input, dt_s):
    """Advance the lumped state ``x`` in place by one step of ``dt_s``.

    ``drive_input``: the table torque T_rt [N m], or with a prescribed table speed
    (``p[DRIVE]``) the table speed at the end of the step [rad/s], which both Heun stages
    then use in place of the table's own predictor and corrector.
    """
    w_rt, w_b, twist = x[W_RT], x[W_B], x[TWIST]
    t_ab = _pipe_torque(p, w_rt, w_b, twist) - p[C_EB] * w_b
    d = slip_direction(x[STUCK] != 0.0, w_b, t_ab, p[T_SB])
    if d == 0.0:
        w_b = 0.0
    a_rt1, a_b1 = _rates(p, drive_input, d, w_rt, w_b, twist)
    w_rt_p = w_rt + dt_s * a_rt1
    speed_given = p[DRIVE] != TABLE_TORQUE
    if speed_given:
        w_rt_p = drive_input
    w_b_p = w_b + dt_s * a_b1
    twist_p = twist + dt_s * (w_rt - w_b)
    a_rt2, a_b2 = _rates(p, drive_input, d, w_rt_p, w_b_p, twist_p)
    w_rt_n = w_rt + 0.5 * dt_s * (a_rt1 + a_rt2)
    if speed_given:
        w_rt_n = drive_input
    w_b_n = w_b + 0.5 * dt_s * (a_b1 + a_b2)
    twist_n = twist + 0.5 * dt_s * ((w_rt - w_b) + (w_rt_p - w_b_p))
    stuck = d == 0.0
    if sticks_at_crossing(d, w_b_n, _pipe_torque(p, w_rt_n, 0.0, twist_n), p[T_SB]):
        w_b_n = 0.0
        stuck = True
    x[TH_RT] += 0.5 * dt_s * (w_rt + w_rt_n)
    x[TH_B] += 0.5 * dt_s * (w_b + w_b_n)
    x[W_RT] = w_rt_n
    x[W_B] = w_b_n
    x[TWIST] = twist_n
    x[STUCK] = 1.0 if stuck else 0.0


@njit
def lumped_outputs(x, p):
    """(surface pipe torque, torque on bit T_ab) [N m] for the state ``x``."""
    pipe = _pipe_torque(p, x[W_RT], x[W_B], x[TWIST])
    return pipe, pipe - p[C_EB] * x[W_B]
