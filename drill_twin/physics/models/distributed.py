"""The distributed-lumped (hybrid) model: the drill pipe as a lossless torsional line.

Eq 21 with ``w(s) = coth(s tau)`` is exactly two travelling waves
(docs/model.md, Distributed-lumped model):

    T_1(t) - xi w_rt(t) = T_2(t - tau) - xi w_b(t - tau)     up-going wave, arrives at the top
    T_2(t) + xi w_b(t)  = T_1(t - tau) + xi w_rt(t - tau)    down-going wave, arrives at the bit

With the arriving waves ``a(t) = [T_2 - xi w_b](t - tau)`` and ``b(t) = [T_1 + xi w_rt](t - tau)``
each end sees a damper ``xi`` plus a known input, so the model is two ODEs plus two delay lines:

    J_ms dw_rt/dt = T_rt - (C_ms + xi) w_rt - a(t)
    J_eb dw_b/dt  = b(t) - (xi + C_eb) w_b - T_fb,     T_ab = b(t) - (xi + C_eb) w_b

The delay lines are ring buffers of the emitted waves, sampled every step and read at age tau
with linear interpolation. Cost O(1) per step at any depth; memory O(tau/dt). Each end is
integrated against the damper ``xi`` with its linear part exact and the bit's friction
implicit (:mod:`.wave_ends`): any inertia, a massless bit included, at any ``dt <= tau``
(the waves it reads at the step's end are known history), unless the law's friction falls
faster with speed than the bit's damper and inertia can hold (``max_dt_s``).
"""

import math

import numpy as np

from drill_twin.compiled import njit
import drill_twin.physics.laws as laws
from drill_twin.physics.drive import TABLE_TORQUE
from drill_twin.physics.models.ring import wrap as _wrap
from drill_twin.physics.models.contract import Model, StateLayout
from drill_twin.physics.models.distributed_remap import remap_waves
from drill_twin.physics.models import wave_ends as ends

# state vector layout (then the bit-rock law's own state, if it keeps any)
W_RT, W_B, TH_RT, TH_B, STUCK, HEAD = range(6)
N_STATE = 6
LAYOUT = StateLayout(table_speed_rad_s=W_RT, bit_speed_rad_s=W_B, table_angle_rad=TH_RT,
                     bit_angle_rad=TH_B, bit_stuck=STUCK)
# parameter vector layout: then the law block (laws.law_block) at LAW, and the drive code last
J_MS, J_EB, XI, C_MS, C_EB, DELAY_STEPS, LAW = range(7)
# history rows: waves emitted at the top (going down) and at the bottom (going up)
DOWN, UP = 0, 1


def distributed_parameters(case, dt_s: float, drive: float = TABLE_TORQUE) -> np.ndarray:
    """Pack a case into the kernel's parameter vector (the delay is in steps of ``dt_s``;
    ``drive``: a :mod:`~drill_twin.physics.drive` code)."""
    return np.concatenate([
        [case.drive_inertia_kg_m2, case.bha_inertia_kg_m2, case.pipe_impedance_nm_s_rad,
         case.drive_damping_nm_s_rad, case.bha_damping_nm_s_rad,
         case.wave_travel_time_s / dt_s],
        laws.law_block(case, N_STATE, LAYOUT), [drive]]).astype(np.float64)


def history_length(delay_steps: float) -> int:
    """Ring-buffer length that holds every sample up to age ``delay_steps + 1``."""
    return int(math.floor(delay_steps)) + 2


def history_bytes(case, dt_s: float) -> float:
    """Bytes of the wave history at ``dt_s``: two rings of ``tau/dt + 2`` doubles (a float,
    so the memory budget can refuse an absurd size before anything is allocated)."""
    steps = case.wave_travel_time_s / dt_s
    return 2.0 * 8.0 * (math.floor(steps) + 2) if math.isfinite(steps) else math.inf


