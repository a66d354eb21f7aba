"""The scorecard's ranking: did the run drill, its score, its place (pure Python).

A run first has to do the job the scenario sets (its :class:`Objective`); its
:class:`Verdict` is one of :data:`VERDICTS`, best first:

* ``drilled``: the bit turned on bottom at the set-point within the objective's bounds;
* ``did_not_drill``: the run missed a bound (the reason names each one it missed; with the
  axial string and ``min_rop_m_s``: drilling ahead, a mean rate of penetration below it);
* ``stuck``: the bit did not turn for a whole stick-slip index window (20 s of the scored
  window, or all of it when shorter): the windowed index is infinite there, and the run is
  this state instead of a number;
* ``failed``: the run did not finish (the controller crashed, hung, sent NaN; the rig failed).

Within a scenario the runs are placed by verdict, then by :func:`run_score` (lower is better;
a stuck run by its stick fraction), then by name. The score, each weight and its reason:

=====================  ======  =============================================================
term                   weight  why
=====================  ======  =============================================================
severity S             0.4     the stick-slip itself, what the controller is for:
                               Simulator4nDOF's 20 s windowed index (mean), or ours over the
                               scored window when it is shorter than one window
stick fraction         0.3     time the bit does not cut rock at all, and the fatigue and
                               bit damage of each stick
relative speed error   0.3     tracking: RMS(w_b - w_set) / RMS(w_set), so every set-point
                               weighs alike
(primary: the sum of the three above; the stick-slip and tracking metrics)
drive power            0.1     drive_energy / (T_max RMS(w_set) duration): the mean drive
                               power as a share of the drive's full torque at the set-point;
                               cost, secondary to doing the job
surface torque         0.1     surface_torque_rms / T_max: the load the string, the top drive
                               and the connections carry; wear, secondary
relative WOB error     0.1     axial runs whose autodriller holds a WOB set-point only (left
                               out of the others' scores): RMS(W - W_set) / W_set, the weight
                               swing of stick-slip and bit bounce that chips cutters; wear,
                               secondary: the autodriller, not the torque law, holds the mean
                               weight, and the swing follows from the stick-slip the primary
                               terms count
(secondary: the sum of these; score = primary + secondary)
=====================  ======  =============================================================

The primary terms are each about 0 to 1 for runs that drill, and the secondary weights a
fifth of that: energy and torque decide between controllers that do the job about equally
well, never over one that does it better. Across scenarios (:func:`rank`) a controller is
placed by the number of scenarios it drilled (more first), then by its mean place, then by
name. Each run is also given relative to the driller's stiff PI on the same scenario
(:func:`ratios`): its severity and its drive energy over the PI's, as field reports give
SoftTorque's and ZTorque's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from drill_twin.metrics.scorecard import SSI_WINDOW_S
from drill_twin.units import RAD_S_PER_RPM, RPM_PER_RAD_S

VERDICTS = ("drilled", "did_not_drill", "stuck", "failed")
PRIMARY_WEIGHTS = {"severity": 0.4, "stick_fraction": 0.3, "speed_error": 0.3}
# terms a run may not have (NaN: a run without axial dynamics or without a WOB set-point):
# left out of its score rather than making it NaN
OPTIONAL_TERMS = ("wob_error",)
SECONDARY_WEIGHTS = {"drive_power": 0.1, "surface_torque": 0.1, "wob_error": 0.1}


@dataclass(frozen=True)
class Objective:
    """What counts as drilling in a scenario (SI): over the scored window, the stick fraction,
    the RMS bit-speed error and the share of time at the table-torque limit at most these;
    with axial dynamics and ``min_rop_m_s``, drilling ahead: the mean rate of penetration at
    least that."""

    max_stick_fraction: float = 0.05
    max_speed_error_rms_rad_s: float = 10.0 * RAD_S_PER_RPM
    max_torque_limit_fraction: float = 0.25
    min_rop_m_s: float | None = None     # drilling ahead (axial dynamics): mean ROP at least

    def lines(self) -> list[str]:
        out = [f"stick fraction <= {100 * self.max_stick_fraction:g} %",
               f"bit-speed error RMS <= {self.max_speed_error_rms_rad_s * RPM_PER_RAD_S:g} rpm",
               f"time at the torque limit <= {100 * self.max_torque_limit_fraction:g} %"]
        if self.min_rop_m_s is not None:
            out.append(f"mean rate of penetration >= {self.min_rop_m_s * 3600.0:g} m/h")
        return out


@dataclass(frozen=True)
class Verdict:
    state: str          # one of VERDICTS
    reason: str = ""

    @property
    def tier(self) -> int:
        return VERDICTS.index(self.state)


def severity_term(card) -> float:
    """The severity the score and the PI ratio use: the windowed index's mean, or ours over
    the scored window when no full window fits (NaN index)."""
    s = card.windowed_severity_mean
    return card.severity if math.isnan(s) else s


def is_stuck(card) -> bool:
    """A whole index window (or the whole scored window, when shorter) without the bit
    turning forward: the index of that window is infinite."""
    return math.isinf(severity_term(card)) or math.isinf(card.windowed_severity_max)


def verdict(card, objective: Objective) -> Verdict:
    """The verdict of a finished run's Scorecard (None: a failed run)."""
    if card is None:
        return Verdict("failed")
    if is_stuck(card):
        span = min(SSI_WINDOW_S, card.window_end_s - card.window_start_s)
        return Verdict("stuck", f"the bit did not turn for {card.longest_stick_s:.1f} s from "
                                f"t = {card.longest_stick_from_s:.1f} s (a whole {span:g} s "
                                f"window)")
    missed = []
    if card.stick_fraction > objective.max_stick_fraction:
        missed.append(f"stuck {100 * card.stick_fraction:.1f} % of the time "
                      f"(> {100 * objective.max_stick_fraction:g} %)")
    if card.speed_error_rms_rad_s > objective.max_speed_error_rms_rad_s:
        missed.append(f"bit-speed error {card.speed_error_rms_rad_s * RPM_PER_RAD_S:.1f} rpm "
                      f"RMS (> {objective.max_speed_error_rms_rad_s * RPM_PER_RAD_S:g} rpm)")
    if card.torque_limit_fraction > objective.max_torque_limit_fraction:
        missed.append(f"at the torque limit {100 * card.torque_limit_fraction:.1f} % of the "
                      f"time (> {100 * objective.max_torque_limit_fraction:g} %)")
    rop = getattr(card, "rop_mean_m_s", math.nan)
    if objective.min_rop_m_s is not None and not rop >= objective.min_rop_m_s:
        missed.append("no rate of penetration (the run has no axial dynamics)"
                      if math.isnan(rop) else
                      f"mean rate of penetration {rop * 3600.0:.2f} m/h "
                      f"(< {objective.min_rop_m_s * 3600.0:g} m/h)")
    return Verdict("did_not_drill", "; ".join(missed)) if missed else Verdict("drilled")


