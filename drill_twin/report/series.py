"""Accumulate a JointState stream for a report in bounded memory.

* :class:`Growing`: the full-resolution columns the stick-slip metrics need (time, table and
  bit speed): 24 bytes per sample, preallocated when the count is known;
* :class:`Thinned`: every k-th sample of the figure columns, k doubling whenever the
  ``capacity`` rows are full, so figures of any run length cost a fixed few MB.
"""

from __future__ import annotations

import numpy as np


class Growing:
    """Append-only (n, ncols) float64 table with amortised doubling."""

    def __init__(self, ncols: int, capacity: int = 0):
        self._data = np.empty((max(int(capacity), 1024), ncols))
        self.n = 0

    def add(self, rows: np.ndarray) -> None:
        need = self.n + len(rows)
        if need > len(self._data):
            grown = np.empty((max(need, 2 * len(self._data)), self._data.shape[1]))
            grown[:self.n] = self._data[:self.n]
            self._data = grown
        self._data[self.n:need] = rows
        self.n = need

    @property
    def data(self) -> np.ndarray:
        return self._data[:self.n]


class Thinned:
    """Keep samples whose running index is a multiple of ``step``; ``step`` doubles (and
    every other kept row goes) whenever ``capacity`` rows are held."""

    def __init__(self, ncols: int, capacity: int = 200_000):
        if capacity < 2:
            raise ValueError("capacity must be >= 2")
        self._data = np.empty((capacity, ncols))
        self.n = 0
        self.step = 1
        self.seen = 0

    def add(self, rows: np.ndarray) -> None:
        index = self.seen + np.arange(len(rows))
        self.seen += len(rows)
        sel = index % self.step == 0
        keep, index = rows[sel], index[sel]
        while self.n + len(keep) > len(self._data):
            half = (self.n + 1) // 2
            self._data[:half] = self._data[:self.n:2]
            self.n, self.step = half, 2 * self.step
            sel = index % self.step == 0
            keep, index = keep[sel], index[sel]
        self._data[self.n:self.n + len(keep)] = keep
        self.n += len(keep)

    @property
    def data(self) -> np.ndarray:
        return self._data[:self.n]
