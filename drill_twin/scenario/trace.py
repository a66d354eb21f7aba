"""What a result keeps of the scenario that made it: the timeline, read at the samples."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drill_twin.scenario.schema import LENGTH, SETPOINT


@dataclass
class ScenarioTrace:
    """The scenario side of a run (``SimResult.scenario``): its timeline, the step grid and
    the scoring window. ``series(name, time_s)`` reads any quantity at sample times."""

    name: str
    source: str
    timeline: object
    dt_s: float
    steps_per_period: int
    feedback: str
    score_from_s: float
    hoist_log: tuple = ()       # (period, what): each hoist action's start and end, as run
    wob_setpoint_n: float | None = None      # the autodriller's (None: none, or ROP mode)
    length_log: tuple = ()      # (period, pipe length [m]): each growth by the bit, as run

    def periods(self, time_s) -> np.ndarray:
        """Control period of each sample time (a sample at t_k belongs to period k; the final
        sample, at the end, to the last period)."""
        steps = np.rint(np.asarray(time_s, dtype=float) / self.dt_s).astype(np.int64)
        return np.minimum(steps // self.steps_per_period, self.timeline.n_periods - 1)

    def series(self, name: str, time_s) -> np.ndarray:
        """A quantity (a live case key, ``pipe_length_m``, ``bit_depth_m``,
        ``speed_setpoint_rpm`` in rad/s, ``rate_of_penetration_m_h`` in m/s) at sample times;
        a string grown by the bit (axial dynamics) gives its lengths and depths as run."""
        periods = self.periods(time_s)
        if self.length_log and name in (LENGTH, "bit_depth_m"):
            tl = self.timeline
            at = np.array([k for k, _ in self.length_log])
            lengths = np.r_[tl.initial_case.pipe_length_m, [v for _, v in self.length_log]]
            length = lengths[np.searchsorted(at, periods, side="right")]
            if name == LENGTH:
                return length
            return tl.initial_bit_depth_m + (length - tl.initial_case.pipe_length_m)
        return self.timeline.series(name, periods)

    def setpoint_rad_s(self, time_s) -> np.ndarray:
        return self.series(SETPOINT, time_s)

    @property
    def event_times_s(self) -> tuple[float, ...]:
        """Times at which the file's events apply (one entry per period with events)."""
        return tuple(sorted({e.time_s for e in self.timeline.events}))

    @property
    def event_labels(self) -> dict[float, str]:
        labels: dict[float, list[str]] = {}
        for e in self.timeline.events:
            labels.setdefault(e.time_s, []).append(e.label)
        return {t: "; ".join(v) for t, v in labels.items()}
