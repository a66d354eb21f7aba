"""The observer on a live stream: what ``drill_observer`` does per message, without ROS.

:class:`LiveObserver` wraps :class:`~drill_twin.observer.BitObserver` for a stream of stamped
surface samples (integer nanoseconds, as ROS stamps are) that may go wrong at any time:

* the **sample period** is learned from the first two samples (the stream says its rate;
  a node does not have to be told it) and checked against the string
  (:meth:`StringLine.check_sample_period`);
* a **bad sample never stops it**: a non-finite value is dropped and the history reset; a
  gap, an irregular interval or a stamp that does not advance resets the history and the
  sample starts a new one (so a stream whose time jumps back, a replay looping, is followed);
  each is counted by kind (:attr:`counts`) and reported once through ``warn`` (the node
  throttles it);
* the **two channels may come apart**: a sensor message may carry only the speed or only
  the torque of a sample (``/drill/surface_measurements`` with latencies or rates that
  differ). :meth:`feed_fields` pairs them by stamp and feeds each sample once both are in;
  a sample missing one channel is dropped (counted ``unpaired``), and the next sample then
  shows a gap.

Estimates come out as ``(stamp_ns, bit_speed_rad_s, bit_torque_nm)`` with ``stamp_ns`` the
time the estimate refers to: the sample's stamp minus the travel time in whole nanoseconds.
The numbers are :class:`BitObserver`'s, so they equal :func:`estimate_bit` over the same
samples with the same period bit for bit.
"""

from __future__ import annotations

import math
from typing import Callable, NamedTuple

from drill_twin.observer.inversion import BitObserver, SampleError
from drill_twin.observer.line import StringLine

NS_PER_S = 1_000_000_000
MAX_PENDING = 1000          # half-paired samples held while the other channel is on its way
# history the observer may hold: two travel times of samples (16 MB); a stream whose first
# interval is absurdly short (stamps 1 ns apart) must not make it allocate gigabytes
MAX_HISTORY_SAMPLES = 2_000_000

#: what :attr:`LiveObserver.counts` counts
COUNTS = ("samples", "estimates", "resets", "non_finite", "gap", "irregular", "not_advancing",
          "rate_too_low", "rate_too_high", "unpaired", "bad_messages")


class LiveEstimate(NamedTuple):
    """The bit at ``stamp_ns`` (sample stamp minus the travel time)."""

    stamp_ns: int
    bit_speed_rad_s: float
    bit_torque_nm: float


def _kind(exc: SampleError) -> str:
    text = str(exc)
    if "non-finite" in text:
        return "non_finite"
    if "not after" in text:
        return "not_advancing"
    if text.startswith("gap"):
        return "gap"
    return "irregular"


