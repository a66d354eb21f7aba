"""Fit a case to what a rig measured: any of its channels, robustly, with honest intervals.

``identify --match CHANNEL[,...]`` on a RUN with measured bit channels (a lab rig, a downhole
memory tool) or a measured weight on bit, and every lumped-model fit, come here.

**Residuals.** The window is cut into segments of ``segment_s``; each is predicted from its
own start (:func:`~drill_twin.calibration.predict.start_state`: the measured bit state where
the RUN has it; for the D-L pipe with a measured surface torque the state the surface data
imply, :func:`~drill_twin.observer.start.reconstructed_start`) by the measured top speed and
weight on bit alone
(:mod:`~drill_twin.calibration.predict`), and each matched channel's prediction minus its
measurement is divided by that channel's spread (its RMS variation over the window), so
that channels in rad/s and N m count alike. Segments bound how far a stick that comes a step
early can carry an error; a multi_section string (and a D-L pipe without a measured surface
torque) starts each segment in the steady state of its first sample and is compared from two
travel times on.

**Robust loss.** :func:`scipy.optimize.least_squares` with ``loss="soft_l1"``: quadratic for
small residuals, linear beyond ``f_scale``, so isolated bad samples of a measured channel (an
encoder's spike) and the few samples where a predicted stick comes a step early do not pull
the fit. ``f_scale`` is 3 robust standard deviations (1.4826 MAD) of the scaled residuals at
a first fit, which is then refitted with it.

**Intervals.** The cost of a stick-slip model is not smooth (a change of a key moves the
instants of sticking), so a Jacobian interval is too narrow. Instead: a bootstrap over the
segments (``BOOTSTRAP`` resamples of the segments with replacement, each refitted from the
optimum), the 2.5-97.5 % percentiles of each key. A key is *not determined by the data* when
changing it does not change the matched channels, or when its bootstrap interval is wider
than its value or than half its allowed range; it keeps its starting value.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from drill_twin.calibration.fit import FitResult, KeyFit, check_keys
from drill_twin.calibration.predict import (PREDICTED, _predict_loop, on_steps,
                                            samples_per_output, set_wob, start_state,
                                            stuck_band_rad_s, wob_slots)
from drill_twin.case.schema import keys_by_name
from drill_twin.physics.models import model_named

MATCHABLE = ("surface_torque_nm", "bit_speed_rad_s", "bit_torque_nm")
BOOTSTRAP = 20       # refits; the 95 % interval is then about their range
MAX_NFEV = 40
# keys whose value enters the replay only through the drive, which a prescribed top speed
# bypasses: they cannot be fitted here
DRIVE_ONLY = ("drive_damping_nm_s_rad", "motor_inertia_kg_m2", "rotary_table_inertia_kg_m2",
              "gear_ratio", "max_motor_torque_nm")


def parse_match(text: str | None) -> tuple:
    names = [n.strip() for n in (text or "surface_torque_nm").split(",") if n.strip()]
    bad = [n for n in names if n not in MATCHABLE]
    if bad or not names:
        raise ValueError(f"--match: {', '.join(bad) or 'nothing'} cannot be matched; "
                         f"choose from {', '.join(MATCHABLE)}")
    if len(set(names)) != len(names):
        raise ValueError("--match: a channel is named twice")
    return tuple(names)


class TwinResiduals:
    """Callable ``residuals(case, segments=None) -> scaled residual vector`` over ``run``."""

    def __init__(self, model: str, run, dt_s: float, match, segment_s: float = 2.0,
                 skip_s: float = 0.0, case=None):
        from drill_twin.physics.models import model_id

        missing = [c for c in match if run.channel(c) is None]
        if missing:
            raise ValueError(f"--match {', '.join(missing)}: the RUN does not measure "
                             f"{'it' if len(missing) == 1 else 'them'} (it has "
                             f"{', '.join(run.channels)})")
        self.model, self.run, self.dt_s, self.match = model, run, float(dt_s), tuple(match)
        self.every = samples_per_output(run, dt_s)
        self.model_id = model_id(model)
        n = len(run)
        length = max(int(round(segment_s / run.sample_period_s)), 10)
        self.skip = int(math.ceil(skip_s / run.sample_period_s))
        if self.skip + 2 > length:
            raise ValueError(f"segments of {segment_s:g} s are too short: the model needs "
                             f"{skip_s:g} s after each start before it can be compared")
        # the D-L pipe with a measured surface torque: each segment starts in the state the
        # surface data imply (the observer's reconstruction: every wave in the pipe), exact,
        # so it is compared from its first sample on
        self.reconstruct = (model_named(model).inversion == "pipe"
                            and run.surface_torque_nm is not None
                            and case is not None)
        first, last = 0, n - 1 - self.skip - 1
        if self.reconstruct:
            from drill_twin.observer.start import start_window

            first, last = start_window(case, run, dt_s, model)
            self.skip, last = 0, min(last, n - 2)
        self._starts = {}
        starts = list(range(first, last, length))
        self.segments = [(a, min(a + length, n - 1)) for a in starts]
        if not self.segments:
            raise ValueError(f"{run.source} is too short for one segment of {segment_s:g} s")
        self.spread = {}
        for c in self.match:
            x = run.channel(c)
            s = float(np.sqrt(np.mean((x - x.mean()) ** 2)))
            if not s > 0:
                raise ValueError(f"--match {c}: the measured channel is constant over the "
                                 f"window; it cannot weigh a fit")
            self.spread[c] = s
        w_b = run.channel("bit_speed_rad_s")
        self.band = stuck_band_rad_s(w_b) if w_b is not None else None
        self.period = run.sample_period_s
        self._speeds = [on_steps(run.time_s[a:b + 1], run.table_speed_rad_s[a:b + 1], dt_s,
                                 (b - a) * self.every, self.period) for a, b in self.segments]
        wob = run.channel("weight_on_bit_n")
        self._wob = [None if wob is None else
                     on_steps(run.time_s[a:b + 1], np.maximum(wob[a:b + 1], 0.0), dt_s,
                              (b - a) * self.every, self.period) for a, b in self.segments]
        self.evaluations = 0

    def plant(self, case):
        """A plant of ``case`` (one per evaluation; every segment resets its state)."""
        from drill_twin.physics.plant import Plant

        plant = Plant(case, self.model, self.dt_s, drive="table_speed")
        plant.fresh = (plant.state.copy(), plant.history.copy(), plant.params.copy())
        return plant

    def segment_prediction(self, case, k: int, plant=None) -> np.ndarray:
        """(rows, 4) predicted channels of segment ``k`` at its samples."""
        a, b = self.segments[k]
        plant = self.plant(case) if plant is None else plant
        plant.state[:], plant.params[:] = plant.fresh[0], plant.fresh[2]
        plant.history = plant.fresh[1].copy()
        if self.reconstruct:
            x0, hist0 = self._start(case, a)
            plant.state[:] = x0
            plant.history = hist0.copy()
        else:
            start_state(case, self.model, plant, self.run, a, self.band)
        m, x, hist, p = plant.kernel_args()
        wob = self._wob[k]
        normal = np.zeros(0) if wob is None else case.bit_radius_m * wob
        slots, coefficients = np.zeros(0, dtype=np.int64), np.zeros(0)
        if wob is not None:
            slots, coefficients = wob_slots(case, plant)
            first = case.bit_radius_m * max(float(self.run.channel("weight_on_bit_n")[a]), 0.0)
            set_wob(p, slots, coefficients, first)
        out = np.empty((b - a + 1, 4))
        _predict_loop(m, x, hist, p, plant.inputs, self._speeds[k], normal, slots,
                      coefficients, plant.dt_s, self.every, plant.layout.table_speed_rad_s,
                      plant.layout.bit_speed_rad_s, out)
        return out

    def _start(self, case, a):
        """The reconstructed D-L start at sample ``a``, kept per pipe (xi, tau): a fit of
        friction and damping keys never changes it."""
        from drill_twin.observer.start import reconstructed_start

        key = (case.pipe_impedance_nm_s_rad, case.wave_travel_time_s, a)
        if key not in self._starts:
            if len(self._starts) > 1000:
                self._starts.clear()
            self._starts[key] = reconstructed_start(case, self.run, a, self.dt_s, self.model)
        return self._starts[key]

    def __call__(self, case, segments=None) -> np.ndarray:
        self.evaluations += 1
        parts = []
        try:
            plant = self.plant(case)
        except ValueError:                # a trial beyond the model's step limit
            plant = None
        for k in (range(len(self.segments)) if segments is None else segments):
            a, b = self.segments[k]
            out = np.full((b - a + 1, 4), 1e6) if plant is None else \
                self.segment_prediction(case, k, plant)
            for c in self.match:
                pred = out[self.skip + 1:, PREDICTED.index(c)]
                meas = self.run.channel(c)[a + self.skip + 1:b + 1]
                parts.append((pred - meas) / self.spread[c])
        r = np.concatenate(parts)
        return np.where(np.isfinite(r), r, 1e6)


def _slice(run, lo, hi):
    cut = {n: v[lo:hi] for n, v in run.extras.items()}
    return replace(run, time_s=run.time_s[lo:hi],
                   table_speed_rad_s=run.table_speed_rad_s[lo:hi],
                   surface_torque_nm=None if run.surface_torque_nm is None
                   else run.surface_torque_nm[lo:hi], extras=cut)


@dataclass
class _Keys:
    case: object
    names: list
    scale: np.ndarray

    def at(self, x):
        return replace(self.case, **{n: float(v) for n, v in zip(self.names, x * self.scale)})

    def bounds(self):
        lo, hi = [], []
        for n, s in zip(self.names, self.scale):
            key = keys_by_name()[n]
            lo.append((key.minimum if key.minimum is not None else -np.inf) / s)
            hi.append((key.maximum if key.maximum is not None else np.inf) / s)
        return np.array(lo), np.array(hi)


def _solve(keys, residuals, x0, f_scale, segments=None, max_nfev=MAX_NFEV):
    from scipy.optimize import least_squares

    lo, hi = keys.bounds()
    x0 = np.clip(x0, lo + 1e-12, hi - 1e-12)
    return least_squares(lambda x: residuals(keys.at(x), segments), x0, bounds=(lo, hi),
                         method="trf", loss="soft_l1", f_scale=f_scale, diff_step=1e-3,
                         x_scale=1.0, ftol=1e-6, xtol=1e-6, max_nfev=max_nfev)


def fit_twin(case, model: str, run, names, dt_s: float = 1e-3, match=("surface_torque_nm",),
             segment_s: float = 2.0, bootstrap: int = BOOTSTRAP, seed: int = 0,
             progress=None) -> FitResult:
    """Fit the keys ``names`` of ``case`` to the channels ``match`` of ``run`` (see the
    module doc). Returns a :class:`~drill_twin.calibration.fit.FitResult`; its ``rms`` are
    the matched channels' RMS errors in their own units."""
    from drill_twin.physics.plant import check_dt

    t0 = time.perf_counter()
    names = check_keys(names)
    drive = [n for n in names if n in DRIVE_ONLY]
    dt = check_dt(case, model, dt_s)
    skip = 0.0
    if model_named(model).measured_bit_start is None:    # else no settling to skip
        from drill_twin.calibration.surface import travel_time_s

        skip = 2.0 * travel_time_s(case, model, dt)
    residuals = TwinResiduals(model, run, dt, match, segment_s, skip, case)
    free = [n for n in names if n not in drive]
    verdicts = {n: KeyFit(n, keys_by_name()[n].unit, float(getattr(case, n)), None, None,
                          "the replay prescribes the top speed, so the drive's keys do not "
                          "act on the predicted channels") for n in drive}
    base = residuals(case)
    rms_start = _rms_by_channel(residuals, base)
    for n in list(free):                   # a key that changes nothing is not fitted
        v = float(getattr(case, n))
        trial = replace(case, **{n: v * 1.01 if v else 1e-3})
        try:
            moved = residuals(trial)
        except Exception:
            moved = base
        if np.array_equal(moved, base):
            free.remove(n)
            verdicts[n] = KeyFit(n, keys_by_name()[n].unit, v, None, None,
                                 "changing it does not change the matched channels")
    fitted_case, message = case, "no key to fit"
    if free:
        keys = _Keys(case, free, np.array([abs(float(getattr(case, n))) or 1.0
                                           for n in free]))
        x0 = np.array([float(getattr(case, n)) for n in free]) / keys.scale
        sol = _solve(keys, residuals, x0, 0.5)
        r = sol.fun
        f_scale = max(3.0 * 1.4826 * float(np.median(np.abs(r - np.median(r)))), 1e-4)
        sol = _solve(keys, residuals, sol.x, f_scale)
        x_hat, message = sol.x, sol.message
        if progress is not None:
            progress(residuals.evaluations, _rms_by_channel(residuals, sol.fun))
        samples = _bootstrap(keys, residuals, x_hat, f_scale, bootstrap, seed, progress)
        fitted = {}
        for i, n in enumerate(free):
            key = keys_by_name()[n]
            value = float(x_hat[i] * keys.scale[i])
            start = float(getattr(case, n))
            lo, hi = (np.percentile(samples[:, i], [2.5, 97.5]) * keys.scale[i]
                      if samples.size else (math.nan, math.nan))
            half = 0.5 * (hi - lo)
            span = (key.maximum - key.minimum) if key.maximum is not None else math.inf
            if not math.isfinite(half):
                reason = "the bootstrap over segments could not refit it"
            elif 2 * half >= abs(value) or 2 * half >= 0.5 * span:
                reason = (f"its 95 % bootstrap interval ({lo:.3g} to {hi:.3g}) is wider than "
                          f"the value itself: not determined by the data")
            else:
                verdicts[n] = KeyFit(n, key.unit, start, value, float(half))
                fitted[n] = value
                continue
            verdicts[n] = KeyFit(n, key.unit, start, None, None, reason)
        fitted_case = case.with_changes(**fitted) if fitted else case
    final = residuals(fitted_case)
    return FitResult(fitted_case, tuple(verdicts[n] for n in names),
                     _rms_by_channel(residuals, final), rms_start, int(final.size), math.nan,
                     {}, residuals.evaluations, time.perf_counter() - t0, str(message))


def _bootstrap(keys, residuals, x_hat, f_scale, count, seed, progress):
    """Refits on ``count`` resamples of the segments (with replacement) from ``x_hat``."""
    n = len(residuals.segments)
    if n < 3 or count < 1:
        return np.zeros((0, x_hat.size))
    rng = np.random.default_rng(seed)
    out = []
    for b in range(count):
        pick = rng.integers(0, n, n)
        sol = _solve(keys, residuals, x_hat, f_scale, segments=list(pick), max_nfev=8)
        out.append(sol.x)
        if progress is not None:
            progress(residuals.evaluations, {})
    return np.array(out)


def _rms_by_channel(residuals, r) -> dict:
    """The RMS error of each matched channel in its own unit, from the scaled residuals of
    all segments (channel blocks interleaved per segment)."""
    out, pos = {c: [] for c in residuals.match}, 0
    for a, b in residuals.segments:
        size = b - a - residuals.skip
        for c in residuals.match:
            out[c].append(r[pos:pos + size] * residuals.spread[c])
            pos += size
    return {c: float(np.sqrt(np.mean(np.concatenate(v) ** 2))) for c, v in out.items()}
