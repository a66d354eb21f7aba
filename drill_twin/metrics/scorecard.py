"""The controller scorecard: metrics of one run and the ranking over runs (pure numpy).

All metrics are over the scored window ``W``: the samples with ``t >= start_s`` (a scenario's
``score_from_s``); samples are uniform in time, so a mean over samples is a time average.
Symbols: bit speed w_b, set-point w_set, surface pipe torque T_s, applied table torque T_rt,
table angle th_rt, table-torque limit T_max = n T_m,max.

=============================  ==============================================================
``severity``                   ours (as :func:`drill_twin.metrics.summarize`): (max w_b - min
                               w_b) / (2 mean w_b) over all of W
``windowed_severity_mean``     Simulator4nDOF's stick-slip index: SSI_i = (max - min) /
                               (2 mean) of w_b over the 20 s window of samples ending at
                               sample i, for every i whose window lies in W; the mean of SSI_i
                               (their AverageStickSlipIndex); ``..._max`` is the largest SSI_i
``stick_fraction``             share of samples with ``|w_b| <= stick_band_rad_s``
``suppression_s``              per event e (the run's start and each scenario event) at t_e,
                               until the next event (or the end) t_n: 0 if the bit never sticks
                               in [t_e, t_n); else t_last - t_e, t_last the last stuck sample,
                               provided the bit then stays free for ``hold_s`` (t_n - t_last >=
                               hold_s); otherwise inf (not suppressed)
``speed_error_rms_rad_s``      sqrt(mean((w_b - w_set)^2))
``surface_torque_rms_nm``      sqrt(mean(T_s^2)); ``surface_torque_peak_nm``: max |T_s|
``drive_energy_j``             sum over consecutive samples of T_rt,i (th_rt,i+1 - th_rt,i):
                               the table drive's net work (exact when the torque is held
                               between samples, as it is between control updates)
``torque_limit_fraction``      share of samples with ``|T_rt| >= T_max (1 - 1e-9)``

``longest_stick_s``            the longest stretch of consecutive stuck samples in W (samples
                               times the sample period)
``rop_mean_m_s``               axial dynamics: mean(V_b), the bit's axial velocity (down
                               positive), over W: the mean rate of penetration
``wob_error_rms_n``            axial, with a WOB set-point W_set (the autodriller's):
                               sqrt(mean((W - W_set)^2)), W the weight on bit
``wob_range_n``                axial: max W - min W over W (the swing of stick-slip and
                               bit bounce)
=============================  ==============================================================

The axial metrics are NaN for a run without axial dynamics (its weight on bit is a given).

The metric names, units and display: :mod:`drill_twin.metrics.table` (one table). The
ranking of runs over these metrics: :mod:`drill_twin.metrics.ranking`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np

from drill_twin.metrics.stick_slip import DEFAULT_STICK_BAND_RAD_S, severity
from drill_twin.metrics.table import CONTEXT, METRIC_NAMES
from drill_twin.units import RPM_PER_RAD_S

SSI_WINDOW_S = 20.0       # Simulator4nDOF's SSIWindowSize
HOLD_S = 20.0             # stick-free time that counts as suppressed
LIMIT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Scorecard:
    """The metrics of one run (SI; :data:`~drill_twin.metrics.table.METRICS`, the module
    docstring for each formula) and its context (:data:`~drill_twin.metrics.table.CONTEXT`)."""

    window_start_s: float
    window_end_s: float
    setpoint_rms_rad_s: float
    table_torque_limit_nm: float
    severity: float
    windowed_severity_mean: float
    windowed_severity_max: float
    stick_fraction: float
    event_times_s: tuple[float, ...]
    suppression_s: tuple[float, ...]
    worst_suppression_s: float
    speed_error_rms_rad_s: float
    surface_torque_rms_nm: float
    surface_torque_peak_nm: float
    drive_energy_j: float
    torque_limit_fraction: float
    longest_stick_s: float
    longest_stick_from_s: float
    rop_mean_m_s: float = math.nan
    wob_error_rms_n: float = math.nan
    wob_range_n: float = math.nan
    wob_setpoint_n: float = math.nan

    @property
    def axial(self) -> bool:
        """The run had axial dynamics (its axial metrics are numbers)."""
        return not math.isnan(self.rop_mean_m_s)

    def to_dict(self) -> dict:
        return asdict(self)

    def lines(self, event_labels: dict | None = None) -> list[str]:
        """Human-readable lines: speeds in rpm, torques in kN m, energy in MJ."""
        labels = event_labels or {}
        rpm = RPM_PER_RAD_S

        def when(t, s):
            name = "start" if t == self.event_times_s[0] else labels.get(t, "event")
            return f"{name} ({t:g} s): " + ("not suppressed" if math.isinf(s) else f"{s:.1f} s")

        return [
            f"scored window:          {self.window_start_s:.1f} s to {self.window_end_s:.1f} s",
            f"stick-slip severity:    {self.severity:.3f} (ours, whole window)",
            f"stick-slip index:       {self.windowed_severity_mean:.3f} mean, "
            f"{self.windowed_severity_max:.3f} max (Simulator4nDOF, 20 s windows)",
            f"stick fraction:         {self.stick_fraction:.3f}",
            "time to suppress:       " + "; ".join(
                when(t, s) for t, s in zip(self.event_times_s, self.suppression_s)),
            f"bit speed error RMS:    {self.speed_error_rms_rad_s * rpm:.2f} rpm",
            f"surface torque:         {self.surface_torque_rms_nm / 1e3:.2f} kN m RMS, "
            f"{self.surface_torque_peak_nm / 1e3:.2f} kN m peak",
            f"drive energy:           {self.drive_energy_j / 1e6:.3f} MJ",
            f"at the torque limit:    {100.0 * self.torque_limit_fraction:.1f} % of the time",
            f"longest stick:          {self.longest_stick_s:.1f} s",
        ] + ([] if not self.axial else [
            f"mean rate of penetration: {self.rop_mean_m_s * 3600.0:.2f} m/h",
            f"weight on bit:          {self.wob_range_n / 1e3:.1f} kN range"
            + ("" if math.isnan(self.wob_error_rms_n) else
               f", {self.wob_error_rms_n / 1e3:.2f} kN RMS from the set-point "
               f"{self.wob_setpoint_n / 1e3:.1f} kN")])


def windowed_severity(time_s, bit_speed_rad_s, window_s: float = SSI_WINDOW_S) -> np.ndarray:
    """SSI_i for each sample i that ends a full window of ``window_s`` (uniform samples)."""
    from scipy.ndimage import maximum_filter1d, minimum_filter1d

    t = np.asarray(time_s, dtype=float)
    w = np.asarray(bit_speed_rad_s, dtype=float)
    if t.size < 2:
        return np.empty(0)
    n = int(round(window_s / float(np.median(np.diff(t)))))
    if n < 1 or n > w.size:
        return np.empty(0)
    # windows [i - n + 1, i]: a filter centred at c covers [c - n//2, c - n//2 + n - 1]
    shift = -(n // 2) + (n - 1)
    hi = maximum_filter1d(w, n, origin=0, mode="nearest")
    lo = minimum_filter1d(w, n, origin=0, mode="nearest")
    centre = np.arange(n - 1, w.size) - shift
    csum = np.concatenate(([0.0], np.cumsum(w)))
    mean = (csum[n:] - csum[:-n]) / n
    span = hi[centre] - lo[centre]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(mean > 0, span / (2.0 * mean), np.inf)


def suppression_times(time_s, bit_speed_rad_s, event_times_s, hold_s: float = HOLD_S,
                      stick_band_rad_s: float = DEFAULT_STICK_BAND_RAD_S) -> tuple[float, ...]:
    """Per event: time from the event to the end of stick-slip (see the module docstring)."""
    t = np.asarray(time_s, dtype=float)
    stuck = np.abs(np.asarray(bit_speed_rad_s, dtype=float)) <= stick_band_rad_s
    starts = sorted(event_times_s)
    out = []
    for i, t_e in enumerate(starts):
        last_segment = i + 1 == len(starts)
        t_n = t[-1] if last_segment else starts[i + 1]
        sel = (t >= t_e) & ((t <= t_n) if last_segment else (t < t_n))
        hits = t[sel & stuck]
        if hits.size == 0:
            out.append(0.0)
        elif t_n - hits[-1] >= hold_s:
            out.append(float(hits[-1] - t_e))
        else:
            out.append(math.inf)
    return tuple(out)


def score(time_s, bit_speed_rad_s, setpoint_rad_s, surface_torque_nm, table_torque_nm,
          table_angle_rad, table_torque_limit_nm: float, event_times_s=(),
          start_s: float = 0.0, window_s: float = SSI_WINDOW_S, hold_s: float = HOLD_S,
          stick_band_rad_s: float = DEFAULT_STICK_BAND_RAD_S, weight_on_bit_n=None,
          bit_axial_velocity_m_s=None, wob_setpoint_n: float | None = None) -> Scorecard:
    """The scorecard of one run from its sampled series (SI). ``event_times_s``: the
    scenario's events; the run's start (the first sample) is added as the first event.
    ``weight_on_bit_n``, ``bit_axial_velocity_m_s``: the axial series of a run with axial
    dynamics (None: the axial metrics are NaN); ``wob_setpoint_n``: the autodriller's
    WOB set-point, for the WOB error (None: NaN)."""
    t = np.asarray(time_s, dtype=float)
    arrays = [np.broadcast_to(np.asarray(a, dtype=float), t.shape) for a in
              (bit_speed_rad_s, setpoint_rad_s, surface_torque_nm, table_torque_nm,
               table_angle_rad)]
    if t.size == 0:
        raise ValueError("no samples to score")
    sel = t >= start_s
    if not sel.any():
        raise ValueError(f"no samples at or after start_s = {start_s:g} s")
    w_b, w_set, t_s, t_rt, th = (a[sel] for a in arrays)
    tw = t[sel]
    ssi = windowed_severity(tw, w_b, window_s)
    events = tuple(sorted({float(t[0]), *(float(e) for e in event_times_s)}))
    supp = suppression_times(t, arrays[0], events, hold_s, stick_band_rad_s)
    limit = abs(table_torque_limit_nm) * (1.0 - LIMIT_TOLERANCE)
    longest = stick_stretch(tw, w_b, stick_band_rad_s)
    return Scorecard(
        window_start_s=float(tw[0]), window_end_s=float(tw[-1]),
        setpoint_rms_rad_s=float(np.sqrt(np.mean(w_set ** 2))),
        table_torque_limit_nm=abs(float(table_torque_limit_nm)),
        severity=severity(w_b),
        windowed_severity_mean=float(ssi.mean()) if ssi.size else math.nan,
        windowed_severity_max=float(ssi.max()) if ssi.size else math.nan,
        stick_fraction=float(np.mean(np.abs(w_b) <= stick_band_rad_s)),
        event_times_s=events, suppression_s=supp, worst_suppression_s=max(supp),
        speed_error_rms_rad_s=float(np.sqrt(np.mean((w_b - w_set) ** 2))),
        surface_torque_rms_nm=float(np.sqrt(np.mean(t_s ** 2))),
        surface_torque_peak_nm=float(np.max(np.abs(t_s))),
        drive_energy_j=float(np.sum(t_rt[:-1] * np.diff(th))),
        torque_limit_fraction=float(np.mean(np.abs(t_rt) >= limit)),
        longest_stick_s=longest[0], longest_stick_from_s=longest[1],
        **axial_metrics(t, sel, weight_on_bit_n, bit_axial_velocity_m_s, wob_setpoint_n))


def axial_metrics(t, sel, weight_on_bit_n, bit_axial_velocity_m_s, wob_setpoint_n) -> dict:
    """The axial metrics over the samples ``sel`` of ``t`` (the module docstring); {} (all
    NaN) without the axial series."""
    if weight_on_bit_n is None or bit_axial_velocity_m_s is None:
        return {}
    w = np.broadcast_to(np.asarray(weight_on_bit_n, dtype=float), t.shape)[sel]
    v = np.broadcast_to(np.asarray(bit_axial_velocity_m_s, dtype=float), t.shape)[sel]
    out = {"rop_mean_m_s": float(np.mean(v)), "wob_range_n": float(np.max(w) - np.min(w))}
    if wob_setpoint_n is not None:
        out["wob_setpoint_n"] = float(wob_setpoint_n)
        out["wob_error_rms_n"] = float(np.sqrt(np.mean((w - wob_setpoint_n) ** 2)))
    return out


def longest_stick(time_s, bit_speed_rad_s,
                  stick_band_rad_s: float = DEFAULT_STICK_BAND_RAD_S) -> float:
    """The longest run of consecutive samples with ``|w_b| <= stick_band_rad_s``, times the
    sample period (uniform samples; one sample: 0 s, the period unknown)."""
    return stick_stretch(time_s, bit_speed_rad_s, stick_band_rad_s)[0]


def stick_stretch(time_s, bit_speed_rad_s,
                  stick_band_rad_s: float = DEFAULT_STICK_BAND_RAD_S) -> tuple[float, float]:
    """(duration, start time) of the longest run of stuck samples (the first of equals);
    (0, NaN) when the bit never sticks."""
    t = np.asarray(time_s, dtype=float)
    stuck = np.abs(np.asarray(bit_speed_rad_s, dtype=float)) <= stick_band_rad_s
    if not stuck.any():
        return 0.0, math.nan
    edges = np.flatnonzero(np.diff(np.concatenate(([0], stuck.astype(np.int8), [0]))))
    lengths = edges[1::2] - edges[::2]
    i = int(np.argmax(lengths))
    period = float(np.median(np.diff(t))) if t.size >= 2 else 0.0
    return int(lengths[i]) * period, float(t[edges[::2][i]])


def score_result(res, start_s: float | None = None, **kwargs) -> Scorecard:
    """The scorecard of a :class:`~drill_twin.physics.SimResult` of a scenario run (set-point,
    events and scoring window from ``res.scenario``)."""
    trace = res.scenario
    if trace is None:
        raise ValueError("the result has no scenario: run it with simulate(scenario=...)")
    case = res.case
    extras = getattr(res, "extras", None) or {}
    if "weight_on_bit_n" in extras and "weight_on_bit_n" not in kwargs:
        kwargs.update(weight_on_bit_n=extras["weight_on_bit_n"],
                      bit_axial_velocity_m_s=extras["bit_axial_velocity_m_s"],
                      wob_setpoint_n=getattr(trace, "wob_setpoint_n", None))
    return score(res.time_s, res.bit_speed_rad_s, trace.setpoint_rad_s(res.time_s),
                 res.surface_torque_nm, res.table_torque_nm, res.table_angle_rad,
                 case.gear_ratio * case.max_motor_torque_nm, trace.event_times_s,
                 trace.score_from_s if start_s is None else start_s, **kwargs)


if {f.name for f in fields(Scorecard)} != set(METRIC_NAMES) | set(CONTEXT):
    raise ImportError("Scorecard's fields and drill_twin.metrics.table disagree")
