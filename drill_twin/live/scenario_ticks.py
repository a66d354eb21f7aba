"""What the simulator publishes besides the state, tick by tick: the scenario's changes, the
speed set-point and the surface measurements, as a plain class (no rclpy; beside
:mod:`drill_twin.live.pacing`).

The simulator node calls :meth:`ScenarioTicks.before_state` at each control tick k, once the
plant is at t_k and before it publishes the state of tick k, and publishes what it returns,
in this order:

1. the timeline's change of period k is applied to the plant (``Plant.set_case``, through
   :class:`~drill_twin.scenario.driver.PeriodDriver`, the offline run's own driver): so the
   state of tick k is read after it, as offline;
2. ``setpoint_rad_s``: the set-point to publish on ``/drill/speed_setpoint`` (at tick 0
   unless :meth:`ScenarioTicks.announce` gave it before the start, and whenever it
   changes), else ``None``;
3. ``measurements``: the ``/drill/surface_measurements`` messages of tick k, ``(stamp [ns],
   table speed [rad/s] or None, surface torque [N m] or None)``: the samples the sensors
   (:class:`~drill_twin.sensors.SensorBank`, the offline run's) deliver at tick k, oldest
   first, then, unless the last of them was sampled at tick k itself, the tick mark
   ``(t_k, None, None)``. So the last message of every tick is stamped t_k, and no earlier
   one of that tick is newer than t_(k-1): a reader knows tick k is complete when a stamp
   newer than every one before arrives. Held values after it are ``SensorBank.feedback``, what
   the offline loop feeds a law on sensed feedback during period k;
4. ``downhole``: the ``/drill/downhole_measurements`` messages of tick k, ``(stamp [ns],
   one value or None per downhole channel in table order)``, by the same rule (the tick mark
   has no values); held values after it are ``SensorBank.feedback_at("downhole")``.

Without a scenario there is no timeline, the sensors are ideal (one exact sample per tick,
no latency; downhole too) and the set-point is the simulator's ``speed_setpoint_rpm``
(:meth:`ScenarioTicks.set_setpoint` for a live change, published at the next tick).
The final state (tick ``n_periods``) starts no period: nothing changes, the sensors still
sample, so a controller on the measurements can answer it as it answers every state.
"""

from __future__ import annotations

from typing import NamedTuple

from drill_twin.scenario.driver import PeriodDriver
from drill_twin.sensors.channels import PlantReading


class TickOutput(NamedTuple):
    setpoint_rad_s: float | None
    measurements: list
    downhole: list = []


