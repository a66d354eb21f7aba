"""How sensor noise on the surface channels propagates into the bit estimate.

Without wall friction the observer is linear in the samples: each estimate is a weighted sum
of past and present table speeds and surface torques. White noise of standard deviation
``s_w`` on the speed and ``s_T`` on the torque therefore gives estimates whose noise has the
standard deviation ``sqrt(s_T^2 sum(g_T^2) + s_w^2 sum(g_w^2))``, where ``g_T`` and ``g_w``
are the estimator's responses to a unit impulse on each channel (time invariance turns one
impulse response into every estimate's weights). For one section this is, with
``s^2 = s_T^2 + xi^2 s_w^2`` and ``r = (1 - g)^2 + g^2`` (g the fractional part of
2 tau/dt, so r is 1 on a whole number of samples and 1/2 at worst):

    std(w_b) = s sqrt(1 + r) / (2 xi),     std(T_2) = s sqrt(1 + r) / 2

Torque noise dominates the speed estimate: 50 N m on the surface torque alone is
50 / (sqrt(2) 297) = 0.12 rad/s (1.1 rpm) on the bit of the shipped cases.
"""

from __future__ import annotations

from dataclasses import replace
from typing import NamedTuple

import numpy as np

from drill_twin.observer.inversion import estimate_bit
from drill_twin.observer.line import Junction, StringLine


class EstimateNoise(NamedTuple):
    """Standard deviations of the estimates' noise."""

    bit_speed_rad_s: float
    bit_torque_nm: float


def estimate_noise(line: StringLine, sample_period_s: float, speed_noise_rad_s: float,
                   torque_noise_nm: float) -> EstimateNoise:
    """Noise of :func:`~drill_twin.observer.estimate_bit`'s output for white, independent
    noise of the given standard deviations on the table speed and the surface torque.

    Wall friction is left out (it is the one nonlinear element: noise near a standing node
    also flips its assumed wall torque)."""
    linear = replace(line, junctions=tuple(Junction(j.damping_nm_s_rad) for j in line.junctions))
    dt = line.check_sample_period(sample_period_s)
    n = 2 * int(np.ceil(2 * line.travel_time_s / dt)) + 2 * len(line.sections) + 8
    t = np.arange(n) * dt
    impulse, zero = np.zeros(n), np.zeros(n)
    impulse[n // 2] = 1.0
    var_w = var_t = 0.0
    for speed, torque, sigma in ((impulse, zero, speed_noise_rad_s),
                                 (zero, impulse, torque_noise_nm)):
        g = estimate_bit(linear, t, speed, torque, dt)
        var_w += sigma ** 2 * float(np.sum(g.bit_speed_rad_s ** 2))
        var_t += sigma ** 2 * float(np.sum(g.bit_torque_nm ** 2))
    return EstimateNoise(float(np.sqrt(var_w)), float(np.sqrt(var_t)))
