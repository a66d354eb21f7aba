"""The lumped ends of the wave models (drive at the top, bit at the bottom), integrated
against the line impedance with the linear part exact.

An end of inertia ``J`` on a line of impedance ``Z`` with its own damping ``C`` obeys

    J dw/dt = g(t) - D w,      D = Z + C,      g = b(t) - F

with ``b`` the arriving wave (linear over a step, as the delay lines interpolate it) and ``F``
the bit-rock friction and the wall's share; at the drive ``g = T_rt - a``, the table torque
(held over the step) less the arriving up-wave. With ``g`` linear over the step between its
values at the two ends (``g0``, ``g1``) the solution is exact (exponential time
differencing; second order when ``g`` holds the friction, which is not linear in time):

    w1 = E w0 + P0 g0 + P1 g1,   E = exp(-x),  x = dt D / J,
    P0 + P1 = (1 - E) / D,       P1 = (1 - (1 - E) / x) / D

For a heavy end (``x`` small) the weights are the trapezoidal rule's (``P0 = P1 = dt/2J``);
as ``J -> 0`` they tend to ``E = P0 = 0, P1 = 1/D``: the algebraic limit ``D w1 = g1`` of a
massless end, which the same formula gives at ``J = 0``. Nothing in it bounds the step.

The bit's friction at the end of the step is implicit: ``w1 + P1 F(w1) = R`` with the known
``R = E w0 + P0 g0 + P1 b1``, set-valued at rest through the law's own stick decisions
(:mod:`drill_twin.physics.laws`: ``torque``, ``slip_direction``, ``sticks``): the bit is
held at zero while the torque that holding it requires, ``A = R / P1``, lies within the
law's static limits (``A = b1`` for a massless bit or one at rest at the step's start);
otherwise it slides, and its speed solves the scalar equation, which is monotone, so has one
root, while ``1 / P1 = D / psi(x)`` (``psi = 1 - (1 - E)/x``, from ``D`` at ``J = 0`` to
about ``2 J / dt`` for a heavy bit) exceeds the law's steepest negative slope:
:func:`bit_max_dt_s` is that step. A secant kept inside the bracket ``[0, |R|]`` solves it
to round-off. A sliding bit keeps sliding while its sliding solution keeps its direction
(the wall's static limit above its Coulomb one gives a band where both would do).
"""

import math

from drill_twin.compiled import njit, python_of
import drill_twin.physics.laws as laws

SERIES_BELOW = 0.1      # psi(x) by its series below this x (no cancellation)
MAX_ITER = 200
TINY_SPEED = 1e-300     # "just off zero" in a direction: the law's sliding torque at 0+


@njit
def psi(x):
    """1 - (1 - exp(-x)) / x, the implicit weight times D (0 at x = 0, 1 as x -> inf)."""
    if x < SERIES_BELOW:                    # sum of (-1)^(k+1) x^k / (k+1)!, k = 1..9
        return x * (1.0 / 2.0 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x * (
            1.0 / 120.0 - x * (1.0 / 720.0 - x * (1.0 / 5040.0 - x * (
                1.0 / 40320.0 - x * (1.0 / 362880.0 - x / 3628800.0))))))))
    return 1.0 - (-math.expm1(-x)) / x


@njit
def end_weights(inertia, damp, dt_s):
    """(E, P0, P1) of an end of ``inertia`` [kg m^2] on ``damp`` = D [N m s/rad] over
    ``dt_s`` (module doc); ``inertia`` 0 gives the algebraic limit (0, 0, 1/D)."""
    if inertia == 0.0:
        return 0.0, 0.0, 1.0 / damp
    x = dt_s * damp / inertia
    decay = -math.expm1(-x)                 # 1 - E, exact for small x
    p1 = psi(x) / damp
    return 1.0 - decay, decay / damp - p1, p1


@njit
def drive_end(torque_nm, w0, a0, a1, inertia, damp, dt_s):
    """The drive's speed at the end of the step: J dw/dt = T_rt - D w - a(t), exact for a
    torque held over the step and the arriving wave ``a`` linear between ``a0`` and ``a1``."""
    e, p0, p1 = end_weights(inertia, damp, dt_s)
    return e * w0 + p0 * (torque_nm - a0) + p1 * (torque_nm - a1)


@njit
def _sliding_torque(law, p, o, x, direction, speed, coulomb_nm):
    """Magnitude of the law's friction plus the wall's Coulomb share, sliding at ``speed``
    (> 0) in ``direction``."""
    return laws.torque(law, p, o, x, direction * speed) + coulomb_nm


@njit
def _slide(law, p, o, x, direction, r, p1, coulomb_nm, v0, t0):
    """The speed v > 0 of ``f(v) = v + P1 T(v) - d R = 0`` (``T``: the law's friction plus
    the wall's Coulomb share, sliding at ``v`` in ``direction``), or -1.0 if there is none
    (the bit cannot slide that way). ``v0``: a start (the speed at the step's start, or 0),
    ``t0``: ``T`` there. f rises (the root condition), so a secant from ``v0`` and its
    fixed-point image, kept inside the bracket the signs of f give, converges to round-off,
    most steps of a heavy bit in two evaluations of the law."""
    target = direction * r
    lo, hi = 0.0, max(target, 0.0)          # f(hi) >= 0: the torque is >= 0
    exists = False                          # a point with f < 0 seen: a root in (lo, hi]
    if v0 <= 0.0:                           # from rest: f(0+) decides at once
        v0 = 0.0
        t0 = _sliding_torque(law, p, o, x, direction, TINY_SPEED, coulomb_nm)
    f0 = v0 + p1 * t0 - target
    if f0 < 0.0:
        lo, exists = v0, True
    elif v0 == 0.0:
        return -1.0
    elif f0 == 0.0:
        return v0
    else:
        hi = min(hi, v0)
    v = target - p1 * t0                    # the fixed-point image of v0
    if not (lo < v < hi):
        v = 0.5 * (lo + hi)
    for _ in range(MAX_ITER):
        f = v + p1 * _sliding_torque(law, p, o, x, direction, v, coulomb_nm) - target
        if f == 0.0:
            return v
        if f < 0.0:
            lo, exists = v, True
        else:
            hi = v
            if not exists:                  # is there a root at all? f(0+) says
                t_rest = _sliding_torque(law, p, o, x, direction, TINY_SPEED, coulomb_nm)
                if p1 * t_rest - target >= 0.0:
                    return -1.0
                exists = True
        v_new = v - f * (v - v0) / (f - f0) if f != f0 else 0.5 * (lo + hi)
        if not (lo < v_new < hi):
            v_new = 0.5 * (lo + hi)
        if abs(v_new - v) <= 4.0e-16 * v or hi - lo <= 4.0e-16 * hi:
            return v_new
        v0, f0, v = v, f, v_new
    return v


