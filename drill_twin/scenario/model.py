"""A loaded scenario: plain, validated data in SI (see :mod:`drill_twin.scenario.loader`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from drill_twin.scenario.document import Document, ScenarioError
from drill_twin.scenario.schema import quantities


@dataclass(frozen=True)
class Event:
    """One entry of ``events``: ``kind`` is set, ramp, off_bottom, on_bottom, pick_up or
    tag_bottom (a hoist action: ``speed_m_s``, ``distance_m``); ``values``
    the (quantity, SI value) pairs of a set or ramp; ``index`` its position in the file."""

    index: int
    line: int
    at_s: float
    kind: str
    values: tuple[tuple[str, float], ...] = ()
    over_s: float | None = None
    label: str = ""
    speed_m_s: float | None = None      # pick_up, tag_bottom: the block's speed (magnitude)
    distance_m: float | None = None     # pick_up: the bit's clearance off the bottom

    def describe(self) -> str:
        """The event in the file's units, for people."""
        if self.kind == "pick_up":
            return f"pick up {self.distance_m:g} m off bottom at {self.speed_m_s:g} m/s"
        if self.kind == "tag_bottom":
            return f"tag bottom at {self.speed_m_s:g} m/s"
        if self.kind in ("off_bottom", "on_bottom"):
            return f"bit {self.kind.replace('_', ' ')}"
        known = quantities()
        parts = ", ".join(f"{n} = {v / known[n].to_si:g}" for n, v in self.values)
        return f"{self.kind} {parts}" + (f" over {self.over_s:g} s" if self.kind == "ramp" else "")


@dataclass(frozen=True)
class ControllerHints:
    """What the scenario suggests for the controller; a run may override each."""

    law: str | None = None
    gains: tuple[tuple[str, float], ...] = ()
    control_period_s: float = 0.01
    feedback: str = "truth"


@dataclass(frozen=True)
class AutodrillerHints:
    """The scenario's autodriller (docs/control.md): ``mode`` wob or rop, ``setpoint`` in SI
    (N or m/s), the weight it reads, its time constant and gain overrides (SI)."""

    mode: str
    setpoint: float
    feedback: str = "surface"
    time_constant_s: float = 20.0
    gains: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario file. ``case`` is the scenario's case with its overrides applied;
    ``setpoint_rpm`` the set-point at t = 0 (:attr:`setpoint_rad_s` in SI); ``sensors`` a
    :class:`~drill_twin.sensors.SensorModel` or ``None``."""

    name: str
    description: str
    source: str
    case_ref: str
    case: object
    model: str
    duration_s: float
    setpoint_rpm: float
    score_from_s: float
    controller: ControllerHints
    sensors: object | None
    events: tuple[Event, ...]
    case_overrides: tuple[tuple[str, object], ...] = ()
    objective: object = None        # drill_twin.metrics.Objective: what counts as drilling
    autodriller: AutodrillerHints | None = None     # the hoist's loop, if any
    doc: Document = field(repr=False, default=None)

    @property
    def setpoint_rad_s(self) -> float:
        """The set-point at t = 0 [rad/s], converted as the control laws convert rpm."""
        from drill_twin.units import RAD_S_PER_RPM

        return float(self.setpoint_rpm) * RAD_S_PER_RPM

    def with_overrides(self, case):
        """``case`` with the scenario's ``case_overrides`` (running it on another case)."""
        return case.with_changes(**dict(self.case_overrides)) if self.case_overrides else case

    def error(self, path, text: str) -> ScenarioError:
        """A one-line error at ``path`` of the file (``("events", 2, "over_s")``)."""
        return self.doc.error(tuple(path), text)

    def timeline(self, case=None, control_period_s=None, duration_s=None, model=None,
                 dt_s=None):
        """The per-period plan (:class:`~drill_twin.scenario.timeline.Timeline`) for a case
        and control period (default: the scenario's own)."""
        from drill_twin.scenario.timeline import Timeline

        return Timeline(self, case, control_period_s, duration_s, model, dt_s)

    def make_controller(self, case=None, law: str | None = None, **gains):
        """The hinted law (or ``law``) at the initial set-point, the hinted gains updated by
        ``gains``. Raises :class:`ScenarioError` when the scenario names no law."""
        from drill_twin.control import make_controller

        law = law or self.controller.law
        if law is None:
            raise self.error(("controller",), "no controller: name controller.law in the "
                             "scenario or give one to the run")
        hinted = dict(self.controller.gains) if law == self.controller.law else {}
        return make_controller(law, self.case if case is None else case,
                               setpoint_rpm=self.setpoint_rpm,
                               **{**hinted, **gains})

    def make_autodriller(self, case=None):
        """The scenario's autodriller (None without one), at the initial table set-point."""
        if self.autodriller is None:
            return None
        from drill_twin.control import Autodriller

        a = self.autodriller
        return Autodriller(self.case if case is None else case, mode=a.mode,
                           setpoint=a.setpoint, speed_setpoint_rpm=self.setpoint_rpm,
                           feedback=a.feedback, time_constant_s=a.time_constant_s,
                           **dict(a.gains))

    @property
    def wob_setpoint_n(self) -> float | None:
        """The autodriller's WOB set-point [N] (None: no autodriller, or ROP mode)."""
        a = self.autodriller
        return a.setpoint if a is not None and a.mode == "wob" else None
