"""The scenario engine: what to apply before each control period (pure, no ROS, no I/O).

A :class:`Timeline` turns a scenario's events into one :class:`~drill_twin.scenario.tracks.Track`
per quantity (each live case key, the speed set-point, the rate of penetration, and the pipe
length that drilling ahead grows) over the control periods ``k = 0 .. n_periods - 1`` of a run.
Changes apply only at period boundaries: that is where the lockstep rig exchanges messages, so
the offline run and the rig apply the same change before the same period. A driver (the offline
loop or the simulator node) does, before period k::

    change = timeline.change(k)            # None when nothing changes at k
    if change is not None:
        if change.case is not None: plant.set_case(change.case)
        if change.setpoint_rad_s is not None: <give the controller the new set-point>

and then samples the state, lets the controller answer, and steps the plant one period.
:meth:`Timeline.next_change` skips the periods where nothing changes.

Semantics, in control periods of length T (``t_k = k T``):

* an event at ``at_s`` applies from the first period with ``t_k >= at_s``;
* ``set``: the new values hold from that period on;
* ``ramp``: a straight line from the value in force to the target over ``over_s``, read at each
  period's midpoint (:mod:`~drill_twin.scenario.tracks`);
* ``bit: off_bottom``: weight on bit 0 from that period; ``bit: on_bottom``: back to the value it
  had when the bit left. No weight-on-bit change is allowed while off bottom;
* with axial dynamics (the hoist is a drive input): ``set``/``ramp`` of ``block_speed_m_s``
  moves the block from that period; ``hoist: pick_up`` raises it at ``speed_m_s`` until the
  bit is ``distance_m`` off the bottom, then holds it (0 m/s); ``hoist: tag_bottom`` lowers it
  at ``speed_m_s`` until the bit touches (weight on bit > 0), then the ``block_speed_m_s``
  in force drives it again. Where the bit is is the plant's state, so those two end in
  :class:`~drill_twin.scenario.driver.PeriodDriver`, on the state at a period's start, the
  same offline and on the rig. A pick-up follows the bit on bottom, a tag a pick-up, and the
  block speed does not change between the two; ``bit:`` events are for a run without
  axial dynamics (the weight on bit is then a number), the hoist ones for one with them;
* drilling ahead at a rate of penetration r (on bottom only): the pipe length is
  ``L(t) = L(t_a) + r (t - t_a)`` from the period ``t_a`` where that rate began, read at each
  period's midpoint and applied through ``Plant.set_case`` once per period, so the line's
  travel time grows in steps of ``r T / c`` (at 30 m/h and T = 10 ms: 83 um of pipe, 26 ns of
  travel time per period). The bit depth grows with it. With axial dynamics the rate of
  penetration is the cutting law's output: a ``rate_of_penetration_m_h`` event is refused, and
  the multi_section string grows by the bit's own advance
  (:class:`~drill_twin.scenario.driver.PeriodDriver`, on the state), not by this track.

Every case the run will see is checked before the run starts: at each breakpoint (an event's
period, a ramp's end, the last period) the case in force is validated by the case schema (and,
given ``model`` and ``dt_s``, against the time-step limit); an error names the event's line.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass

import numpy as np

from drill_twin.case import CaseError
from drill_twin.case.schema import live_keys
from drill_twin.scenario.document import ScenarioError
from drill_twin.scenario.schema import BLOCK, HOIST_ACTIONS, LENGTH, ROP, SETPOINT
from drill_twin.scenario.tracks import Track, period_at, ramp_end_period



@dataclass(frozen=True)
class TimedEvent:
    """An event of the file placed on the period grid."""

    period: int
    time_s: float
    label: str
    index: int
    line: int


@dataclass(frozen=True)
class PeriodChange:
    """What to apply before period ``period``: the new case (``None``: unchanged), the new
    set-point [rad/s] (``None``: unchanged), every changed quantity (SI: set-point rad/s, rate of
    penetration m/s, lengths m) and the file events that start here."""

    period: int
    time_s: float
    changed: dict
    case: object | None
    setpoint_rad_s: float | None
    events: tuple[TimedEvent, ...]
    hoist_m_s: float | None = None      # the new block speed [m/s] (None: unchanged)


class Timeline:
    """The per-period plan of one scenario for one case and control period."""

    def __init__(self, scenario, case=None, control_period_s: float | None = None,
                 duration_s: float | None = None, model: str | None = None,
                 dt_s: float | None = None):
        self.scenario = scenario
        self.initial_case = scenario.case if case is None else case
        for name, value in (("control_period_s", control_period_s),
                            ("duration_s", duration_s)):
            if value is not None and not (isinstance(value, (int, float))
                                          and not isinstance(value, bool)
                                          and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number of seconds, got {value!r}")
        self.control_period_s = float(scenario.controller.control_period_s
                                      if control_period_s is None else control_period_s)
        self.duration_s = float(scenario.duration_s if duration_s is None else duration_s)
        T = self.control_period_s
        n = round(self.duration_s / T)
        if n < 1 or abs(n * T - self.duration_s) > 1e-9 * self.duration_s:
            raise scenario.error(("duration_s",), f"{self.duration_s:g} s must be a whole number "
                                 f"of control periods ({T:g} s)")
        self.n_periods = int(n)
        self._check_latencies()
        self.initial_setpoint_rad_s = scenario.setpoint_rad_s
        c = self.initial_case
        # the live case keys (a bit-rock law's too: asked now) and the string's length
        self.case_tracks = live_keys() + (LENGTH,)
        self.tracks = {name: Track(getattr(c, name), T) for name in self.case_tracks}
        self.tracks[SETPOINT] = Track(self.initial_setpoint_rad_s, T)
        self.tracks[ROP] = Track(0.0, T)
        self.tracks[BLOCK] = Track(c.block_speed_m_s, T)
        self.axial = _axial(c, scenario.model if model is None else model)
        self.initial_bit_depth_m = c.pipe_length_m + c.hwdp_length_m + c.collar_length_m
        self.events: tuple[TimedEvent, ...] = ()
        self._build(scenario.events)
        self._track_dirty = {name: _merge(t.varying(), self.n_periods)
                             for name, t in self.tracks.items()}
        self._track_dirty = {n: r for n, r in self._track_dirty.items() if r}
        self._dirty = _merge([r for t in self.tracks.values() for r in t.varying()]
                             + [(e.period, e.period + 1) for e in self.events],
                             self.n_periods)      # a hoist action changes no track
        self._initial = {**{n: getattr(c, n) for n in self.case_tracks},
                         SETPOINT: self.initial_setpoint_rad_s, ROP: 0.0,
                         BLOCK: c.block_speed_m_s}
        # the case tracks that ever differ from the initial case (the others read as it)
        self._case_moving = tuple(n for n in self.case_tracks
                                  if self.tracks[n].pieces != [("const", self._initial[n])])
        self._check_cases(model, dt_s)

    def _check_latencies(self) -> None:
        """A channel whose latency reaches the end of the run would deliver nothing: the
        controller would never see a sample of it."""
        sensors = self.scenario.sensors
        from drill_twin.sensors.model import CHANNELS

        for name in () if sensors is None else CHANNELS:
            latency = sensors.channel(name).latency_s
            if latency >= self.duration_s:
                raise self.scenario.error(
                    ("sensors", name, "latency_s"),
                    f"{latency:g} s is not shorter than the run ({self.duration_s:g} s): "
                    f"the controller would never see a {name} sample")

    # --- building ---
    def _build(self, events) -> None:
        T, timed = self.control_period_s, []
        busy: dict[str, tuple[int, object]] = {}        # quantity -> (ramp end period, event)
        on_bottom, saved_wob, rop = True, None, 0.0
        picked_up = False                 # between a hoist pick_up and its tag_bottom
        for ev in events:
            k = period_at(ev.at_s, T)
            if k >= self.n_periods:
                raise self._error(ev, f"at_s = {ev.at_s:g} s is at or after the end of the "
                                      f"run ({self.duration_s:g} s)")
            timed.append(TimedEvent(k, k * T, ev.label, ev.index, ev.line))
            self._check_axial(ev)
            if ev.kind in HOIST_ACTIONS:
                if (ev.kind == "pick_up") == picked_up:
                    raise self._error(ev, "the string is already picked up (tag_bottom first)"
                                      if picked_up else "tag_bottom follows a pick_up: the "
                                      "bit is on bottom")
                self._check_free(BLOCK, k, ev, busy)
                picked_up = ev.kind == "pick_up"
                continue
            if picked_up and any(name == BLOCK for name, _ in ev.values):
                raise self._error(ev, f"{BLOCK} cannot change while the string is picked up; "
                                      f"change it after hoist: tag_bottom")
            if ev.kind in ("off_bottom", "on_bottom"):
                if (ev.kind == "off_bottom") != on_bottom:
                    raise self._error(ev, f"the bit is already "
                                          f"{'off' if not on_bottom else 'on'} bottom")
                self._check_free("weight_on_bit_n", k, ev, busy)
                wob = self.tracks["weight_on_bit_n"]
                if ev.kind == "off_bottom":
                    saved_wob = wob.at(k)
                self._add("weight_on_bit_n", k, ("const", 0.0 if ev.kind == "off_bottom"
                                                  else saved_wob), ev)
                on_bottom = ev.kind == "on_bottom"
                self._drill(k, rop if on_bottom else 0.0, ev)
                continue
            for name, value in ev.values:
                self._check_free(name, k, ev, busy)
                if name == "weight_on_bit_n" and not on_bottom:
                    raise self._error(ev, "weight_on_bit_n cannot change while the bit is off "
                                          "bottom; change it after bit: on_bottom")
                if name == ROP:
                    rop = value
                    self._add(ROP, k, ("const", value), ev)
                    self._drill(k, rop if on_bottom else 0.0, ev)
                elif ev.kind == "set":
                    self._add(name, k, ("const", value), ev)
                else:
                    self._ramp(name, k, value, ev, busy)
        self.events = tuple(timed)
        self._events_at: dict[int, tuple[TimedEvent, ...]] = {}
        for e in timed:
            self._events_at[e.period] = self._events_at.get(e.period, ()) + (e,)

    def _check_axial(self, ev) -> None:
        """Hoist events and the block speed need axial dynamics; bit events need none."""
        hoist = ev.kind in HOIST_ACTIONS or any(name == BLOCK for name, _ in ev.values)
        if hoist and not self.axial:
            what = f"hoist: {ev.kind}" if ev.kind in HOIST_ACTIONS else BLOCK
            raise self._error(ev, f"{what} needs axial dynamics (model lumped_axial with "
                                  f"axial_dynamics: 1.0): without them the hoist moves nothing")
        if self.axial and any(name == ROP for name, _ in ev.values):
            raise self._error(ev, f"{ROP} is an output with axial dynamics: the bit drills "
                                  f"ahead by the cutting law (bit_rock_law rgd) and the string "
                                  f"grows by the bit's own advance; set the block speed "
                                  f"({BLOCK}) or an autodriller instead")
        if self.axial and ev.kind in ("off_bottom", "on_bottom"):
            instead = "pick_up" if ev.kind == "off_bottom" else "tag_bottom"
            raise self._error(ev, f"bit: {ev.kind} sets the weight on bit of a run without "
                                  f"axial dynamics; here the axial balance makes it: use "
                                  f"hoist: {instead}")

    def _ramp(self, name, k, target, ev, busy) -> None:
        T, track = self.control_period_s, self.tracks[name]
        t0 = k * T
        if t0 + ev.over_s > self.duration_s * (1 + 1e-12):
            raise self._error(ev, f"the ramp ends at {t0 + ev.over_s:g} s, after the end of the "
                                  f"run ({self.duration_s:g} s)", ("over_s",))
        end = ramp_end_period(k, t0, ev.over_s, T)
        start_value = track.at(k)
        if end > k:
            self._add(name, k, ("ramp", start_value, target, t0, ev.over_s), ev)
        self._add(name, end, ("const", target), ev, tail=True)
        busy[name] = (end, ev)

    def _drill(self, k, rate_m_s, ev) -> None:
        track = self.tracks[LENGTH]
        length = track.exact_at_time(k * self.control_period_s)
        piece = ("line", length, rate_m_s, k * self.control_period_s) if rate_m_s > 0 \
            else ("const", length)
        self._add(LENGTH, k, piece, ev, tail=True)

    def _add(self, name, k, piece, ev, tail=False) -> None:
        clash = self.tracks[name].add(k, piece, ev, tail)
        if clash is not None and clash is not ev:
            raise self._error(ev, f"{name} is changed twice at t = {k * self.control_period_s:g}"
                                  f" s (also by the event on line {clash.line})")

    def _check_free(self, name, k, ev, busy) -> None:
        if name in busy and k < busy[name][0]:
            other = busy[name][1]
            raise self._error(ev, f"{name} is still ramping (the ramp on line {other.line} "
                                  f"ends at {busy[name][0] * self.control_period_s:g} s)")

    def _error(self, ev, text, sub=()) -> ScenarioError:
        return self.scenario.error(("events", ev.index) + tuple(sub), text)

    def _check_cases(self, model, dt_s) -> None:
        """Validate the case in force at every breakpoint; the error names the event."""
        from drill_twin.physics.plant import DtError, check_dt

        owners: dict[int, object] = {}
        for track in self.tracks.values():
            for start, owner in zip(track.starts, track.owners):
                if owner is not None:
                    owners[start] = owner
        length_owner = self.tracks[LENGTH].owners[-1]
        if length_owner is not None:
            owners[self.n_periods - 1] = length_owner
        for k in sorted(owners):
            if k >= self.n_periods:
                continue
            values = {name: self.tracks[name].at(k) for name in self.case_tracks}
            try:
                case = self.initial_case.with_changes(**values)
                if model is not None and dt_s is not None:
                    check_dt(case, model, dt_s)
            except (CaseError, DtError) as exc:
                text = str(exc)
                prefix = f"{self.initial_case.case_name}: "
                text = text[len(prefix):] if text.startswith(prefix) else text
                raise self._error(owners[k], f"at t = {k * self.control_period_s:g} s: "
                                             f"{text}") from None

    # --- reading ---
    def values(self, k: int) -> dict[str, float]:
        """Every quantity in force during period ``k`` (SI)."""
        return {name: track.at(k) for name, track in self.tracks.items()}

    def case(self, k: int):
        """The case in force during period ``k`` (the tracks that never leave the initial
        case's value are its own: read as it)."""
        return _with_values(self.initial_case,
                            {name: self.tracks[name].at(k) for name in self._case_moving})

    def setpoint_rad_s(self, k: int) -> float:
        return self.tracks[SETPOINT].at(k)

    def bit_depth_m(self, k: int) -> float:
        """Measured depth of the bit during period ``k``: the string's length."""
        return self.initial_bit_depth_m + (self.tracks[LENGTH].at(k)
                                           - self.initial_case.pipe_length_m)

    def series(self, name: str, periods) -> np.ndarray:
        """Vectorised :meth:`values` of one quantity (``bit_depth_m`` too)."""
        if name == "bit_depth_m":
            return self.initial_bit_depth_m + (self.tracks[LENGTH].series(periods)
                                               - self.initial_case.pipe_length_m)
        return self.tracks[name].series(periods)

    def next_change(self, k: int) -> int:
        """The first period ``>= k`` where something may change (``n_periods`` if none)."""
        if _inside(self._dirty, k):
            return k
        i = bisect_right(self._dirty, (k, float("inf")))
        return self._dirty[i][0] if i < len(self._dirty) else self.n_periods

    def change(self, k: int) -> PeriodChange | None:
        """What changes before period ``k`` compared with period ``k - 1`` (for k = 0: with
        the scenario's initial case and set-point); ``None`` if nothing does."""
        starting = self._events_at.get(k, ())
        moving = [name for name, ranges in self._track_dirty.items() if _inside(ranges, k)]
        if not moving and not starting:
            return None
        changed = {}
        for name in moving:
            track = self.tracks[name]
            now = track.at(k)
            if now != (track.at(k - 1) if k > 0 else self._initial[name]):
                changed[name] = now
        if not changed and not starting:
            return None
        case = self.case(k) if any(n in changed for n in self.case_tracks) else None
        return PeriodChange(k, k * self.control_period_s, changed, case,
                            changed.get(SETPOINT), starting, changed.get(BLOCK))

    def block_speed_m_s(self, k: int) -> float:
        """The block speed the scenario sets during period ``k`` (a hoist action aside)."""
        return self.tracks[BLOCK].at(k)


def _axial(case, model: str) -> bool:
    """The run has axial dynamics (False for a model name no registry knows: the run then
    fails on its own words)."""
    from drill_twin.physics.plant import has_axial_dynamics

    try:
        return has_axial_dynamics(case, model)
    except ValueError:
        return False


def _with_values(case, values):
    """``case.with_changes(**values)`` without re-running the validation and the frozen
    ``__init__`` (a tenth of the cost, once per period while drilling ahead). Safe because
    every case the timeline can produce was validated at the breakpoints when it was built.
    As ``with_changes`` does, a new ``pipe_length_m`` lengthens the top section too where that
    section is the drill pipe (the multi_section model reads ``section_lengths_m``, so its
    string grows), and the sections the case caches are computed anew (its well path, which
    no live key changes, is kept)."""
    new = object.__new__(type(case))
    new.__dict__.update(case.__dict__)
    new.__dict__.pop("sections", None)
    lengths = case.section_lengths_m
    if LENGTH in values and lengths and lengths[0] == case.pipe_length_m:
        values = {**values, "section_lengths_m":
                  (lengths[0] + (values[LENGTH] - case.pipe_length_m),) + lengths[1:]}
    new.__dict__.update(values)
    return new


def _inside(ranges, k) -> bool:
    i = bisect_right(ranges, (k, float("inf"))) - 1
    return i >= 0 and ranges[i][0] <= k < ranges[i][1]


def _merge(ranges, n) -> list[tuple[int, int]]:
    out: list[list[int]] = []
    for start, end in sorted((s, n if e is None else e) for s, e in ranges):
        start, end = min(start, n), min(end, n)
        if start >= end:
            continue
        if out and start <= out[-1][1]:
            out[-1][1] = max(out[-1][1], end)
        else:
            out.append([start, end])
    return [tuple(r) for r in out]
