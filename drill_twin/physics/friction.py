"""Bit-rock friction: the Stribeck cutting torque and the Karnopp stick/slip switch.

Eqs 6-8 of the paper as read in docs/model.md (Typos in the paper): ``mu_b(w) = mu_cb + (mu_sb - mu_cb)
exp(-gamma_b |w|)`` (the paper's ``exp(-gamma_b / w)`` is a typo). A fixed-step integrator
needs explicit stick detection, so the switch is split in two decisions:

* :func:`slip_direction` at the start of a step: stay stuck, break free, or keep sliding;
* :func:`sticks_at_crossing` at the end of a step in which the bit speed reached zero.
"""

import math

from drill_twin.compiled import njit


@njit
def cutting_torque_nm(speed_rad_s, static_nm, coulomb_nm, decay_s_rad):
    """Sliding friction magnitude T_cb(w) = R_b W_ob mu_b(w) [N m] (Eqs 6, 8)."""
    return coulomb_nm + (static_nm - coulomb_nm) * math.exp(-decay_s_rad * abs(speed_rad_s))


@njit
def slip_direction(stuck, bit_speed_rad_s, applied_torque_nm, static_nm):
    """Direction of bit motion for this step: 0 stuck, +1 or -1 sliding (Karnopp, Eq 7).

    A stuck bit (or one exactly at rest) stays stuck while ``|T_ab| <= T_sb``; beyond that it
    breaks free in the direction of ``T_ab``. Breakaway friction is ``T_sb sign(T_ab)``, which
    is the sliding law at zero speed, so a breaking-free bit is a sliding bit from here on.
    """
    if stuck or bit_speed_rad_s == 0.0:
        if abs(applied_torque_nm) <= static_nm:
            return 0.0
        return 1.0 if applied_torque_nm > 0.0 else -1.0
    return 1.0 if bit_speed_rad_s > 0.0 else -1.0


@njit
def bit_acceleration(direction, bit_speed_rad_s, applied_torque_nm, inertia_kg_m2,
                     static_nm, coulomb_nm, decay_s_rad):
    """dw_b/dt for a bit sliding in ``direction`` (0 means stuck, so zero)."""
    if direction == 0.0:
        return 0.0
    friction = direction * cutting_torque_nm(bit_speed_rad_s, static_nm, coulomb_nm, decay_s_rad)
    return (applied_torque_nm - friction) / inertia_kg_m2


@njit
def sticks_at_crossing(direction, new_bit_speed_rad_s, applied_torque_at_rest_nm, static_nm):
    """True if a sliding bit reached or crossed zero this step and static friction holds it."""
    if direction == 0.0:
        return False
    if new_bit_speed_rad_s * direction > 0.0:
        return False
    return abs(applied_torque_at_rest_nm) <= static_nm
