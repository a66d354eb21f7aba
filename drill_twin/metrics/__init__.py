"""Stick-slip metrics on time series (pure numpy)."""

from drill_twin.metrics.stick_slip import REGIMES, StickSlipSummary, summarize

__all__ = ["REGIMES", "StickSlipSummary", "summarize"]