def _ratio(a: float, b: float) -> float:
    return a / b if math.isfinite(a) and math.isfinite(b) and b > 0 else math.nan


def terms(card) -> dict:
    """The score's normalised terms (dimensionless; NaN where undefined, inf when stuck)."""
    w_ref = card.setpoint_rms_rad_s
    t_max = card.table_torque_limit_nm
    duration = card.window_end_s - card.window_start_s
    full_power = t_max * w_ref * duration
    return {"severity": severity_term(card), "stick_fraction": card.stick_fraction,
            "speed_error": _ratio(card.speed_error_rms_rad_s, w_ref),
            "wob_error": _ratio(card.wob_error_rms_n, card.wob_setpoint_n),
            "drive_power": _ratio(card.drive_energy_j, full_power),
            "surface_torque": _ratio(card.surface_torque_rms_nm, t_max)}


@dataclass(frozen=True)
class RunScore:
    primary: float
    secondary: float

    @property
    def total(self) -> float:
        return self.primary + self.secondary


def run_score(card) -> RunScore:
    """Primary and secondary score of a finished run (see the module docstring)."""
    t = terms(card)

    def weighted(weights):
        return sum(w * t[k] for k, w in weights.items()
                   if not (k in OPTIONAL_TERMS and math.isnan(t[k])))

    return RunScore(weighted(PRIMARY_WEIGHTS), weighted(SECONDARY_WEIGHTS))


def ratios(card, reference) -> tuple[float, float]:
    """(severity ratio, drive-energy ratio) of ``card`` to the ``reference`` run (the stiff
    PI's) on the same scenario; NaN where either is missing, not finite or not positive."""
    if card is None or reference is None:
        return math.nan, math.nan
    return (_ratio(severity_term(card), severity_term(reference)),
            _ratio(card.drive_energy_j, reference.drive_energy_j))


@dataclass(frozen=True)
class Placing:
    """One run's place in its scenario (1 = best)."""

    controller: str
    position: int
    verdict: Verdict
    score: RunScore | None       # None: failed, or stuck


def _key(controller: str, card, v: Verdict):
    if v.state in ("drilled", "did_not_drill"):
        total = run_score(card).total
        return (v.tier, 0 if math.isfinite(total) else 1, total if math.isfinite(total)
                else 0.0, controller)
    if v.state == "stuck":
        return (v.tier, 0, card.stick_fraction, controller)
    return (v.tier, 0, 0.0, controller)


def place(cards: dict, objective: Objective) -> list[Placing]:
    """The runs of one scenario, ``{controller: Scorecard or None (failed)}``, in order."""
    verdicts = {c: verdict(card, objective) for c, card in cards.items()}
    order = sorted(cards, key=lambda c: _key(c, cards[c], verdicts[c]))
    return [Placing(c, i + 1, verdicts[c],
                    run_score(cards[c]) if verdicts[c].tier < 2 else None)
            for i, c in enumerate(order)]


@dataclass(frozen=True)
class Ranking:
    controller: str
    position: int
    drilled: int           # scenarios where it drilled
    runs: int
    mean_position: float
    failed_runs: int


def rank(placings: dict) -> list[Ranking]:
    """The overall order from ``{scenario: [Placing, ...]}`` (:func:`place`)."""
    controllers = sorted({p.controller for ps in placings.values() for p in ps})
    rows = []
    for c in controllers:
        mine = [p for ps in placings.values() for p in ps if p.controller == c]
        rows.append((c, sum(p.verdict.state == "drilled" for p in mine), len(mine),
                     sum(p.position for p in mine) / len(mine) if mine else math.nan,
                     sum(p.verdict.state == "failed" for p in mine)))
    rows.sort(key=lambda r: (-r[1], r[3], r[0]))
    return [Ranking(c, i + 1, d, n, m, f) for i, (c, d, n, m, f) in enumerate(rows)]
