"""The virtual downhole sensor: bit speed and torque on bit from the surface channels alone.

At the top of a lossless section the surface data give both travelling waves
(docs/model.md, Distributed-lumped model): the one emitted downwards ``d(t) = T_1 + xi w_rt`` and the one arriving from below
``a(t) = T_1 - xi w_rt``. One travel time tau further down, the same two waves give the
bottom of the section exactly:

    T_2(t) = (d(t - tau) + a(t + tau)) / 2,      w_2(t) = (d(t - tau) - a(t + tau)) / (2 xi)

so the estimate of the bottom at t needs the surface up to t + tau: it is available one
travel time late. That is a physical limit (the up-going wave carrying the bit's state needs
tau to reach the surface), not a filter lag. A junction below a section is inverted in place
(:mod:`drill_twin.observer.line`), then the next section the same way; the bit comes last:
T_ab = T_2 - C_eb w_b.

Fed sample k at time t_k, a section emits its bottom at t_k - tau, from ``a`` at t_k and ``d``
at t_k - 2 tau. The second is read from a ring of past ``d`` samples by linear interpolation
when 2 tau / dt is fractional; the sample times of every section's output stay a uniform grid
(shifted by tau), so the sections chain without resampling.

:class:`BitObserver` takes samples one at a time (what a live node calls);
:func:`estimate_bit` does whole arrays with numpy. Both evaluate the same floating-point
expressions in the same order, so they give identical numbers (a test checks it bit for bit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from drill_twin.observer.line import StringLine

# a sample may come this fraction of the period early or late (a clock's jitter, times
# rounded in a text file); beyond that it is a gap or irregular sampling
TIME_TOLERANCE = 0.1
# a delay within this many samples of a whole number is whole (round-off in tau / dt)
WHOLE_TOLERANCE = 1e-9


class SampleError(ValueError):
    """A surface sample the observer cannot use (NaN, out of order, a gap). The observer's
    state is unchanged; after a gap, :meth:`BitObserver.reset` starts it afresh."""


class BitEstimate(NamedTuple):
    """The bit at ``time_s`` (= the sample's time minus the travel time)."""

    time_s: float
    bit_speed_rad_s: float
    bit_torque_nm: float


@dataclass(frozen=True)
class BitEstimates:
    """Whole-run estimates: the bit at ``time_s`` (SI arrays)."""

    time_s: np.ndarray
    bit_speed_rad_s: np.ndarray
    bit_torque_nm: np.ndarray
    delay_s: float

    def __len__(self) -> int:
        return int(self.time_s.size)


@dataclass(frozen=True)
class _Plan:
    """Per section: impedance, 2 xi, the whole and fractional part of the delay 2 tau/dt,
    and the junction below it (damping, wall friction or None)."""

    xi: float
    two_xi: float
    whole: int
    w_new: float
    w_old: float
    damping: float
    wall: object


def _plans(line: StringLine, dt: float) -> list[_Plan]:
    plans = []
    below = list(line.junctions) + [None]
    for sec, junction in zip(line.sections, below):
        steps = 2.0 * sec.travel_time_s / dt
        if abs(steps - round(steps)) < WHOLE_TOLERANCE:     # round-off in tau / dt
            steps = float(round(steps))
        whole = int(math.floor(steps))
        frac = steps - whole
        damping = line.bit_damping_nm_s_rad if junction is None else junction.damping_nm_s_rad
        wall = None if junction is None else junction.wall
        plans.append(_Plan(float(sec.impedance_nm_s_rad), 2.0 * float(sec.impedance_nm_s_rad),
                           whole, 1.0 - frac, frac, float(damping), wall))
    return plans


class _SectionRing:
    """Past down-going waves of one section (ring buffer in a Python list: the fastest
    per-sample store in plain Python)."""

    __slots__ = ("plan", "ring", "size", "head", "count")

    def __init__(self, plan: _Plan):
        self.plan = plan
        self.size = plan.whole + 2
        self.ring = [0.0] * self.size
        self.head = -1
        self.count = 0


class BitObserver:
    """Streaming observer: ``push(t, table speed, surface torque)`` per surface sample.

    ``sample_period_s``: the spacing of the samples (they must come on that grid, within 10 %
    of it). ``push`` returns a :class:`BitEstimate` for ``t - delay_s`` once the history
    covers two travel times, else None; it raises :class:`SampleError` (state unchanged) for
    a non-finite value, a time not after the last one, or a gap.
    """

    def __init__(self, line: StringLine, sample_period_s: float):
        self.line = line
        self.sample_period_s = line.check_sample_period(sample_period_s)
        self.delay_s = line.travel_time_s
        self._surface_damping = float(line.surface_damping_nm_s_rad)
        self._plans = _plans(line, self.sample_period_s)
        self.reset()

    @property
    def warmup_samples(self) -> int:
        """Samples pushed before the first estimate comes out."""
        return sum(p.whole + 1 for p in self._plans)

    def reset(self) -> None:
        """Forget all history (say after a gap in the input)."""
        self._rings = [_SectionRing(p) for p in self._plans]
        self._last_t = None

    def _check(self, t, w, torque):
        if not (math.isfinite(t) and math.isfinite(w) and math.isfinite(torque)):
            raise SampleError(f"sample at t = {t!r} s has a non-finite value (table speed "
                              f"{w!r} rad/s, surface torque {torque!r} N m)")
        if self._last_t is not None:
            step = t - self._last_t
            dt = self.sample_period_s
            if step <= 0.0:
                raise SampleError(f"sample time {t!r} s is not after the previous one "
                                  f"({self._last_t!r} s)")
            if abs(step - dt) > TIME_TOLERANCE * dt:
                kind = "gap" if step > dt else "irregular sample interval"
                raise SampleError(f"{kind}: {step:.6g} s between the samples at "
                                  f"{self._last_t:.6g} s and {t:.6g} s (period {dt:.6g} s)")

    def push(self, time_s: float, table_speed_rad_s: float, surface_torque_nm: float):
        """Take one surface sample; return the :class:`BitEstimate` it completes, or None."""
        t, w, torque = float(time_s), float(table_speed_rad_s), float(surface_torque_nm)
        self._check(t, w, torque)
        self._last_t = t
        torque = torque - self._surface_damping * w
        for r in self._rings:
            p = r.plan
            d = torque + p.xi * w
            a = torque - p.xi * w
            head = r.head + 1
            if head == r.size:
                head = 0
            r.ring[head] = d
            r.head = head
            if r.count <= p.whole:
                r.count += 1
                return None
            i_new = head - p.whole
            if i_new < 0:
                i_new += r.size
            i_old = i_new - 1 if i_new > 0 else r.size - 1
            delayed = p.w_new * r.ring[i_new] + p.w_old * r.ring[i_old]
            torque = 0.5 * (delayed + a)
            w = (delayed - a) / p.two_xi
            torque = torque - p.damping * w
            if p.wall is not None:
                torque = torque - p.wall.torque_nm(w)
        return BitEstimate(t - self.delay_s, w, torque)


def _wall_torques(wall, w: np.ndarray) -> np.ndarray:
    band, f = wall.standstill_rad_s, wall.sliding_nm
    return np.where(w > band, f, np.where(w < -band, -f, 0.0))


class NodeHistory(NamedTuple):
    """The observer's reconstruction at one point of the string over a run: the surface,
    each junction, the bit. ``torque_above_nm`` is the torque of the line above the point
    (at the surface: the measured T_1), ``torque_below_nm`` the torque of the line below
    (at the bit: the torque on bit T_ab), ``time_s`` the times they refer to."""

    time_s: np.ndarray
    speed_rad_s: np.ndarray
    torque_above_nm: np.ndarray
    torque_below_nm: np.ndarray


def _checked_arrays(line, time_s, table_speed_rad_s, surface_torque_nm, sample_period_s):
    t = np.asarray(time_s, dtype=float)
    w = np.asarray(table_speed_rad_s, dtype=float)
    torque = np.asarray(surface_torque_nm, dtype=float)
    if not (t.shape == w.shape == torque.shape and t.ndim == 1):
        raise ValueError("time, table speed and surface torque must be 1-D arrays of one length")
    if sample_period_s is None:
        if t.size < 2:
            raise ValueError("need at least two samples to know the sample period")
        sample_period_s = (t[-1] - t[0]) / (t.size - 1)
    dt = line.check_sample_period(sample_period_s)
    plans = _plans(line, dt)
    need = sum(p.whole + 1 for p in plans)
    if t.size <= need:
        raise ValueError(f"the run has {t.size} samples ({t.size * dt:.4g} s); the observer "
                         f"needs more than {need} ({need * dt:.4g} s, two travel times of "
                         f"{line.travel_time_s:.4g} s) before its first estimate")
    return t, w, torque, plans


def string_profile(line: StringLine, time_s, table_speed_rad_s, surface_torque_nm,
                   sample_period_s: float | None = None) -> list[NodeHistory]:
    """The observer's reconstruction at every point of ``line`` from the surface down: the
    surface, each junction, the bit (:class:`NodeHistory` each; the last one is
    :func:`estimate_bit`'s). Point j refers to the times ``time_s`` minus the travel time
    down to it, from the first sample that completes it."""
    t, w, torque, plans = _checked_arrays(line, time_s, table_speed_rad_s, surface_torque_nm,
                                          sample_period_s)
    below = torque - float(line.surface_damping_nm_s_rad) * w
    out = [NodeHistory(t, w, torque, below)]
    first, delay, torque = 0, 0.0, below
    for sec, p in zip(line.sections, plans):
        d = torque + p.xi * w
        a = torque - p.xi * w
        start = p.whole + 1
        delayed = p.w_new * d[1:d.size - p.whole] + p.w_old * d[0:d.size - p.whole - 1]
        a = a[start:]
        above = 0.5 * (delayed + a)
        w = (delayed - a) / p.two_xi
        torque = above - p.damping * w
        if p.wall is not None:
            torque = torque - _wall_torques(p.wall, w)
        first += start
        delay += sec.travel_time_s
        out.append(NodeHistory(t[first:] - delay, w, above, torque))
    return out


def estimate_bit(line: StringLine, time_s, table_speed_rad_s, surface_torque_nm,
                 sample_period_s: float | None = None) -> BitEstimates:
    """The bit over a whole run of uniformly sampled surface channels (SI arrays).

    ``sample_period_s`` defaults to the mean spacing of ``time_s``. The result covers the
    times ``time_s[0] + tau`` to ``time_s[-1] - tau`` (one row per input sample after the
    first :attr:`BitObserver.warmup_samples`) and equals :class:`BitObserver`'s, sample for
    sample. The caller checks the input (:func:`drill_twin.observer.runs.load_surface_run`).
    """
    bit = string_profile(line, time_s, table_speed_rad_s, surface_torque_nm,
                         sample_period_s)[-1]
    t = np.asarray(time_s, dtype=float)
    return BitEstimates(t[t.size - bit.time_s.size:] - line.travel_time_s, bit.speed_rad_s,
                        bit.torque_below_nm, line.travel_time_s)
