"""The paper's qualitative claims, each judged by a number computed from our runs.

Every judgement is a :class:`Verdict`: ``holds`` is True, False, or None when a number it
needs is missing (a boundary outside the swept range); ``evidence`` states the numbers and
the test applied, so a reader can disagree with the threshold, not with the arithmetic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drill_twin.paper.reference import CLAIMS

NEAR_AGREE = 0.10          # "nearly agree": critical speeds within 10 % of the D-L value
PEAKS_VARY = 0.05          # D-L cycle peaks spread over at least 5 % of their mean
PEAKS_REPEAT = 0.01        # lumped cycle peaks spread over at most 1 % of their mean


@dataclass(frozen=True)
class Verdict:
    key: str
    claim: str
    holds: bool | None
    evidence: str

    @property
    def word(self) -> str:
        return {True: "holds", False: "does not hold", None: "undecided"}[self.holds]


def _crit(sweep, model):
    b = sweep.critical(model)
    return b.speed_rpm if b.found else None


def dl_above(studies, which="sweep") -> Verdict:
    parts, ok = [], []
    for name, s in studies.items():
        dl, lm = _crit(getattr(s, which), "distributed"), _crit(getattr(s, which), "lumped")
        if dl is None or lm is None:
            parts.append(f"{name}: a critical speed is outside the range")
            ok.append(None)
            continue
        parts.append(f"{name}: D-L {dl:.1f} {'>' if dl > lm else '<='} lumped {lm:.1f} rpm")
        ok.append(dl > lm)
    return Verdict("dl_above", CLAIMS["dl_above"], _all(ok), "; ".join(parts))


def gap_grows(studies, which="sweep") -> Verdict:
    gaps = []
    for name, s in studies.items():
        dl, lm = _crit(getattr(s, which), "distributed"), _crit(getattr(s, which), "lumped")
        gaps.append((name, None if dl is None or lm is None else dl - lm))
    if any(g is None for _, g in gaps) or len(gaps) < 2:
        return Verdict("gap_grows", CLAIMS["gap_grows"], None,
                       "needs the critical speeds of every case")
    values = [g for _, g in gaps]
    grows = all(b > a for a, b in zip(values, values[1:]))
    text = " < ".join if grows else ", ".join
    return Verdict("gap_grows", CLAIMS["gap_grows"], grows,
                   "D-L minus lumped critical speed: "
                   + text(f"{g:+.1f} rpm ({n})" for n, g in gaps)
                   + ("" if grows else " (not increasing with depth)"))


def agree_500m(studies, which="sweep") -> Verdict:
    s = studies.get("case1")
    dl = lm = None
    if s is not None:
        dl, lm = _crit(getattr(s, which), "distributed"), _crit(getattr(s, which), "lumped")
    if dl is None or lm is None:
        return Verdict("agree_500m", CLAIMS["agree_500m"], None, "case 1 critical speeds missing")
    rel = abs(dl - lm) / dl
    return Verdict("agree_500m", CLAIMS["agree_500m"], rel <= NEAR_AGREE,
                   f"|D-L - lumped| / D-L = |{dl:.1f} - {lm:.1f}| / {dl:.1f} = {100 * rel:.1f} % "
                   f"(test: <= {100 * NEAR_AGREE:.0f} %)")


def spread(peaks: np.ndarray) -> float:
    return float((peaks.max() - peaks.min()) / peaks.mean()) if peaks.size else float("nan")


def peaks_2000m(studies) -> Verdict:
    s = studies.get("case2")
    if s is None:
        return Verdict("peaks_2000m", CLAIMS["peaks_2000m"], None, "case 2 not run")
    dl, lm = s.cycle_peaks("distributed"), s.cycle_peaks("lumped")
    if dl.size < 2 or lm.size < 2:
        return Verdict("peaks_2000m", CLAIMS["peaks_2000m"], None,
                       f"too few complete stick-slip cycles at 50 rpm (D-L {dl.size}, "
                       f"lumped {lm.size})")
    sd, sl = spread(dl), spread(lm)
    holds = sd >= PEAKS_VARY and sl <= PEAKS_REPEAT
    wd, wl = s.cycle_peaks("distributed", True), s.cycle_peaks("lumped", True)
    return Verdict("peaks_2000m", CLAIMS["peaks_2000m"], holds,
                   f"steady-state cycle peaks at the 50 rpm points: D-L {dl.min():.1f}-"
                   f"{dl.max():.1f} rpm over {dl.size} cycles (spread {100 * sd:.1f} % of the "
                   f"mean), lumped {lm.min():.1f}-{lm.max():.1f} rpm over {lm.size} cycles "
                   f"({100 * sl:.1f} %); test: D-L >= {100 * PEAKS_VARY:.0f} % and lumped <= "
                   f"{100 * PEAKS_REPEAT:.0f} %. Counted from t = 0 instead (start-up "
                   f"included): D-L {wd.min():.1f}-{wd.max():.1f} rpm ({100 * spread(wd):.1f} %), "
                   f"lumped {wl.min():.1f}-{wl.max():.1f} rpm ({100 * spread(wl):.1f} %)")


def case3_50rpm(studies) -> Verdict:
    s = studies.get("case3")
    if s is None:
        return Verdict("case3_50rpm", CLAIMS["case3_50rpm"], None, "case 3 not run")
    dl, lm = s.fifty["distributed"], s.fifty["lumped"]
    holds = lm.regime == "smooth" and dl.regime == "stick_slip"
    text = (f"at their own 50 rpm torques: lumped {lm.regime} ({lm.mean_table_speed_rpm:.1f} rpm "
            f"at {lm.torque_nm:.0f} N·m), D-L {dl.regime} ({dl.mean_table_speed_rpm:.1f} rpm at "
            f"{dl.torque_nm:.0f} N·m)")
    at = s.extra.get("paper_torque_50rpm")
    if at:
        text += (f"; at the paper's 9250 N·m: lumped {at['lumped'].regime} "
                 f"({at['lumped'].mean_table_speed_rpm:.1f} rpm), D-L "
                 f"{at['distributed'].regime} ({at['distributed'].mean_table_speed_rpm:.1f} rpm)")
    return Verdict("case3_50rpm", CLAIMS["case3_50rpm"], holds, text)


def dl_lower_minimum(studies, which="sweep") -> Verdict:
    parts, ok = [], []
    for name in ("case2", "case3"):
        s = studies.get(name)
        if s is None:
            continue
        sw = getattr(s, which)
        dl, lm = sw.minimum("distributed"), sw.minimum("lumped")
        if not (dl.found and lm.found):
            parts.append(f"{name}: a minimum speed is outside the range")
            ok.append(None)
            continue
        parts.append(f"{name}: D-L {dl.speed_rpm:.1f} {'<' if dl.speed_rpm < lm.speed_rpm else '>='}"
                     f" lumped {lm.speed_rpm:.1f} rpm")
        ok.append(dl.speed_rpm < lm.speed_rpm)
    return Verdict("dl_lower_minimum", CLAIMS["dl_lower_minimum"], _all(ok), "; ".join(parts))


def _all(flags):
    if not flags or any(f is None for f in flags):
        return None
    return all(flags)


def judge(studies, which="sweep") -> list[Verdict]:
    """All claims on the ``which`` sweeps (``"sweep"`` or ``"long_sweep"``); the 50 rpm claims
    always use the headline runs."""
    return [dl_above(studies, which), gap_grows(studies, which), agree_500m(studies, which),
            peaks_2000m(studies), case3_50rpm(studies), dl_lower_minimum(studies, which)]