class ScenarioTicks:
    """The simulator's per-tick scenario, set-point and sensor logic for one run.

    ``timeline``: a :class:`~drill_twin.scenario.Timeline` (or None); ``sensors``: a
    :class:`~drill_twin.sensors.SensorModel` (None: ideal); ``tick_ns``: the control period
    in whole nanoseconds (``steps_per_tick * dt_ns``, the state stamps' step).
    """

    def __init__(self, plant, control_period_s: float, tick_ns: int, timeline=None,
                 sensors=None, setpoint_rad_s: float = 0.0):
        from drill_twin.sensors import SensorModel
        from drill_twin.sensors.channels import LOCATIONS, SIGNALS, at

        self.plant, self.timeline, self.tick_ns = plant, timeline, int(tick_ns)
        self.driver = None if timeline is None else PeriodDriver(timeline, plant)
        model = SensorModel() if sensors is None else sensors
        self.bank = model.bind(control_period_s)
        # ideal channels deliver the truth of each tick at once: what the bank would return
        self._ideal = model.ideal()
        self._locations = LOCATIONS
        self._reads = {loc: tuple(SIGNALS[c.signal] for c in at(loc)) for loc in LOCATIONS}
        self._marks = {loc: (None,) * len(at(loc)) for loc in LOCATIONS}
        self.setpoint_rad_s = float(setpoint_rad_s if timeline is None
                                    else timeline.initial_setpoint_rad_s)
        self._unpublished = True          # publish at the first tick
        self.next_tick = 0

    @property
    def case(self):
        """The case in force (the timeline's, once it changed it)."""
        return None if self.driver is None else self.driver.case

    def warm_up(self) -> None:
        """Apply the case of each event, in order, to a scratch plant: the compiled paths
        of ``Plant.set_case`` (a first call compiles, seconds) load now, not mid-run."""
        if self.timeline is None:
            return
        from drill_twin.physics import Plant

        tl = self.timeline
        scratch = Plant(tl.initial_case, self.plant.model, self.plant.dt_s)
        for k in sorted({e.period for e in tl.events} | {tl.next_change(0)}):
            if k < tl.n_periods:
                scratch.set_case(tl.case(k))

    def announce(self) -> float:
        """The set-point in force during period 0, to publish before the run starts (it is
        latched, so every reader holds it before the first state); tick 0 then publishes
        only a change."""
        if self.timeline is not None:
            self.setpoint_rad_s = self.timeline.setpoint_rad_s(0)
        self._unpublished = False
        return self.setpoint_rad_s

    def set_setpoint(self, setpoint_rad_s: float) -> None:
        """A live set-point (no scenario): published at the next tick."""
        if self.timeline is not None:
            raise ValueError("the scenario sets the speed set-point")
        if float(setpoint_rad_s) != self.setpoint_rad_s:
            self.setpoint_rad_s = float(setpoint_rad_s)
            self._unpublished = True

    def before_state(self, k: int, downhole: bool = True, surface: bool = True) -> TickOutput:
        """Tick ``k`` (0, 1, 2, ... in order): apply period k's change, sample the sensors;
        what to publish before the state of tick k. ``downhole=False``: no one reads the
        downhole topic, so its messages are not built (the sensors still sample);
        ``surface=False`` likewise for the surface topic with ideal sensors (sensors with
        noise, delays or drops build theirs: their samples are drawn in any case)."""
        if k != self.next_tick:
            raise ValueError(f"ticks run in order: expected {self.next_tick}, got {k}")
        self.next_tick += 1
        if self.driver is not None and k < self.timeline.n_periods:
            self.driver.apply(k)
            if self.driver.setpoint_rad_s != self.setpoint_rad_s:
                self.setpoint_rad_s = self.driver.setpoint_rad_s
                self._unpublished = True
        setpoint = None
        if self._unpublished:
            setpoint, self._unpublished = self.setpoint_rad_s, False
        p = self.plant
        now_ns = k * self.tick_ns
        if self._ideal:
            if not (surface or downhole):
                return TickOutput(setpoint, [], [])
            reading = PlantReading(p)
            return TickOutput(setpoint,
                              [(now_ns, *[read(reading) for read in self._reads["surface"]])]
                              if surface else [],
                              [(now_ns, *[read(reading) for read in self._reads["downhole"]])]
                              if downhole else [])
        delivered = self.bank.observe(k, p)
        out = {}
        for loc in self._locations:
            msgs = [(m.sample_tick * self.tick_ns,) + values for m in delivered
                    if (values := m.at(loc)) is not None]
            if not msgs or msgs[-1][0] != now_ns:
                msgs.append((now_ns,) + self._marks[loc])
            out[loc] = msgs
        return TickOutput(setpoint, out["surface"], out["downhole"])


def node_scenario(ref: str, case, model: str, dt_s: float, publish_rate_hz: float,
                  duration_s: float):
    """The scenario a simulator node was given (``scenario`` parameter, a path or shipped
    name): ``(scenario, timeline)``, the timeline on the scenario's case (its
    ``case_overrides`` on the node's case, ``timeline.initial_case``) for the scenario's
    duration (the node's ``duration_s`` 0 means the scenario's). Raises
    ValueError (one line) if the node's case, model, rate or duration is not the scenario's,
    or a case it reaches does not suit ``dt_s``."""
    from drill_twin.scenario import load_scenario

    sc = load_scenario(ref)
    plant_case = sc.with_overrides(case)
    if plant_case != sc.case:
        differ = [k for k, v in sc.case.to_dict().items() if plant_case.to_dict()[k] != v]
        raise ValueError(f"scenario {sc.name} runs case {sc.case.case_name}; this node's case "
                         f"differs in {', '.join(differ[:4])}{' ...' if len(differ) > 4 else ''}"
                         f" (give the node the scenario's case)")
    period_s = sc.controller.control_period_s
    checks = (("model", model, sc.model), ("publish_rate_hz", publish_rate_hz, 1.0 / period_s),
              ("duration_s", duration_s or sc.duration_s, sc.duration_s))
    for name, mine, theirs in checks:
        same = mine == theirs if isinstance(mine, str) else \
            abs(mine - theirs) <= 1e-9 * abs(theirs)
        if not same:
            shown = theirs if isinstance(theirs, str) else f"{theirs:g}"
            raise ValueError(f"scenario {sc.name} runs {name} = {shown}, this node "
                             f"{mine if isinstance(mine, str) else format(mine, 'g')}")
    # checks every case the run reaches against the model and dt_s
    return sc, sc.timeline(plant_case, period_s, sc.duration_s, model, dt_s)
