"""The observer over several line sections joined by junctions, against a forward model
written here: lossless delay lines of whole-step delays joined by massless scattering nodes
(Kelly-Lochbaum) with a damper and Coulomb wall friction, the table speed prescribed at the
top, a bit lump with damping and a known load at the bottom.

The model solves each node exactly: with the arriving waves d_in (from above) and a_in
(from below), the node's balance is d_in - a_in - (xi_a + xi_b + c) w = F_wall, so the node
stands still while |d_in - a_in| <= F_s (and then F_wall = d_in - a_in), and slides otherwise
with F_wall = F_c sign(w).

What the observer must do, in numbers: a lossless or damped junction is inverted exactly
(round-off); a sliding wall node exactly; while a wall node stands still it transmits an
unknown torque F (|F| <= F_s) and the observer assumes 0, so below it the estimate is off by
exactly dT_2(t) = (F(t - tau) + F(t + tau))/2, dw_b(t) = (F(t - tau) - F(t + tau))/(2 xi)
(tau, xi: the section below the node), and nowhere else.
"""

import math

import numpy as np
import pytest

from drill_twin.observer import (BitObserver, Junction, LineSection, StringLine, WallFriction,
                                 estimate_bit)

DT = 1e-3
DELAYS = (180, 120)                 # steps per section: tau = 0.18 s and 0.12 s
XI = (297.1, 520.0)                 # N m s/rad: drill pipe, then a stiffer section
J_BIT, C_BIT = 331.0, 50.0


def _table_speed(t):
    return 1.2 * np.sin(2.1 * t) + 0.4 * np.sin(6.3 * t + 0.5) + 0.3


def _load(t):
    return 800.0 + 300.0 * np.sin(0.9 * t)


def forward(n_steps, damping=0.0, wall=None):
    """Surface samples (t, w_top, T_1), the bit truth (w_b, T_ab) on the same grid, and the
    wall torque F at the node per step (0 when it slides... is F_c sign w then)."""
    (d1, d2), (xa, xb) = DELAYS, XI
    down1, up1 = np.zeros(n_steps + d1), np.zeros(n_steps + d1)    # index k + d1 = step k
    down2, up2 = np.zeros(n_steps + d2), np.zeros(n_steps + d2)
    t = np.arange(n_steps) * DT
    w_top = _table_speed(t)
    torque_top, w_bit, t_ab, f_wall, node_w = (np.zeros(n_steps) for _ in range(5))
    w_b = 0.0
    for k in range(n_steps):
        a_top = up1[k]                             # emitted at the node d1 steps ago
        torque_top[k] = a_top + xa * w_top[k]
        down1[k + d1] = torque_top[k] + xa * w_top[k]
        d_in, a_in = down1[k], up2[k]              # arriving at the node now
        push = d_in - a_in
        if wall is not None and abs(push) <= wall.static_nm:
            w, f = 0.0, push
        else:
            f_c = 0.0 if wall is None else wall.sliding_nm * math.copysign(1.0, push)
            w = (push - f_c) / (xa + xb + damping)
            f = f_c
        above, below = d_in - xa * w, a_in + xb * w
        up1[k + d1] = above - xa * w
        down2[k + d2] = below + xb * w
        f_wall[k], node_w[k] = f, w
        b = down2[k]                               # arriving at the bit now
        t2 = b - xb * w_b
        w_bit[k], t_ab[k] = w_b, t2 - C_BIT * w_b
        up2[k + d2] = t2 - xb * w_b
        w_b += DT / J_BIT * (t2 - C_BIT * w_b - _load(t[k]))
    return t, w_top, torque_top, w_bit, t_ab, f_wall, node_w


def _line(damping=0.0, wall=None):
    sections = tuple(LineSection(xi, d * DT, f"s{i}") for i, (xi, d) in
                     enumerate(zip(XI, DELAYS)))
    return StringLine(sections, (Junction(damping, wall),), C_BIT, "two sections")


def _estimate(line, t, w_top, torque_top):
    est = estimate_bit(line, t, w_top, torque_top, DT)
    k = np.rint(est.time_s / DT).astype(int)
    assert np.abs(est.time_s - k * DT).max() < 1e-9
    return est, k


@pytest.mark.parametrize("damping", [0.0, 120.0])
def test_lossless_and_damped_junctions_invert_exactly(damping):
    t, w_top, torque_top, w_bit, t_ab, _, _ = forward(6000, damping)
    assert np.ptp(w_bit) > 0.5 and np.ptp(t_ab) > 200           # the bit really moves
    est, k = _estimate(_line(damping), t, w_top, torque_top)
    assert est.delay_s == pytest.approx(sum(DELAYS) * DT)
    assert np.abs(est.bit_speed_rad_s - w_bit[k]).max() < 1e-9
    assert np.abs(est.bit_torque_nm - t_ab[k]).max() < 1e-7


def test_sliding_wall_friction_is_inverted_and_a_standing_node_costs_exactly_its_torque():
    wall = WallFriction(sliding_nm=150.0, static_nm=220.0)
    t, w_top, torque_top, w_bit, t_ab, f_wall, node_w = forward(8000, 30.0, wall)
    standing = node_w == 0.0
    assert 0.05 < standing.mean() < 0.6                 # the node sticks, and slides too
    est, k = _estimate(_line(30.0, wall), t, w_top, torque_top)
    lag = DELAYS[1]                                     # tau of the section below the node
    unknown = np.where(standing, f_wall, 0.0)           # what the observer cannot see
    d_up, d_down = unknown[k - lag], unknown[k + lag]
    expect_w = (d_up - d_down) / (2 * XI[1])
    expect_t2 = (d_up + d_down) / 2
    e_w = est.bit_speed_rad_s - w_bit[k]
    e_t = est.bit_torque_nm - t_ab[k]
    assert np.abs(e_w - expect_w).max() < 1e-9
    assert np.abs(e_t - (expect_t2 - C_BIT * expect_w)).max() < 1e-7
    # exact wherever neither wave passed the node while it stood
    clean = (d_up == 0.0) & (d_down == 0.0)
    assert clean.mean() > 0.2 and np.abs(e_w[clean]).max() < 1e-9
    # bounded by the static limit elsewhere: |dT_2| <= F_s, |dw_b| <= F_s / xi
    assert np.abs(expect_t2).max() <= wall.static_nm + 1e-9
    assert np.abs(e_w).max() <= wall.static_nm / XI[1] + 1e-9
    assert np.abs(e_w).max() > 0.1 * wall.static_nm / XI[1]     # the error is real


def test_junction_count_must_match_sections():
    with pytest.raises(ValueError, match="junctions"):
        StringLine((LineSection(300.0, 0.1), LineSection(300.0, 0.1)), (), 0.0)
    with pytest.raises(ValueError, match="impedance"):
        LineSection(-1.0, 0.1)


def test_streaming_equals_batch_through_junctions_and_wall_friction():
    wall = WallFriction(sliding_nm=150.0, static_nm=220.0)
    t, w_top, torque_top, *_ = forward(3000, 30.0, wall)
    line = _line(30.0, wall)
    obs = BitObserver(line, DT)
    got = [e for e in (obs.push(a, b, c) for a, b, c in zip(t.tolist(), w_top.tolist(),
                                                             torque_top.tolist())) if e]
    batch = estimate_bit(line, t, w_top, torque_top, DT)
    assert len(got) == len(batch) == t.size - obs.warmup_samples
    assert np.array_equal(np.array(got), np.column_stack([batch.time_s, batch.bit_speed_rad_s,
                                                          batch.bit_torque_nm]))
