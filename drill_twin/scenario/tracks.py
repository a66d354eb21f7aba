"""One scenario quantity over the control periods: a list of pieces, evaluated per period.

A piece starts at a control period and holds until the next piece starts:

* ``("const", v)``: the value v;
* ``("ramp", v0, v1, t0, over)``: the straight line from v0 at t0 to v1 at t0 + over, read at
  the period's midpoint ``t_mid = (k + 1/2) T``: ``v0 + (v1 - v0) * ((t_mid - t0) / over)``;
  the ramp's last period is the last one whose midpoint is before t0 + over, and a
  ``("const", v1)`` piece follows it;
* ``("line", v0, rate, t0)``: ``v0 + rate * (t_mid - t0)`` (drilling ahead).

Reading at the midpoint makes the staircase that the plant sees have the exact mean of the
continuous value over each period (the error is second order in T, as for a table-torque
function that ``simulate()`` samples at step midpoints). :meth:`Track.at` and
:meth:`Track.series` evaluate the same expressions in the same order, so a scalar read and a
vectorised one give the same floats.
"""

from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np


class Track:
    """The pieces of one quantity; ``owners[i]`` is the event that made piece i (``None``
    for the initial value) and ``tails[i]`` whether piece i is the hold after a ramp."""

    def __init__(self, initial: float, period_s: float):
        self.period_s = period_s
        self.starts: list[int] = [0]
        self.pieces: list[tuple] = [("const", float(initial))]
        self.owners: list = [None]
        self.tails: list[bool] = [False]

    def add(self, period: int, piece: tuple, owner, tail: bool = False):
        """Start ``piece`` at ``period`` (>= the last start). Returns the owner of a piece it
        displaces at the same period, if that was another event's own piece (a conflict)."""
        if period < self.starts[-1]:
            raise ValueError("pieces must be added in time order")
        if period == self.starts[-1]:
            clash = None if (self.owners[-1] is None or self.tails[-1]) else self.owners[-1]
            if clash is not None:
                return clash
            self.pieces[-1], self.owners[-1], self.tails[-1] = piece, owner, tail
            return None
        self.starts.append(period)
        self.pieces.append(piece)
        self.owners.append(owner)
        self.tails.append(tail)
        return None

    def index(self, period: int) -> int:
        return bisect_right(self.starts, period) - 1

    def at(self, period: int) -> float:
        piece = self.pieces[self.index(period)]
        if piece[0] == "const":
            return piece[1]
        t_mid = (period + 0.5) * self.period_s
        if piece[0] == "ramp":
            _, v0, v1, t0, over = piece
            return v0 + (v1 - v0) * ((t_mid - t0) / over)
        _, v0, rate, t0 = piece
        return v0 + rate * (t_mid - t0)

    def exact_at_time(self, time_s: float) -> float:
        """The continuous value at a period boundary ``time_s`` (not the midpoint read):
        where a new piece of a drilled length starts."""
        piece = self.pieces[self.index(int(round(time_s / self.period_s)))]
        if piece[0] == "line":
            return piece[1] + piece[2] * (time_s - piece[3])
        if piece[0] == "ramp":
            return piece[1] + (piece[2] - piece[1]) * ((time_s - piece[3]) / piece[4])
        return piece[1]

    def series(self, periods) -> np.ndarray:
        """:meth:`at` for an integer array of periods."""
        k = np.asarray(periods, dtype=np.int64)
        out = np.empty(k.shape)
        which = np.searchsorted(np.array(self.starts), k, side="right") - 1
        t_mid = (k + 0.5) * self.period_s
        for i, piece in enumerate(self.pieces):
            sel = which == i
            if not sel.any():
                continue
            if piece[0] == "const":
                out[sel] = piece[1]
            elif piece[0] == "ramp":
                _, v0, v1, t0, over = piece
                out[sel] = v0 + (v1 - v0) * ((t_mid[sel] - t0) / over)
            else:
                _, v0, rate, t0 = piece
                out[sel] = v0 + rate * (t_mid[sel] - t0)
        return out

    def varying(self) -> list[tuple[int, int | None]]:
        """Periods where the value may change from the period before: ``(start, end)``
        ranges (end exclusive, ``None`` = to the next piece or the end)."""
        out = []
        for i, (start, piece) in enumerate(zip(self.starts, self.pieces)):
            if self.owners[i] is None:
                continue                   # the initial value: nothing to apply
            end = self.starts[i + 1] if i + 1 < len(self.starts) else None
            moving = piece[0] == "ramp" or (piece[0] == "line" and piece[2] != 0.0)
            out.append((start, end if moving else start + 1))
        return out


def ramp_end_period(start: int, t0: float, over_s: float, period_s: float) -> int:
    """First period (>= start) whose midpoint is at or after ``t0 + over_s``."""
    end_s = t0 + over_s
    k = max(start, math.ceil(end_s / period_s - 0.5) - 1)
    while (k + 0.5) * period_s < end_s:
        k += 1
    return k


def period_at(time_s: float, period_s: float) -> int:
    """The first control period starting at or after ``time_s`` (a time within 1e-9 of a
    boundary counts as that boundary)."""
    k = round(time_s / period_s)
    if abs(k * period_s - time_s) <= 1e-9 * max(abs(time_s), period_s):
        return int(k)
    return int(math.ceil(time_s / period_s))
