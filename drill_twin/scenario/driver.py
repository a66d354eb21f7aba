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
"""

from __future__ import annotations


class PeriodDriver:
    """The timeline's changes applied to ``plant`` (a :class:`~drill_twin.physics.Plant`)."""

    def __init__(self, timeline, plant):
        self.timeline, self.plant = timeline, plant
        self.setpoint_rad_s = timeline.initial_setpoint_rad_s
        self.next_change = 0          # the first period >= the next one that may change
        self.case = timeline.initial_case
        self.hoist_action = None      # the running pick_up / tag_bottom (a scenario Event)
        self.hoist_log: list = []     # (period, what) each hoist action's start and end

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
        if change is not None:
            if change.case is not None:
                self.plant.set_case(change.case)
                self.case = change.case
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
