"""Applying a timeline to a plant, period by period: the one piece that the offline run
(:mod:`drill_twin.scenario.offline`) and the simulator node
(:mod:`drill_twin.live.scenario_ticks`) share, so both apply the same change before the same
period (pure, no ROS).

    driver = PeriodDriver(timeline, plant)
    for k in range(timeline.n_periods):
        driver.apply(k)                  # the case (Plant.set_case) and the set-point of k
        ... driver.setpoint_rad_s ...    # what the controller gets during period k
        # sample the state (and the sensors), the controller answers, step one period

:meth:`PeriodDriver.apply` is cheap on the periods where nothing changes (it knows the next
one, :meth:`~drill_twin.scenario.Timeline.next_change`), so a driver may call it every
period, or only at :attr:`PeriodDriver.next_change` and skip the quiet stretch between.

The hoist (a run with axial dynamics): a new block speed of the timeline goes to the plant's
hoist input (``Plant.set_hoist_speed``). A hoist action (``pick_up``, ``tag_bottom``) runs
until its end condition holds on the plant's state at a period's start: the bit's clearance
off the bottom, ``-depth_of_cut_m / bit_blade_count``, reaching ``distance_m`` (the block then
stops), or a weight on bit above 0 (the block then goes on at the timeline's block speed).
While one runs, :attr:`PeriodDriver.next_change` is the next period, so it is looked at every
period. A hoist command on the rig (``/drill/hoist_speed_cmd``) overrides the scenario's from
the period it arrives in.

Drilling ahead with axial dynamics (the multi_section model, ``axial_dynamics: 1.0``, the
``rgd`` law): the rate of penetration is the cutting law's output, so the string grows by the
bit's own advance, not by a scenario rate. Before each period the pipe length is
``L = L_0 + max(U)``, ``U`` the bit's depth from its start (``Plant.bit_travel_m``, the axial
state at the period's start) and the maximum over the periods so far (the hole's bottom: a
string picked up off bottom keeps its length). The bit is looked at every period
(:attr:`PeriodDriver.next_change` is then the next one); once ``L`` exceeds the length in
force by :data:`GROWTH_STEP_M`, the case in force with that ``pipe_length_m`` goes to
``Plant.set_case`` (the top section lengthens; the model carries the waves over without a
kick). :attr:`PeriodDriver.pipe_length_m` is the length in force, at most
:data:`GROWTH_STEP_M` short of the bit's advance: 5 mm, against the string's own stretch of
tens of centimetres under the weight on bit and a wave step of 3 m; a period's advance (83 um
at 30 m/h and 10 ms) would cost a live change (0.5 ms) every period: 60 s of drilling offline
3.4 s against 0.39 s with the 5 mm step (0.12 s without growth).
"""

from __future__ import annotations

from drill_twin.scenario.schema import LENGTH
from drill_twin.scenario.timeline import _with_values

GROWTH_STEP_M = 5e-3      # the string grows once the bit is this much deeper than it accounts


def grows_from_bit(timeline, plant) -> bool:
    """The string grows by the bit's advance: a run with axial dynamics of a model whose
    contract says so (``grows_from_bit``: its live change carries the axial waves over a
    growth; the multi_section model's does, the lumped_axial string keeps its length)."""
    return bool(timeline.axial and plant.spec.grows_from_bit and plant.axial)


class PeriodDriver:
    """The timeline's changes applied to ``plant`` (a :class:`~drill_twin.physics.Plant`)."""

    def __init__(self, timeline, plant):
        self.timeline, self.plant = timeline, plant
        self.setpoint_rad_s = timeline.initial_setpoint_rad_s
        self.next_change = 0          # the first period >= the next one that may change
        self.case = timeline.initial_case
        self.hoist_action = None      # the running pick_up / tag_bottom (a scenario Event)
        self.hoist_log: list = []     # (period, what) each hoist action's start and end
        self.grows = grows_from_bit(timeline, plant)
        self.pipe_length_m = timeline.initial_case.pipe_length_m
        self._deepest_m = 0.0         # the bit's deepest advance from its start [m]
        self.length_log: list = []    # (period, pipe length [m]) each growth by the bit

    def apply(self, k: int):
        """Apply what changes before period ``k`` (periods in increasing order; any may be
        skipped while ``k < next_change``); returns the
        :class:`~drill_twin.scenario.PeriodChange` or ``None``."""
        if k < self.next_change:
            return None
        if self.hoist_action is not None:
            self._hoist_done(k)
        change = self.timeline.change(k)
        self.next_change = self.timeline.next_change(k + 1)
        case = None if change is None else change.case
        if self.grows:
            length = self.pipe_length_m
            case = self._grown(case)
            self.next_change = k + 1
            if self.pipe_length_m != length:
                self.length_log.append((k, self.pipe_length_m))
        if case is not None:
            self.plant.set_case(case)
            self.case = case
        if change is not None:
            if change.setpoint_rad_s is not None:
                self.setpoint_rad_s = change.setpoint_rad_s
            if change.hoist_m_s is not None:
                self.plant.set_hoist_speed(change.hoist_m_s)
            for timed in change.events:
                ev = self.timeline.scenario.events[timed.index]
                if ev.kind in ("pick_up", "tag_bottom"):
                    self.hoist_action = ev
                    self.hoist_log.append((k, ev.kind))
                    self.plant.set_hoist_speed(-ev.speed_m_s if ev.kind == "pick_up"
                                               else ev.speed_m_s)
        if self.hoist_action is not None:
            self.next_change = k + 1
        return change

    def _grown(self, case):
        """The case to apply (``case``, the timeline's new one, or ``None``) with the pipe
        length the bit's deepest advance gives; ``None`` if nothing changes."""
        travel = self.plant.bit_travel_m
        if travel > self._deepest_m:
            self._deepest_m = travel
        length = self.timeline.initial_case.pipe_length_m + self._deepest_m
        if length < self.pipe_length_m + GROWTH_STEP_M:
            if case is None:
                return None
            length = self.pipe_length_m         # a case change keeps the length in force
        self.pipe_length_m = length
        return _with_values(self.case if case is None else case, {LENGTH: length})

    def _hoist_done(self, k: int) -> None:
        """End the running hoist action if its condition holds on the state at period k."""
        ev, p = self.hoist_action, self.plant
        if ev.kind == "pick_up":
            if -p.depth_of_cut_m / self.case.bit_blade_count < ev.distance_m:
                return
            p.set_hoist_speed(0.0)
        else:
            if not p.weight_on_bit_n > 0.0:
                return
            p.set_hoist_speed(self.timeline.block_speed_m_s(k))
        self.hoist_action = None
        self.hoist_log.append((k, "off bottom" if ev.kind == "pick_up" else "on bottom"))
