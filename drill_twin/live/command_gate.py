"""The simulator's gate for incoming motor-torque and hoist commands (plain Python, no rclpy).

A NaN or infinite command is rejected and counted, and the last valid command is kept; a
torque beyond +-max is clamped and counted. A hoist speed beyond +-:data:`MAX_HOIST_SPEED_M_S`
is rejected (no hoist moves a string that fast: it is a unit or sign mistake, not a
command to follow at the limit). The node never fails on a command.

Lockstep answers that answer no state waiting for one are counted apart and never reach the
torque: ``dropped``, a stamped command whose stamp is not the current state's (a second or a
stale answer: the pairing stays exact); ``extra``, a plain Float64 command beyond one answer
per state (before the first state, or after the answer to the last one): a plain command
says nothing of the state it answers, so an extra one seen means the pairing of commands and
states may have been off during the run.
"""

from __future__ import annotations

import math

MAX_HOIST_SPEED_M_S = 5.0      # a drawworks hoists at up to ~2-3 m/s and lowers slower



class CommandGate:
    """Last valid motor torque [N m] and the counts of what arrived."""

    def __init__(self, max_motor_torque_nm: float):
        self.max_motor_torque_nm = float(max_motor_torque_nm)
        self.motor_torque_nm = 0.0
        self.received = self.rejected = self.clamped = 0
        self.dropped = self.extra = 0
        self.hoist_speed_m_s: float | None = None   # the last valid hoist command, or none
        self.hoist_fresh = False        # a valid hoist command since the plant last took one
        self.hoist_received = self.hoist_rejected = self.hoist_extra = 0

    def accept(self, value) -> str:
        """Take one command; returns ``"ok"``, ``"clamped"`` or ``"rejected"``."""
        self.received += 1
        try:
            value = float(value)
        except (TypeError, ValueError):
            value = math.nan
        if not math.isfinite(value):
            self.rejected += 1
            return "rejected"
        limit = self.max_motor_torque_nm
        if abs(value) > limit:
            self.clamped += 1
            self.motor_torque_nm = math.copysign(limit, value)
            return "clamped"
        self.motor_torque_nm = value
        return "ok"

    def accept_hoist(self, value) -> str:
        """Take one hoist command [m/s, down positive]; returns ``"ok"`` or ``"rejected"``."""
        self.hoist_received += 1
        try:
            value = float(value)
        except (TypeError, ValueError):
            value = math.nan
        if not (math.isfinite(value) and abs(value) <= MAX_HOIST_SPEED_M_S):
            self.hoist_rejected += 1
            return "rejected"
        self.hoist_speed_m_s, self.hoist_fresh = value, True
        return "ok"

    def take_hoist(self) -> float | None:
        """The hoist speed to apply from now on, None if no valid one came since the last
        take (the plant then holds its own: a scenario's, the case's)."""
        fresh, self.hoist_fresh = self.hoist_fresh, False
        return self.hoist_speed_m_s if fresh else None

    def drop_hoist(self) -> int:
        """Count a hoist command that answers no waiting state; returns the count so far."""
        self.hoist_received += 1
        self.hoist_extra += 1
        return self.hoist_extra

    def zero(self) -> None:
        """Command timeout with the ``zero`` policy: no torque until a new command."""
        self.motor_torque_nm = 0.0

    def drop(self, kind: str) -> int:
        """Count a command that answers no waiting state (``"dropped"`` or ``"extra"``, see
        the module); the torque is unchanged. Returns the count of that kind so far."""
        self.received += 1
        setattr(self, kind, getattr(self, kind) + 1)
        return getattr(self, kind)

    def counts(self) -> dict:
        """The torque commands' counts, and the hoist's once a hoist command came."""
        c = {"received": self.received, "rejected": self.rejected, "clamped": self.clamped,
             "dropped": self.dropped, "extra": self.extra}
        if self.hoist_received:
            c.update(hoist_received=self.hoist_received, hoist_rejected=self.hoist_rejected,
                     hoist_extra=self.hoist_extra)
        return c


def answer_problem(counts: dict) -> str:
    """Why a lockstep run's pairing of commands and states cannot be trusted ('' if it can):
    plain commands beyond one answer per state (``extra``). Stamped commands with another
    state's stamp (``dropped``) never reached the torque, so they leave the run exact."""
    extra = int(counts.get("extra", 0))
    hoist = int(counts.get("hoist_extra", 0))
    if hoist and not extra:
        return (f"{hoist} of {counts.get('hoist_received', 0)} hoist speed commands answered "
                f"no state (more than one answer per state), so commands and states may have "
                f"been paired wrongly")
    if not extra:
        return ""
    return (f"{extra} of {counts.get('received', 0)} motor torque commands on the plain "
            f"Float64 topic answered no state (more than one answer per state); it cannot "
            f"say which state it answers, so commands and states may have been paired "
            f"wrongly (answer on the stamped topic with the state's stamp)")
