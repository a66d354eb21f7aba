"""The runs behind the paper report: sweeps of every case and model, and the chosen points.

For each case (Table A-1 as shipped in ``config/``), both models:

* the headline sweep: constant table torque from rest, ``duration_s`` runs judged over the
  second half (the issue's ``--duration 100``), giving the critical and minimum speeds;
* a long-run check: the same levels, ``long_duration_s`` runs judged over the last
  ``long_window_s`` seconds, because near its boundary the D-L model's stick-slip from rest is
  a long-lived transient that can die out after the headline window;
* the 50 rpm point: the torque whose mean table speed is closest to 50 rpm, bracketed from the
  sweep and refined by bisection;
* a what-if sweep at the weight on bit that the paper's quoted critical torques imply
  (:mod:`drill_twin.paper.balance`), for the cases where it differs from Table A-1. This is a
  diagnostic of the paper's numbers; the headline table never uses it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from drill_twin.case import load_case
from drill_twin.paper.balance import implied_wob_n
from drill_twin.paper.reference import CASE3_50RPM_TORQUE_NM, CASES, CRITICAL
from drill_twin.sweep import RunSettings, parse_range, run_cell, run_sweep
from drill_twin.sweep.cells import Cell
from drill_twin.units import RPM_PER_RAD_S

PAPER_MODELS = ("distributed", "lumped")   # the paper's two, in its order (of physics.MODELS)
TARGET_RPM = 50.0


@dataclass(frozen=True)
class PaperConfig:
    """What ``drill-twin paper`` runs. Torques [N m], times [s]."""

    cases: tuple = CASES
    torque_range: str = "7000:16000:50"
    duration_s: float = 100.0
    long_duration_s: float | None = 300.0
    long_window_s: float = 100.0
    whatif_torque_range: str | None = "8000:20000:50"
    whatif_min_change: float = 0.05        # run the what-if when the implied WOB differs by 5 %
    bisection_steps: int = 8
    history_output_dt_s: float = 0.01
    lifetime_duration_s: float = 1200.0    # how long stick-slip from rest lasts, where
    lifetime_levels: int = 6               # the 100 s and the long runs disagree

    @property
    def settings(self) -> RunSettings:
        return RunSettings(duration_s=self.duration_s)

    @property
    def long_settings(self) -> RunSettings | None:
        if self.long_duration_s is None:
            return None
        return RunSettings(duration_s=self.long_duration_s,
                           transient_s=self.long_duration_s - self.long_window_s)


@dataclass
class Point:
    """One chosen run: its torque and its steady-state metrics (rpm)."""

    model: str
    torque_nm: float
    mean_table_speed_rpm: float
    regime: str
    ssi: float
    peak_bit_speed_rpm: float


@dataclass(frozen=True)
class Lifetime:
    """A level judged differently by the headline and the long runs, run much longer.

    ``last_stuck_s`` / ``last_slipping_s``: the last sample [s] at which the bit was stuck /
    moving (None: never).
    """

    torque_nm: float
    regime: str                 # headline runs
    long_regime: str            # long-run check
    last_stuck_s: float | None
    last_slipping_s: float | None
    duration_s: float

    def fate(self) -> str:
        end = 0.9 * self.duration_s
        stuck_late = self.last_stuck_s is not None and self.last_stuck_s > end
        moving_late = self.last_slipping_s is not None and self.last_slipping_s > end
        if stuck_late and moving_late:
            return f"still stick-slipping at {self.duration_s:.0f} s"
        if stuck_late:
            return ("never moved" if self.last_slipping_s is None else
                    f"stuck for good from {self.last_slipping_s:.0f} s")
        return "never stuck" if self.last_stuck_s is None else \
            f"smooth from {self.last_stuck_s:.0f} s"


@dataclass
class CaseStudy:
    """Everything the report says about one case."""

    name: str
    case: object
    sweep: object                        # SweepResult, headline
    long_sweep: object | None
    fifty: dict                          # model -> Point closest to 50 rpm
    cross50: dict                        # model -> Point: the other model's 50 rpm torque
    whatif_wob_n: float | None = None
    whatif: object | None = None
    histories: dict = field(default_factory=dict)   # (label, model) -> SimResult
    lifetimes: dict = field(default_factory=dict)   # model -> [Lifetime]
    extra: dict = field(default_factory=dict)

    def point_torques(self) -> dict:
        """(label, model) -> table torque [N m] of the critical, minimum and 50 rpm points."""
        out = {}
        for m in PAPER_MODELS:
            for label, b in (("critical", self.sweep.critical(m)),
                             ("minimum", self.sweep.minimum(m))):
                if b.found:
                    out[(label, m)] = b.torque_nm
            out[("50 rpm", m)] = self.fifty[m].torque_nm
        return out

    def cycle_peaks(self, model: str, whole_run: bool = False) -> np.ndarray:
        """Peak bit speed of each slip phase at the 50 rpm point [rpm], in the steady-state
        window (or from t = 0 with ``whole_run``)."""
        res = self.histories[("50 rpm", model)]
        start = 0.0 if whole_run else self.sweep.settings.window_start_s
        mean = res.table_speed_rad_s[res.time_s >= start].mean()
        return cycle_peaks_rpm(res.time_s, res.bit_speed_rad_s, mean, start)


def _point(case, model, torque, settings) -> Point:
    r = run_cell(Cell(key=(), case=case, model=model, table_torque_nm=float(torque)), settings)
    return Point(model, float(torque), r.mean_table_speed_rpm, r.regime, r.ssi,
                 r.peak_bit_speed_rpm)


def torque_for_speed(case, model, rows, settings, target_rpm=TARGET_RPM, steps=8) -> Point:
    """The table torque whose mean table speed is closest to ``target_rpm``.

    Brackets the target between adjacent sweep levels (the first crossing from below) and
    bisects ``steps`` times; mean speed rises with torque in both regimes, but not strictly
    in stick-slip, so the closest run seen is returned rather than the last midpoint.
    """
    seen = [Point(model, r["table_torque_nm"], r["mean_table_speed_rpm"], r["regime"],
                  r["ssi"], r["peak_bit_speed_rpm"]) for r in rows]
    lo = hi = None
    for a, b in zip(seen, seen[1:]):
        if a.mean_table_speed_rpm <= target_rpm <= b.mean_table_speed_rpm:
            lo, hi = a, b
            break
    for _ in range(steps if lo is not None else 0):
        mid = _point(case, model, round(0.5 * (lo.torque_nm + hi.torque_nm), 3), settings)
        seen.append(mid)
        lo, hi = (mid, hi) if mid.mean_table_speed_rpm <= target_rpm else (lo, mid)
    return min(seen, key=lambda p: abs(p.mean_table_speed_rpm - target_rpm))


def cycle_peaks_rpm(time_s, bit_speed_rad_s, table_mean_rad_s, start_s,
                    stick_band_rad_s=1e-3) -> np.ndarray:
    """Peak bit speed [rpm] of each stick-slip cycle in the window ``t >= start_s``.

    A cycle's slip phase runs from a release to the next stick. Only slip phases whose peak
    exceeds the window's mean table speed count: a real slip overshoots the table (the wound
    pipe unwinds), while a micro-slip (the bit nudged free by a passing wave, re-stuck at
    once) does not, and would put near-zero "peaks" into the spread.
    """
    sel = time_s >= start_s
    w = bit_speed_rad_s[sel]
    stuck = np.abs(w) <= stick_band_rad_s
    edges = np.flatnonzero(np.diff(stuck.astype(np.int8)))
    starts = edges[stuck[edges]] + 1            # stuck -> slipping
    peaks = []
    for s in starts:
        ends = np.flatnonzero(stuck[s:])
        if ends.size == 0:
            break                               # the window ends mid-slip
        peaks.append(w[s:s + ends[0]].max())
    peaks = np.asarray(peaks)
    return peaks[peaks > table_mean_rad_s] * RPM_PER_RAD_S


def last_stuck_and_slipping_s(task) -> tuple:
    """``task = (case, model, torque_nm, duration_s)``: the last times [s] the bit was stuck
    and was moving, in a run from rest (None: never)."""
    from drill_twin.physics import simulate

    case, model, torque, duration = task
    res = simulate(case, model=model, table_torque_nm=torque, duration_s=duration,
                   output_dt_s=0.01)
    stuck = np.abs(res.bit_speed_rad_s) <= 1e-3

    def last(mask):
        idx = np.flatnonzero(mask)
        return float(res.time_s[idx[-1]]) if idx.size else None

    return last(stuck), last(~stuck)


def _lifetimes(study: CaseStudy, config: PaperConfig, workers, scheduler) -> None:
    from drill_twin.sweep import run_tasks

    if study.long_sweep is None or config.lifetime_levels <= 0:
        return
    tasks, where = [], []
    for m in PAPER_MODELS:
        pairs = [(a, b) for a, b in zip(study.sweep.rows[m], study.long_sweep.rows[m])
                 if a["regime"] != b["regime"]]
        pick = np.unique(np.linspace(0, len(pairs) - 1, config.lifetime_levels).round()
                         .astype(int)) if pairs else []
        for i in pick:
            a, b = pairs[i]
            tasks.append((study.case, m, a["table_torque_nm"], config.lifetime_duration_s))
            where.append((m, a["regime"], b["regime"]))
    got = {}
    run_tasks(last_stuck_and_slipping_s, tasks, lambda i, r: got.__setitem__(i, r), workers=workers,
              scheduler=scheduler)
    study.lifetimes = {m: [] for m in PAPER_MODELS}
    for i, (task, (m, r1, r2)) in enumerate(zip(tasks, where)):
        study.lifetimes[m].append(Lifetime(task[2], r1, r2, *got[i], task[3]))


def history(case, model, torque_nm, config: PaperConfig):
    """The time series of one point, for the figures."""
    from drill_twin.physics import simulate

    return simulate(case, model=model, table_torque_nm=float(torque_nm),
                    duration_s=config.duration_s, output_dt_s=config.history_output_dt_s)


def run_case(name: str, config: PaperConfig, workers=None, scheduler=None,
             progress=None) -> CaseStudy:
    """Every run of one case, both models."""
    case = load_case(name)
    torques = parse_range(config.torque_range, "torque range", "N m")
    sweep = run_sweep(case, PAPER_MODELS, torques, config.settings, workers=workers,
                      scheduler=scheduler, progress=progress)
    long_sweep = None
    if config.long_settings is not None:
        long_sweep = run_sweep(case, PAPER_MODELS, torques, config.long_settings, workers=workers,
                               scheduler=scheduler)
    fifty = {m: torque_for_speed(case, m, sweep.rows[m], config.settings,
                                 steps=config.bisection_steps) for m in PAPER_MODELS}
    cross50 = {m: _point(case, m, fifty[o].torque_nm, config.settings)
               for m, o in zip(PAPER_MODELS, reversed(PAPER_MODELS))}
    study = CaseStudy(name, case, sweep, long_sweep, fifty, cross50)
    if name == "case3":       # the paper's own 50 rpm torque, both models (Fig 22)
        study.extra["paper_torque_50rpm"] = {
            m: _point(case, m, CASE3_50RPM_TORQUE_NM, config.settings) for m in PAPER_MODELS}
    _whatif(study, config, workers, scheduler)
    _lifetimes(study, config, workers, scheduler)
    study.histories = {key: history(case, key[1], t, config)
                       for key, t in study.point_torques().items()}
    return study


def _whatif(study: CaseStudy, config: PaperConfig, workers, scheduler) -> None:
    """Re-sweep at the WOB the paper's critical torques imply, if it differs enough."""
    if config.whatif_torque_range is None:
        return
    case = study.case
    wobs = [implied_wob_n(case, CRITICAL[(study.name, m)]) for m in PAPER_MODELS]
    wob = round(float(np.mean(wobs)), -3)       # to 1 kN: a what-if, not a fit
    if abs(wob / case.weight_on_bit_n - 1.0) < config.whatif_min_change:
        return
    changed = case.with_changes(weight_on_bit_n=wob)
    torques = parse_range(config.whatif_torque_range, "what-if torque range", "N m")
    study.whatif_wob_n = wob
    study.whatif = run_sweep(changed, PAPER_MODELS, torques, config.settings, workers=workers,
                             scheduler=scheduler)
