"""One trajectory type for every run: a time axis and named, unit-carrying signals on it.

An offline simulation (:class:`~drill_twin.physics.SimResult`) and a rig run
(:class:`~drill_twin.rig.RigResult`) are both a :class:`Trajectory`: the same signal fields
(``res.time_s``, ``res.bit_speed_rad_s``, ...; one sample per row, SI), metadata, and the same
verbs (``summary()``, ``to_csv()``, ``plot()``), as python-control returns one
``TimeResponseData`` for every simulation.

Every signal is a dataclass field declared with :func:`signal_field`, which records its unit
and label; ``Trajectory.signal_specs()`` lists them. A new output (a sensed channel, an
estimate, a set-point) becomes one more *optional* signal field: it defaults to ``None``
(absent), every field is keyword-only, so no existing caller changes; attach it to a result
with ``res.with_signals(name=array)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from functools import cache
from pathlib import Path

import numpy as np

CSV_COLUMNS = ("time_s", "table_speed_rad_s", "bit_speed_rad_s", "bit_torque_nm",
               "surface_torque_nm")     # ends with the surface torque: a valid RUN


@dataclass(frozen=True)
class SignalSpec:
    """What a signal is: its unit, a label for plots and tables, and whether it may be absent."""

    unit: str
    label: str
    optional: bool = False


def signal_field(unit: str, label: str, optional: bool = False):
    """Declare a signal of a trajectory (a 1-D array on the time axis); optional ones
    default to ``None``, meaning absent."""
    meta = {"signal": SignalSpec(unit, label, optional)}
    return field(default=None, metadata=meta) if optional else field(metadata=meta)


@dataclass(frozen=True, kw_only=True, eq=False)
class Trajectory:
    """Sampled signals of one run (SI, one row per kept sample) and its metadata.

    ``bit_torque_nm`` is T_ab, the torque the string applies to the bit;
    ``surface_torque_nm`` the torque the pipe takes from the table; ``table_torque_nm`` the
    applied rotary-table torque T_rt (absent where the run did not see it, e.g. the rig).
    ``success`` False says the run did not finish as asked (a controller crashed, the rig
    failed, a watchdog fired) and ``message`` why; the signals then hold what it gave until
    it stopped (possibly nothing), as python-control's ``TimeResponseData`` carries
    ``success`` and ``message``. ``meta``: free-form extras (never signals).
    """

    time_s: np.ndarray = signal_field("s", "time")
    table_speed_rad_s: np.ndarray = signal_field("rad/s", "rotary-table speed")
    bit_speed_rad_s: np.ndarray = signal_field("rad/s", "bit speed")
    bit_torque_nm: np.ndarray = signal_field("N m", "torque on bit T_ab")
    surface_torque_nm: np.ndarray = signal_field("N m", "surface pipe torque")
    table_angle_rad: np.ndarray = signal_field("rad", "rotary-table angle")
    bit_angle_rad: np.ndarray = signal_field("rad", "bit angle")
    table_torque_nm: np.ndarray | None = signal_field("N m", "rotary-table torque T_rt",
                                                      optional=True)
    success: bool = True
    message: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        n = None
        for name, spec in _signal_specs(type(self)).items():
            value = getattr(self, name)
            if value is None:
                if not spec.optional:
                    raise ValueError(f"signal {name} is required")
                continue
            values = np.asarray(value, dtype=float)      # no copy for float arrays (views)
            if values.ndim != 1:
                raise ValueError(f"signal {name} must be 1-D, got shape {values.shape}")
            if n is None:
                n = values.size
            elif values.size != n:
                raise ValueError(f"signal {name} has {values.size} samples, time_s has {n}")
            if values is not value:
                object.__setattr__(self, name, values)

    # --- the signals ---
    @classmethod
    def signal_specs(cls) -> dict[str, SignalSpec]:
        """Every signal this type declares (present or not), in declaration order."""
        return dict(_signal_specs(cls))

    @property
    def signals(self) -> tuple[str, ...]:
        """Names of the signals this trajectory has (optional ones only when present)."""
        return tuple(n for n in _signal_specs(type(self)) if getattr(self, n) is not None)

    def signal(self, name: str) -> np.ndarray:
        """The signal called ``name``; ValueError naming the ones there are otherwise."""
        if name not in self.signals:
            raise ValueError(f"no signal {name!r} in this {type(self).__name__}; it has "
                             f"{', '.join(self.signals)}")
        return getattr(self, name)

    def with_signals(self, **signals) -> "Trajectory":
        """A copy with the named (declared) signals set, e.g. an estimate beside the states."""
        unknown = sorted(set(signals) - set(_signal_specs(type(self))))
        if unknown:
            raise ValueError(f"{type(self).__name__} declares no signal {', '.join(unknown)}")
        return replace(self, **signals)

    def table(self, names=None) -> np.ndarray:
        """The named signals (default: all present) as the columns of one 2-D array (a copy)."""
        names = self.signals if names is None else tuple(names)
        return np.column_stack([self.signal(n) for n in names])

    def __len__(self) -> int:
        return int(self.time_s.size)

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def nbytes(self) -> int:
        """Bytes the present signals hold."""
        return sum(self.signal(n).nbytes for n in self.signals)

    # --- what users do with a run ---
    def title(self) -> str:
        """One line saying what ran (plot titles)."""
        return type(self).__name__

    def summary(self, start_s: float | None = None):
        """Stick-slip metrics of the steady state (default: the second half of the run)."""
        from drill_twin.metrics import summarize

        return summarize(self.time_s, self.table_speed_rad_s, self.bit_speed_rad_s, start_s)

    def to_csv(self, path, columns=CSV_COLUMNS) -> Path:
        """Write the named signals, then a result's ``extras`` if it has any (a mapping of
        name to one value per row: the model's axial outputs offline, the axial states on
        the rig), with a header line, whole or not at all; returns the path."""
        from drill_twin.files.atomic import open_replacing

        path = Path(path)
        extras = getattr(self, "extras", None) or {}
        table = np.column_stack([self.table(columns), *extras.values()]) if extras \
            else self.table(columns)
        with open_replacing(path, "w", newline="") as f:
            np.savetxt(f, table, delimiter=",", header=",".join((*columns, *extras)),
                       comments="", fmt="%.9g")
        return path

    def plot(self, path=None):
        """Speed (rpm) and torque history; saved to ``path`` if given. Returns the figure."""
        from drill_twin.report.figures import plot_run

        return plot_run(self, path)


@cache
def _signal_specs(cls) -> dict[str, SignalSpec]:
    """Signal fields of a trajectory class, looked up once per class (do not mutate)."""
    return {f.name: f.metadata["signal"] for f in fields(cls) if "signal" in f.metadata}
