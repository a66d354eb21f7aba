"""Stick-slip metrics on time series (pure numpy)."""

from drill_twin.metrics.scorecard import RANKED, Ranking, Scorecard, rank, score, score_result
from drill_twin.metrics.stick_slip import REGIMES, StickSlipSummary, summarize

__all__ = ["RANKED", "REGIMES", "Ranking", "Scorecard", "StickSlipSummary", "rank", "score",
           "score_result", "summarize"]