@njit
def bit_end(p, o, x, was_stuck, w0, b0, b1, inertia, damp, static_nm, coulomb_nm, dt_s):
    """(speed at the end of the step, stuck) of the bit: J dw/dt = b(t) - D w - F, with the
    law's friction (law block at ``o``) plus the wall's share at the bit (``static_nm``,
    ``coulomb_nm``) implicit at the step's end (module doc). ``b0``, ``b1``: the arriving
    wave at the step's start and end."""
    law = int(p[o])
    if was_stuck or w0 == 0.0:
        # at rest: the rock holds b0 exactly (g0 = 0), so holding it at the end takes b1
        direction = laws.slip_direction(law, p, o, x, True, 0.0, b1, static_nm)
        if direction == 0.0:
            return 0.0, True
        _, _, p1 = end_weights(inertia, damp, dt_s)
        v = _slide(law, p, o, x, direction, p1 * b1, p1, coulomb_nm, 0.0, 0.0)
        return (direction * v, False) if v > 0.0 else (0.0, True)
    direction = 1.0 if w0 > 0.0 else -1.0
    e, p0, p1 = end_weights(inertia, damp, dt_s)
    t0 = _sliding_torque(law, p, o, x, direction, abs(w0), coulomb_nm)
    r = e * w0 + p0 * (b0 - direction * t0) + p1 * b1
    v = _slide(law, p, o, x, direction, r, p1, coulomb_nm, abs(w0), t0)
    if v > 0.0:
        return direction * v, False
    # it reached zero: held if the rock can stop it, A = R / P1, else it reverses
    if laws.sticks(law, p, o, x, direction, 0.0, r / p1, static_nm):
        return 0.0, True
    v = _slide(law, p, o, x, -direction, r, p1, coulomb_nm, 0.0, 0.0)
    return (-direction * v, False) if v > 0.0 else (0.0, True)


def bit_max_dt_s(inertia: float, damp: float, slope: float) -> float:
    """Largest step at which the bit's implicit equation has one root: ``D / psi(dt D / J)``
    above the law's steepest negative slope ``slope`` [N m s/rad]; inf when ``slope < D``
    (any step), 0 for a massless bit with ``slope >= D`` (no step: its speed is not unique)."""
    if slope < damp:
        return math.inf
    if inertia == 0.0:
        return 0.0
    target = damp / slope                    # psi(x) < target, psi increasing from 0 to 1
    weight = python_of(psi)                  # a check made in Python: no compiled code
    lo, hi = 0.0, 1.0
    while weight(hi) < target:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if weight(mid) < target:
            lo = mid
        else:
            hi = mid
    return lo * inertia / damp


def _below(limit: float, dt_s: float) -> str:
    """``limit`` with as few digits as show it below ``dt_s``."""
    for digits in range(4, 18):
        text = f"{limit:.{digits}g}"
        if float(text) < dt_s:
            return text
    return repr(limit)


def dt_advice(case, model: str, dt_s: float, travel_s: float, line: str, inertia: float,
              damp: float, inertia_key: str) -> str | None:
    """The message for a ``dt_s`` above a wave model's limit: the shortest line's travel time
    ``travel_s`` (of ``line``), or the bit's root condition (:func:`bit_max_dt_s`, for the
    bit of ``inertia`` on ``damp`` = impedance plus damping; ``inertia_key``: its case key)."""
    slope = laws.steepest_slope_nm_s_rad(case)
    bit_s = bit_max_dt_s(inertia, damp, slope)
    head = f"dt_s={dt_s:g} s is too large for {case.case_name} with the {model} model: "
    if bit_s == 0.0:
        return (f"{case.case_name} has no valid step with the {model} model: the bit-rock "
                f"law's friction falls with speed by up to {slope:.4g} N m s/rad, more than "
                f"the line impedance plus bit damping at the bit ({damp:.4g} N m s/rad), so a "
                f"massless bit's speed is not unique; give {inertia_key} a positive value")
    if dt_s > travel_s and travel_s <= bit_s:
        return (head + f"{line} is the shortest line, its wave travel time is "
                f"{travel_s:.4g} s, and a step must not exceed it; dt_s must be at most "
                f"{_below(travel_s, dt_s)} s")
    if dt_s > bit_s:
        return (head + f"the bit-rock law's friction falls with speed by up to {slope:.4g} "
                f"N m s/rad, more than the line impedance plus bit damping "
                f"({damp:.4g} N m s/rad) and a bit of {inertia:g} kg m^2 hold over one step "
                f"(the bit's speed would not be unique); dt_s must be at most "
                f"{_below(min(bit_s, travel_s), dt_s)} s")
    return None
