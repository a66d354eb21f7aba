"""The Stribeck bit-rock law with the Karnopp stick/slip switch (the paper's, the default).

Eqs 6-8 of the paper as read in docs/model.md (Typos in the paper): the sliding friction is
``T_cb(w) = R_b W_ob mu_b(w)`` with ``mu_b(w) = mu_cb + (mu_sb - mu_cb) exp(-gamma_b |w|)``
(the paper's ``exp(-gamma_b / w)`` is a typo), the static limit ``T_sb = R_b W_ob mu_sb``.
A fixed-step integrator needs explicit stick detection, so the switch is split in two
decisions (:mod:`drill_twin.physics.laws.karnopp`): the slip direction at the start of a
step, and whether a bit that reached zero speed sticks at its end.

The law's block in a model's parameter vector (after the two slots every law has,
:mod:`drill_twin.physics.laws`): ``T_SB, T_CB, GAMMA``.
"""

from __future__ import annotations

import math

import numpy as np

from drill_twin.compiled import njit
from drill_twin.physics.laws import karnopp

NAME = "stribeck"
# The law's parameters are the paper's, keys of every case file and so of the schema itself
# (drill_twin/case/schema.py: weight_on_bit_n, bit_radius_m, static_friction_coefficient,
# coulomb_friction_coefficient, friction_decay_s_rad); it declares no keys of its own.
CASE_KEYS = ()
LIVE_KEYS = ("weight_on_bit_n", "static_friction_coefficient",     # those a running
             "coulomb_friction_coefficient", "friction_decay_s_rad")  # simulation may change
N_STATE = 0                # the law keeps no state of its own
# the law's parameters, after the law block's two common slots (id, state offset)
T_SB, T_CB, GAMMA = 2, 3, 4
N_PARAMS = 3


def parameters(case, layout=None) -> np.ndarray:
    """The law's parameters from ``case``: (T_sb, R_b W_ob mu_cb, gamma_b); the model's
    state ``layout`` is not needed (the law reads only the bit speed)."""
    return np.array([case.static_friction_torque_nm, case.coulomb_friction_torque_nm,
                     case.friction_decay_s_rad], dtype=np.float64)


def normal_torque_slots(case) -> tuple[tuple[int, ...], tuple[float, ...]]:
    """(slots of the law's block, coefficients): the parameters that are a friction
    coefficient times the bit's normal torque ``R_b W_ob`` (T_sb and R_b W_ob mu_cb), so that
    a run driven by a measured weight on bit sets them at each step to ``R_b W(t) mu``."""
    return (T_SB, T_CB), (case.static_friction_coefficient,
                          case.coulomb_friction_coefficient)


def steepest_slope_nm_s_rad(case) -> float:
    """The steepest negative slope of the sliding friction, ``max -dT_cb/dw`` [N m s/rad]:
    ``(T_sb - R_b W_ob mu_cb) gamma_b`` at zero speed. It acts as a negative damper on the
    bit, so the dt limit of every model counts it among the bit's rates."""
    return (case.static_friction_torque_nm - case.coulomb_friction_torque_nm) \
        * case.friction_decay_s_rad


def steady_torque_nm(case, speed_rad_s: float) -> float:
    """The friction magnitude of a bit sliding steadily at ``speed_rad_s`` [N m]."""
    return cutting_torque_nm(speed_rad_s, case.static_friction_torque_nm,
                             case.coulomb_friction_torque_nm, case.friction_decay_s_rad)


def friction_coefficient(case, speed_rad_s: float) -> float:
    """mu_b(w) = mu_cb + (mu_sb - mu_cb) exp(-gamma_b |w|) (Eq 8)."""
    mu_s, mu_c = case.static_friction_coefficient, case.coulomb_friction_coefficient
    return mu_c + (mu_s - mu_c) * math.exp(-case.friction_decay_s_rad * abs(speed_rad_s))


@njit
def cutting_torque_nm(speed_rad_s, static_nm, coulomb_nm, decay_s_rad):
    """Sliding friction magnitude T_cb(w) = R_b W_ob mu_b(w) [N m] (Eqs 6, 8)."""
    return coulomb_nm + (static_nm - coulomb_nm) * math.exp(-decay_s_rad * abs(speed_rad_s))


def sliding_fit(speed_rad_s, torque_nm, normal_nm: float, mu_static: float, gamma_grid):
    """(damping, mu_cb, gamma_b) of ``torque = damping w + normal mu_b(w)`` for a bit sliding
    forwards (least squares, linear in damping and mu_cb for each gamma_b of the grid, mu_sb
    given): the equation-error estimate a calibration starts from."""
    best = None
    for gamma in gamma_grid:
        e = np.exp(-gamma * speed_rad_s)
        a = np.column_stack([speed_rad_s, normal_nm * (1.0 - e)])
        coef, *_ = np.linalg.lstsq(a, torque_nm - normal_nm * mu_static * e, rcond=None)
        ss = float(np.sum((a @ coef - (torque_nm - normal_nm * mu_static * e)) ** 2))
        if best is None or ss < best[0]:
            best = (ss, gamma, coef)
    _, gamma, (damping, mu_c) = best
    return damping, mu_c, gamma


# --- the compiled law: the functions the models' kernels call (docs/model.md) ---
@njit
def torque(p, o, x, speed_rad_s):
    """Friction magnitude of a bit sliding at ``speed_rad_s`` [N m]."""
    return cutting_torque_nm(speed_rad_s, p[o + T_SB], p[o + T_CB], p[o + GAMMA])


@njit
def slip_direction(p, o, x, stuck, speed_rad_s, applied_nm, held_nm):
    """0 stuck, +1/-1 sliding for this step; ``held_nm``: static torque the model adds at
    the bit (say wall friction) to the law's own limit."""
    return karnopp.slip_direction(stuck, speed_rad_s, applied_nm, p[o + T_SB] + held_nm)


@njit
def sticks(p, o, x, direction, new_speed_rad_s, applied_at_rest_nm, held_nm):
    """True if a bit sliding in ``direction`` reached zero speed and stays stuck."""
    return karnopp.sticks_at_crossing(direction, new_speed_rad_s, applied_at_rest_nm,
                                      p[o + T_SB] + held_nm)


@njit
def advance(p, o, x, speed_rad_s, dt_s):
    """The law's own state after a step: none."""
    return None