def distributed_initial_state(delay_steps: float, case=None) -> tuple[np.ndarray, np.ndarray]:
    """At rest, untwisted, bit stuck: zero waves everywhere in the pipe."""
    x = np.zeros(N_STATE + (0 if case is None else laws.state_size(case)))
    x[STUCK] = 1.0
    return x, np.zeros((2, history_length(delay_steps)))


def _initial(case, dt_s, p):
    return distributed_initial_state(p[DELAY_STEPS], case)


def _steady(case, dt_s, p, speed, torque):
    """Table and bit at ``speed``, the pipe uniformly carrying ``torque``."""
    x, hist = _initial(case, dt_s, p)
    xi = p[XI]
    x[W_RT] = x[W_B] = speed
    x[STUCK] = 1.0 if speed == 0.0 else 0.0
    hist[DOWN, :] = torque + xi * speed
    hist[UP, :] = torque - xi * speed
    return x, hist


def _from_waves(case, dt_s: float, table_speed_rad_s: float, bit_speed_rad_s: float,
                down, up, modes=None):
    """A D-L (state, history) from the waves along its one line, the pipe (the contract's
    ``from_waves``: ``down(0, ages_s)`` / ``up(0, ages_s)`` emitted at the top / at the bit)."""
    x, hist = distributed_initial_state(case.wave_travel_time_s / dt_s, case)
    ages = np.arange(hist.shape[1]) * dt_s
    hist[DOWN, (-np.arange(ages.size)) % ages.size] = down(0, ages)   # head 0 = age 0
    hist[UP, (-np.arange(ages.size)) % ages.size] = up(0, ages)
    x[W_RT], x[W_B] = table_speed_rad_s, bit_speed_rad_s
    x[STUCK] = 1.0 if bit_speed_rad_s == 0.0 else 0.0
    x[HEAD] = 0
    return x, hist


def max_dt_s(case) -> float:
    """The wave travel time (both ends read known history), and the step below which the
    bit's implicit equation has one root (:func:`.wave_ends.bit_max_dt_s`: any step unless
    the law's steepest negative slope exceeds ``xi + C_eb``). The drive end is linear and
    exact: it sets no limit; neither does a small inertia."""
    return min(case.wave_travel_time_s, ends.bit_max_dt_s(
        case.bha_inertia_kg_m2, case.pipe_impedance_nm_s_rad + case.bha_damping_nm_s_rad,
        laws.steepest_slope_nm_s_rad(case)))


def _dt_advice(case, dt_s: float) -> str | None:
    """Which of the two limits ``dt_s`` breaks, in the user's terms."""
    return ends.dt_advice(case, "distributed", dt_s, case.wave_travel_time_s, "the pipe",
                          case.bha_inertia_kg_m2,
                          case.pipe_impedance_nm_s_rad + case.bha_damping_nm_s_rad,
                          "bha_inertia_kg_m2")


def _remap(old_case, new_case, dt_s, x, hist, old_p, new_p):
    """The torque and speed profiles along the pipe, re-sampled to the new travel time and
    re-split into waves with the new impedance (:mod:`.distributed_remap`)."""
    hist, x[HEAD] = remap_waves(hist, int(x[HEAD]), old_p[DELAY_STEPS], old_p[XI],
                                new_p[DELAY_STEPS], new_p[XI])
    return x, hist


@njit
def _delayed(hist, row, head, age_steps):
    """Wave value ``age_steps`` (>= 0, fractional) older than the sample at ``head``.

    Linear interpolation between the two stored samples around that age.
    """
    m = hist.shape[1]
    i0 = int(math.floor(age_steps))
    f = age_steps - i0
    j = _wrap(head - i0, m)
    return (1.0 - f) * hist[row, j] + f * hist[row, _wrap(j - 1, m)]


@njit
def arriving_waves(x, hist, p):
    """(a, b): the up-going wave at the top and the down-going wave at the bit, now [N m]."""
    head = int(x[HEAD])
    return _delayed(hist, UP, head, p[DELAY_STEPS]), _delayed(hist, DOWN, head, p[DELAY_STEPS])


