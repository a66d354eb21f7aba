"""What one evaluation run gives back, and its scorecard (plain numpy; no ROS).

A run, on the rig or through the offline core, gives a :class:`RunOutcome`: a
:class:`~drill_twin.trajectory.Trajectory` (the states, one per control period, the truth,
and the table torque applied in each period; the last state keeps the last period's, as
``simulate()`` writes its final row) with the run's ``success`` flag and ``message`` (why it
failed), the command counts of the simulator's gate and what the evaluation needs to name and
file it. The scorecard of a run is :func:`drill_twin.metrics.score` on its signals, with the
scenario's set-point, events and scoring window: exactly what ``score_result`` computes for an
offline run sampled at the control period.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field

import numpy as np

from drill_twin.trajectory import Trajectory, signal_field

_META = ("controller", "scenario", "success", "message", "counts", "wall_s", "recording",
         "cpu_s", "path")


@dataclass(frozen=True, kw_only=True, eq=False)
class RunOutcome(Trajectory):
    """One (controller, scenario) run. ``path``: where it ran, ``"rig"`` or ``"offline"``;
    ``recording``: its MCAP file (rig runs only); ``cpu_s``: CPU time of its process."""

    controller: str
    scenario: str
    # the axial side of a run with axial dynamics (offline: the model's extra outputs, and
    # the autodriller's block-speed command); absent otherwise
    bit_axial_velocity_m_s: np.ndarray | None = signal_field(
        "m/s", "bit axial velocity (down positive)", optional=True)
    weight_on_bit_n: np.ndarray | None = signal_field("N", "weight on bit", optional=True)
    hook_load_n: np.ndarray | None = signal_field("N", "hook load", optional=True)
    depth_of_cut_m: np.ndarray | None = signal_field("m", "depth of cut per revolution",
                                                     optional=True)
    hoist_speed_m_s: np.ndarray | None = signal_field("m/s", "block speed (down positive)",
                                                      optional=True)
    counts: dict = field(default_factory=dict)
    wall_s: float = 0.0
    recording: str | None = None
    cpu_s: float = 0.0
    path: str = "rig"

    @property
    def ok(self) -> bool:
        return self.success

    @property
    def reason(self) -> str:
        return self.message

    def failing(self, message: str) -> "RunOutcome":
        """A copy marked failed with ``message`` (the signals kept)."""
        from dataclasses import replace

        return replace(self, success=False, message=message)

    def to_bytes(self) -> bytes:
        """An ``.npz`` of the signals and the metadata (the hand-over between processes)."""
        meta = {name: getattr(self, name) for name in _META}
        buf = io.BytesIO()
        np.savez(buf, meta=np.array(json.dumps(meta)),
                 **{name: np.asarray(getattr(self, name), dtype=float) for name in self.signals})
        return buf.getvalue()

    @classmethod
    def from_bytes(cls, data: bytes) -> "RunOutcome":
        with np.load(io.BytesIO(data)) as npz:
            meta = json.loads(str(npz["meta"]))
            return cls(**meta, **{name: npz[name].copy() for name in npz.files
                                  if name != "meta"})

    def save(self, path) -> None:
        from drill_twin.files.atomic import open_replacing

        with open_replacing(path, "wb") as f:      # the parent never reads half a file
            f.write(self.to_bytes())

    @classmethod
    def load(cls, path) -> "RunOutcome":
        with open(path, "rb") as f:
            return cls.from_bytes(f.read())

    @classmethod
    def failed(cls, controller: str, scenario: str, reason: str, **kw) -> "RunOutcome":
        empty = {name: np.empty(0) for name, spec in Trajectory.signal_specs().items()
                 if not spec.optional}
        return cls(controller=controller, scenario=scenario, success=False, message=reason,
                   **{**empty, **kw})

    @classmethod
    def from_trajectory(cls, traj: Trajectory, controller: str, scenario: str,
                        **kw) -> "RunOutcome":
        """The signals of any trajectory (a SimResult, a RigResult) as a run's outcome."""
        mine = cls.signal_specs()
        signals = {name: getattr(traj, name) for name in traj.signals if name in mine}
        extras = getattr(traj, "extras", None) or {}
        signals.update({name: v for name, v in extras.items() if name in mine})
        return cls(controller=controller, scenario=scenario, success=traj.success,
                   message=traj.message, **signals, **kw)


def trace(scenario, dt_s: float):
    """The scenario side of a rig run of ``scenario`` at physics step ``dt_s``
    (:class:`~drill_twin.scenario.trace.ScenarioTrace`: set-point and events by period)."""
    from drill_twin.scenario.trace import ScenarioTrace

    timeline = scenario.timeline(dt_s=dt_s)
    every = int(round(timeline.control_period_s / dt_s))
    return ScenarioTrace(scenario.name, scenario.source, timeline, dt_s, every,
                         scenario.controller.feedback, scenario.score_from_s,
                         wob_setpoint_n=getattr(scenario, "wob_setpoint_n", None))


def score_outcome(outcome: RunOutcome, scenario, dt_s: float):
    """The :class:`~drill_twin.metrics.Scorecard` of a finished run, or None if it failed."""
    from drill_twin.metrics import score

    if not outcome.success:
        return None
    tr = trace(scenario, dt_s)
    case = tr.timeline.initial_case
    t = outcome.time_s
    axial = {} if outcome.weight_on_bit_n is None else dict(
        weight_on_bit_n=outcome.weight_on_bit_n,
        bit_axial_velocity_m_s=outcome.bit_axial_velocity_m_s,
        wob_setpoint_n=tr.wob_setpoint_n)
    return score(t, outcome.bit_speed_rad_s, tr.setpoint_rad_s(t), outcome.surface_torque_nm,
                 outcome.table_torque_nm, outcome.table_angle_rad,
                 case.gear_ratio * case.max_motor_torque_nm, tr.event_times_s,
                 tr.score_from_s, **axial)