class LiveObserver:
    """Stamped surface samples in, stamped bit estimates out; never raises on a sample.

    ``warn(kind, text)`` is called for every refused sample and reset (the caller throttles
    it); :attr:`counts` holds the totals, :attr:`observer` the current :class:`BitObserver`
    (None until two samples have shown the period).
    """

    def __init__(self, line: StringLine, warn: Callable[[str, str], None] | None = None):
        self.line = line
        self.delay_ns = round(line.travel_time_s * NS_PER_S)
        self.warn = warn or (lambda _kind, _text: None)
        self.counts = dict.fromkeys(COUNTS, 0)
        self.observer: BitObserver | None = None
        self._first: tuple | None = None     # the sample that waits for a second one
        self._pending: dict[int, list] = {}  # stamp -> [speed, torque] (None: not in yet)

    @property
    def sample_period_s(self) -> float | None:
        return None if self.observer is None else self.observer.sample_period_s

    def set_line(self, line: StringLine) -> None:
        """Observe another string (a live case change); the history starts afresh."""
        if line != self.line:
            self.line = line
            self.delay_ns = round(line.travel_time_s * NS_PER_S)
            self.reset("the string changed")

    def reset(self, why: str = "") -> None:
        """Forget the history and the period (the next two samples show it again)."""
        if self.observer is not None or self._first is not None:
            self.counts["resets"] += 1
        self.observer, self._first = None, None
        if why:
            self.warn("reset", f"{why}: {self._resumes()}")

    def _resumes(self) -> str:
        return (f"history reset, estimates resume after two travel times "
                f"({2 * self.line.travel_time_s:.3g} s) of samples")

    def _refuse(self, kind: str, text: str, reset: bool = False) -> None:
        """Count a refused sample and say why (and that the history starts afresh)."""
        self.counts[kind] += 1
        if reset:
            self.reset()
            text = f"{text}; {self._resumes()}"
        self.warn(kind, text)

    def bad_message(self, text: str) -> None:
        """A message that carries no usable sample (wrong names, lengths): counted, and
        the gap it leaves resets the history at the next sample."""
        self._refuse("bad_messages", text)

    # --- samples ---
    def feed(self, stamp_ns: int, table_speed_rad_s: float,
             surface_torque_nm: float) -> LiveEstimate | None:
        """One surface sample; the estimate it completes, or None."""
        self.counts["samples"] += 1
        w, torque = float(table_speed_rad_s), float(surface_torque_nm)
        if not (math.isfinite(w) and math.isfinite(torque)):
            self._refuse("non_finite", f"sample at {stamp_ns * 1e-9:.9g} s has a non-finite "
                                       f"value (table speed {w!r} rad/s, surface torque "
                                       f"{torque!r} N m); dropped", reset=True)
            return None
        t = stamp_ns / NS_PER_S
        if self.observer is None:
            return self._learn(stamp_ns, t, w, torque)
        try:
            est = self.observer.push(t, w, torque)
        except SampleError as exc:
            self._refuse(_kind(exc), str(exc), reset=True)
            return self._learn(stamp_ns, t, w, torque)
        return self._out(stamp_ns, est)

    def _learn(self, stamp_ns: int, t: float, w: float, torque: float):
        """The period from the first two samples, then the observer fed both."""
        if self._first is None or stamp_ns <= self._first[0]:
            self._first = (stamp_ns, t, w, torque)
            return None
        first, self._first = self._first, None
        period_s = (stamp_ns - first[0]) / NS_PER_S
        if 2.0 * self.line.travel_time_s / period_s > MAX_HISTORY_SAMPLES:
            self._refuse("rate_too_high", f"samples {period_s:.3g} s apart: two travel times "
                         f"of them would be over {MAX_HISTORY_SAMPLES} samples of history")
            self._first = (stamp_ns, t, w, torque)
            return None
        try:
            obs = BitObserver(self.line, period_s)
        except ValueError as exc:
            self._refuse("rate_too_low", str(exc))
            self._first = (stamp_ns, t, w, torque)       # try again from this sample
            return None
        self.observer = obs
        obs.push(first[1], first[2], first[3])
        return self._out(stamp_ns, obs.push(t, w, torque))

    def _out(self, stamp_ns: int, est) -> LiveEstimate | None:
        if est is None:
            return None
        self.counts["estimates"] += 1
        return LiveEstimate(stamp_ns - self.delay_ns, est.bit_speed_rad_s, est.bit_torque_nm)

    # --- channels that come apart ---
    def feed_fields(self, stamp_ns: int, table_speed_rad_s: float | None,
                    surface_torque_nm: float | None) -> list[LiveEstimate]:
        """A message with the speed, the torque, both or neither (None: not sampled) of the
        sample at ``stamp_ns``; the estimates of the samples it completes."""
        if table_speed_rad_s is None and surface_torque_nm is None:
            return []
        if table_speed_rad_s is not None and surface_torque_nm is not None \
                and stamp_ns not in self._pending:
            self._drop_unpaired_before(stamp_ns)
            est = self.feed(stamp_ns, table_speed_rad_s, surface_torque_nm)
            return [] if est is None else [est]
        entry = self._pending.setdefault(stamp_ns, [None, None])
        if table_speed_rad_s is not None:
            entry[0] = table_speed_rad_s
        if surface_torque_nm is not None:
            entry[1] = surface_torque_nm
        if entry[0] is None or entry[1] is None:
            if len(self._pending) > MAX_PENDING:
                self._drop(next(iter(self._pending)))
            return []
        self._drop_unpaired_before(stamp_ns)
        del self._pending[stamp_ns]
        est = self.feed(stamp_ns, entry[0], entry[1])
        return [] if est is None else [est]

    def _drop_unpaired_before(self, stamp_ns: int) -> None:
        """Samples older than a complete one will not be completed: their other channel did
        not sample (or was lost)."""
        for old in [s for s in self._pending if s < stamp_ns]:
            self._drop(old)

    def _drop(self, stamp_ns: int) -> None:
        speed, torque = self._pending.pop(stamp_ns)
        missing = "surface torque" if torque is None else "table speed"
        self._refuse("unpaired", f"sample at {stamp_ns * 1e-9:.9g} s has no {missing}; "
                                 "dropped")
