"""The autodriller's default gains and limits from a case (SI), with their formulas.

The plant the autodriller sees (docs/control.md, Autodriller: the tuning rule). Quasi-static
(slow against the string's axial and torsional modes), with the hook load H = K_a e and the
weight on bit W = W_s - H (the buoyed weight W_s less what the hook holds):

    dW/dt = K_a (V_0 - V(W))

``K_a`` the string's axial spring in series with the hook's (:func:`axial_stiffness_n_m`),
``V(W)`` the rate of
penetration the bit makes under ``W``. With the rgd law at the table speed Omega,
``V(W) = Omega (W - a sigma l) / (2 pi a zeta eps)`` while cutting, so the weight drills off
(the block held) with the time constant

    tau_d = 2 pi a zeta eps / (K_a Omega)                                [s]

and the plant is first order: gain ``K_a tau_d`` [N per m/s] and time constant tau_d. The
IMC (pole-cancelling) PI for a closed-loop time constant T_c:

    Kp = 1 / (K_a T_c)  [m/s per N],     Ki = Kp / tau_d  [m/s^2 per N]

which gives the closed loop W/W_ref = 1 / (1 + s T_c). ``Kp`` does not depend on the rock:
off bottom, or on a bit that does not cut (V = 0), the plant is the integrator K_a and the
same Kp gives the same T_c. ``T_c`` defaults to 20 s: an autodriller settles in tens of
seconds, and a loop this slow does not chase the weight-on-bit swing of each stick-slip or
axial-vibration cycle (periods of 0.1 s to 10 s). The weight is low-passed with a
twentieth of T_c (1 s), as weight indicators are damped: it takes the chatter out of the
proportional path and shifts the closed loop's response by about a twentieth of T_c.
"""

from __future__ import annotations

import math

DEFAULT_TIME_CONSTANT_S = 20.0
DEFAULT_MAX_BLOCK_SPEED_M_S = 100.0 / 3600.0     # 100 m/h
RAMP_TIME_S = 10.0              # the default acceleration: 0 to max block speed in 10 s
OVERPULL_FACTOR = 1.1           # default hook-load limit: 10 % over the string's weight
WOB_LIMIT_ROP_FACTOR = 2.0      # ROP mode: the WOB limit is the WOB at twice the set-point
FILTER_FRACTION = 0.05          # the weight's low-pass: a twentieth of T_c (1 s at 20 s)


def _needs_rgd(case, what: str) -> None:
    from drill_twin.physics.laws import law_of

    if law_of(case).NAME != "rgd":
        raise ValueError(f"{what} needs the rgd bit-rock law (the weight on bit that drills "
                         f"a rate of penetration); {case.case_name} has {law_of(case).NAME}")


def axial_stiffness_n_m(case) -> float:
    """K_a: the string's axial spring, every section's ``l / (E A)`` in series, and the
    hook's [N/m]: what a driller reads off the pipe tables (``case.sections``; the lumped
    model's own spring carries the drill pipe alone, 0.1 % stiffer in case 5)."""
    compliance = sum(s.length_m / (case.youngs_modulus_pa * math.pi / 4.0
                                   * (s.outer_diameter_m ** 2 - s.inner_diameter_m ** 2))
                     for s in case.sections)
    if case.hook_stiffness_n_m > 0.0:
        compliance += 1.0 / case.hook_stiffness_n_m
    return 1.0 / compliance


def off_bottom_hook_load_n(case) -> float:
    """The hook load of the string hanging at rest off bottom: its buoyed weight W_s [N]
    (a vertical string; the zero of the driller's weight indicator)."""
    return sum(s.buoyed_weight_n_m * s.length_m for s in case.sections)


def cutting_stiffness_n_m(case) -> float:
    """a zeta eps: the weight on bit per metre of depth of cut per revolution [N/m]."""
    return case.bit_radius_m * case.rgd_force_ratio * case.rgd_intrinsic_specific_energy_pa


def steady_weight_on_bit_n(case, rop_m_s: float, speed_rad_s: float) -> float:
    """The rgd law's weight on bit drilling steadily at ``rop_m_s`` and ``speed_rad_s``:
    ``a zeta eps 2 pi V / Omega + a sigma l`` [N]."""
    from drill_twin.physics.laws.rgd import contact_limit_n

    _needs_rgd(case, "the steady weight on bit")
    if not speed_rad_s > 0:
        raise ValueError(f"the bit must turn to drill, got {speed_rad_s!r} rad/s")
    return cutting_stiffness_n_m(case) * 2.0 * math.pi * rop_m_s / speed_rad_s \
        + contact_limit_n(case)


def drill_off_time_s(case, speed_rad_s: float) -> float:
    """tau_d = 2 pi a zeta eps / (K_a Omega): how fast the weight drills off with the block
    held [s] (what a drill-off test measures)."""
    _needs_rgd(case, "the drill-off time")
    if not speed_rad_s > 0:
        raise ValueError(f"the drill-off time needs a turning bit, got {speed_rad_s!r} rad/s")
    return 2.0 * math.pi * cutting_stiffness_n_m(case) / (axial_stiffness_n_m(case)
                                                         * speed_rad_s)


def autodriller_gains(case, mode: str, speed_rad_s: float, rop_setpoint_m_s: float = 0.0,
                      time_constant_s: float = DEFAULT_TIME_CONSTANT_S) -> dict:
    """The default gains and limits (module docstring); ``speed_rad_s``: the table-speed
    set-point the torque law holds, for the drill-off time."""
    if not (time_constant_s > 0 and math.isfinite(time_constant_s)):
        raise ValueError(f"time_constant_s must be a positive number of seconds, got "
                         f"{time_constant_s!r}")
    k_a = axial_stiffness_n_m(case)
    kp = 1.0 / (k_a * time_constant_s)
    hang = off_bottom_hook_load_n(case)
    out = {"kp_m_s_n": kp, "ki_m_s2_n": kp / drill_off_time_s(case, speed_rad_s),
           "max_block_speed_m_s": DEFAULT_MAX_BLOCK_SPEED_M_S,
           "max_pickup_speed_m_s": 0.0,
           "max_block_acceleration_m_s2": DEFAULT_MAX_BLOCK_SPEED_M_S / RAMP_TIME_S,
           "max_hook_load_n": OVERPULL_FACTOR * hang,
           "off_bottom_hook_load_n": hang,
           "weight_filter_s": FILTER_FRACTION * time_constant_s}
    out["max_weight_on_bit_n"] = steady_weight_on_bit_n(
        case, WOB_LIMIT_ROP_FACTOR * rop_setpoint_m_s, speed_rad_s) if mode == "rop" \
        else math.inf
    return out
