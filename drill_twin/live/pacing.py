"""When the simulator advances: the lockstep answers, the realtime command timeout and the
lockstep watchdog, as a plain class (no rclpy; beside :mod:`drill_twin.live.command_gate`).

The simulator node feeds :class:`Pacing` what happened, with the time of
``time.monotonic_ns()``, and acts on the :class:`Event` list it gets back, in order:

* :meth:`Pacing.start` once the state at t = 0 is out: the answer window opens then, so the
  node's own work in publishing it is not counted against the controller;
* :meth:`Pacing.command` for each command (``accepted``: not rejected by the gate). Lockstep:
  the command answers the newest state, the node advances (a rejected one answers too: the
  last valid torque is held). Realtime: a rejected command is not heard from, so a
  controller sending only NaN gets the timeout policy. With ``hoist_answers`` (lockstep), a
  state needs a ``"hoist"`` answer as well as its ``"torque"`` one, in either order: the
  node advances on the second; :meth:`Pacing.answered` says whether a channel already
  answered the waiting state (a second answer is the node's to count, never applied);
* :meth:`Pacing.timer_tick` on each realtime timer tick: the timeout policy, then a step;
* :meth:`Pacing.watchdog` now and then: a lockstep controller that did not answer within
  ``command_timeout_s`` is a stall (reported once; its answer resumes the run);
* :meth:`Pacing.published` once the state that waits for its answer is out (after an
  ADVANCE): the answer window opens then too, so the node's own work on the tick (the step,
  a scenario's case change, a set-point's acknowledgement) is not counted either.
"""

from __future__ import annotations

import enum

NS_PER_S = 1_000_000_000


class Event(enum.Enum):
    ADVANCE = "advance"                # step one control period and publish the state
    FINISHED = "finished"              # that was the last tick of duration_s
    RESUMED = "resumed"                # realtime: a command after a timeout
    ANSWERED_AGAIN = "answered again"  # lockstep: the stalled step got its answer
    TIMEOUT_HOLD = "timeout hold"      # realtime: no command for command_timeout_s: hold
    TIMEOUT_ZERO = "timeout zero"      # ... or apply zero torque (the policy)
    STALLED = "stalled"                # lockstep: no answer within command_timeout_s


class Pacing:
    """The simulator's clock logic. ``tick`` is the index k of the last published state;
    ``max_ticks`` the last one to take (-1: no end). ``idle_s`` is the silence [s] that
    caused the latest timeout or stall, ``stalled_tick`` the step of the latest stall."""

    def __init__(self, lockstep: bool, command_timeout_s: float, timeout_policy: str,
                 max_ticks: int = -1, hoist_answers: bool = False):
        self.lockstep = lockstep
        self.channels = ("torque", "hoist") if lockstep and hoist_answers else ("torque",)
        self._in: set = set()             # the channels that answered the waiting state
        self.command_timeout_s, self.timeout_policy = command_timeout_s, timeout_policy
        self.max_ticks = max_ticks
        self.tick = 0
        self.started = self.finished = self.stalled = self.timed_out = False
        self.awaiting = False             # lockstep: the newest state waits for its answer
        self.timeouts = 0
        self.last_event_ns = 0            # the state at t = 0 went out / the last command
        self.idle_s = 0.0
        self.stalled_tick = -1

    def start(self, now_ns: int) -> None:
        self.started = True
        self.last_event_ns = now_ns
        self.awaiting = self.lockstep and self.max_ticks != 0

    def halt(self) -> None:
        """Advance no more (a verdict on the run is in): commands are still heard, no
        watchdog."""
        self.awaiting = False

    def published(self, now_ns: int) -> None:
        """Lockstep: the state that waits for its answer went out at ``now_ns``."""
        if self.lockstep and self.awaiting:
            self.last_event_ns = now_ns

    def answered(self, channel: str) -> bool:
        """Lockstep: ``channel`` already answered the state waiting for its answers."""
        return channel in self._in

    def missing(self) -> tuple:
        """The channels the waiting state still needs an answer on."""
        return tuple(c for c in self.channels if c not in self._in)

    def command(self, accepted: bool, now_ns: int, channel: str = "torque") -> list[Event]:
        if not (accepted or self.lockstep):
            return []
        if self.lockstep and self.awaiting and len(self.channels) > 1:
            self.last_event_ns = now_ns
            self._in.add(channel)
            if self.missing():
                return []
            self._in.clear()
        self.last_event_ns = now_ns
        events = []
        if self.timed_out:
            self.timed_out = False
            events.append(Event.RESUMED)
        if self.lockstep and self.awaiting:
            if self.stalled:
                self.stalled = False
                events.append(Event.ANSWERED_AGAIN)
            events += self._advance()
        return events

    def timer_tick(self, now_ns: int) -> list[Event]:
        if self.finished:
            return []
        events = []
        idle_s = self._idle_s(now_ns)
        if not self.timed_out and idle_s > self.command_timeout_s:
            self.timed_out, self.idle_s = True, idle_s
            self.timeouts += 1
            events.append(Event.TIMEOUT_ZERO if self.timeout_policy == "zero"
                          else Event.TIMEOUT_HOLD)
        return events + self._advance()

    def watchdog(self, now_ns: int) -> list[Event]:
        if not (self.lockstep and self.awaiting) or self.stalled:
            return []
        idle_s = self._idle_s(now_ns)
        if idle_s <= self.command_timeout_s:
            return []
        self.stalled, self.idle_s, self.stalled_tick = True, idle_s, self.tick
        self.timeouts += 1
        return [Event.STALLED]

    def _idle_s(self, now_ns: int) -> float:
        return (now_ns - self.last_event_ns) / NS_PER_S

    def _advance(self) -> list[Event]:
        self.tick += 1
        if self.tick == self.max_ticks:
            self.finished, self.awaiting = True, False
            return [Event.ADVANCE, Event.FINISHED]
        return [Event.ADVANCE]