@njit
def distributed_step(x, hist, p, u, dt_s):
    """Advance the D-L state ``x`` and wave history ``hist`` in place by one step.

    ``u[0]``: the table torque T_rt [N m], or with a prescribed table speed (the drive mode,
    ``p[-1]``) the table speed at the end of the step [rad/s].

    The ends are integrated against the pipe's impedance with their linear part exact and
    the bit's friction implicit at the step's end (:mod:`.wave_ends`), from the arriving
    waves at the step's start (age ``tau``: a0, b0) and end (age ``tau - dt``: a1, b1), both
    already in the history since ``dt <= tau``.
    """
    head = int(x[HEAD])
    m = hist.shape[1]
    # ring slots of ages i0 + 1, i0 and i0 - 1 around the delay tau/dt = i0 + f
    i0 = int(math.floor(p[DELAY_STEPS]))
    f = p[DELAY_STEPS] - i0
    j_mid = _wrap(head - i0, m)
    j_old = _wrap(j_mid - 1, m)
    j_new = _wrap(j_mid + 1, m)
    a0 = (1.0 - f) * hist[UP, j_mid] + f * hist[UP, j_old]
    b0 = (1.0 - f) * hist[DOWN, j_mid] + f * hist[DOWN, j_old]
    a1 = (1.0 - f) * hist[UP, j_new] + f * hist[UP, j_mid]
    b1 = (1.0 - f) * hist[DOWN, j_new] + f * hist[DOWN, j_mid]
    drive_input = u[0]
    w_rt, w_b = x[W_RT], x[W_B]
    if p[p.size - 1] != TABLE_TORQUE:  # the table's speed is given; the bit's end is unchanged
        w_rt_n = drive_input
    else:
        w_rt_n = ends.drive_end(drive_input, w_rt, a0, a1, p[J_MS], p[C_MS] + p[XI], dt_s)
    stuck_before = x[STUCK] != 0.0
    if stuck_before:
        w_b = 0.0
    w_b_n, stuck = ends.bit_end(p, LAW, x, stuck_before, w_b, b0, b1, p[J_EB],
                                p[XI] + p[C_EB], 0.0, 0.0, dt_s)
    x[TH_RT] += 0.5 * dt_s * (w_rt + w_rt_n)
    x[TH_B] += 0.5 * dt_s * (w_b + w_b_n)
    x[W_RT] = w_rt_n
    x[W_B] = w_b_n
    x[STUCK] = 1.0 if stuck else 0.0
    head = _wrap(head + 1, m)
    hist[DOWN, head] = a1 + 2.0 * p[XI] * w_rt_n   # T_1 + xi w_rt, emitted at the top
    hist[UP, head] = b1 - 2.0 * p[XI] * w_b_n      # T_2 - xi w_b, emitted at the bit
    x[HEAD] = head
    laws.advance(int(p[LAW]), p, LAW, x, w_b_n, dt_s)


@njit
def distributed_outputs(x, hist, p):
    """(surface pipe torque T_1, torque on bit T_ab) [N m] for the current state."""
    a, b = arriving_waves(x, hist, p)
    return p[XI] * x[W_RT] + a, b - (p[XI] + p[C_EB]) * x[W_B]


MODEL = Model(name="distributed", layout=LAYOUT, step=distributed_step,
              outputs=distributed_outputs,
              parameters=distributed_parameters, initial=_initial, steady=_steady,
              history_bytes=history_bytes, max_dt_s=max_dt_s, dt_advice=_dt_advice,
              remap=_remap, from_waves=_from_waves, law_offset=lambda p: LAW, inversion="pipe",
              overrides_used=("bha_inertia_kg_m2",),
              key_notes={"pipe_damping_nm_s_rad": "C_dp belongs to the lumped model; the "
                                                  "distributed pipe is lossless"},
              description="the paper's distributed-lumped model: the pipe as two delay lines")
