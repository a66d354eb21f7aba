"""Surface data of a run (a RUN): the table speed and surface torque on a uniform time grid.

A RUN is a CSV with the columns ``time_s,table_speed_rad_s,surface_torque_nm`` (others are
kept as extras, e.g. ``table_torque_nm`` or a simulation's ``bit_speed_rad_s``), or an MCAP
recording with a ``sensor_msgs/msg/JointState`` topic whose table joint carries the table
speed (velocity) and the surface pipe torque (effort), as ``/drill/joint_states`` does.

Everything the observer, ``identify`` and the speed-driven replay assume is checked here, and
a violation is a :class:`RunError` whose one-line message names the problem and where it is:
missing columns, an empty file, a value that is not a finite number, times that go backwards
or repeat, a gap, irregular sampling. Times within 10 % of a period of the uniform grid are
put on it (times rounded in a text file, a clock's jitter).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drill_twin.observer.inversion import TIME_TOLERANCE

REQUIRED = ("time_s", "table_speed_rad_s", "surface_torque_nm")
JOINT_STATE = "sensor_msgs/msg/JointState"


class RunError(ValueError):
    """The RUN cannot be used; the message names the problem on one line."""


@dataclass(frozen=True)
class SurfaceRun:
    """Uniformly sampled surface channels (SI), where they came from, and any extra columns."""

    time_s: np.ndarray
    table_speed_rad_s: np.ndarray
    surface_torque_nm: np.ndarray
    sample_period_s: float
    source: str
    extras: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.time_s.size)

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])


def load_surface_run(path, topic: str = "/drill/joint_states",
                     table_joint: str = "rotary_table", progress=None) -> SurfaceRun:
    """Read and check a RUN (CSV, or MCAP by its ``.mcap`` suffix); raises :class:`RunError`."""
    p = Path(path)
    if not p.is_file():
        raise RunError(f"RUN file {p} not found")
    if p.suffix.lower() == ".mcap":
        cols, where = _read_mcap(p, topic, table_joint, progress), f"{p.name} {topic}"
    else:
        cols, where = _read_csv(p), p.name
    return _checked(cols, where)


# --- CSV ---

def _read_csv(path: Path) -> dict:
    try:
        with open(path, encoding="utf-8") as f:
            header = f.readline()
    except (OSError, UnicodeDecodeError) as exc:
        raise RunError(f"cannot read RUN {path}: {exc}") from None
    if not header.strip():
        raise RunError(f"{path.name} is empty: expected a header line "
                       f"{','.join(REQUIRED)} and data rows")
    names = [n.strip() for n in header.strip().split(",")]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise RunError(f"{path.name}: column {', '.join(dup)} appears more than once")
    missing = [c for c in REQUIRED if c not in names]
    if missing:
        raise RunError(f"{path.name}: missing column(s) {', '.join(missing)} (the header has "
                       f"{', '.join(names)}); a RUN needs {','.join(REQUIRED)}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)      # "input contained no data"
            data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, dtype=float)
    except ValueError:
        _raise_bad_line(path, names)
        raise RunError(f"{path.name}: cannot parse the data rows") from None
    if data.size == 0:
        raise RunError(f"{path.name} has a header but no data rows")
    if data.shape[1] != len(names):
        raise RunError(f"{path.name}: rows have {data.shape[1]} values, the header names "
                       f"{len(names)} columns")
    return {"names": names, "data": data, "first_line": 2, "what": "line"}


def _raise_bad_line(path: Path, names) -> None:
    """Find the first data line that does not parse and say what is wrong with it."""
    with open(path, encoding="utf-8") as f:
        f.readline()
        for number, line in enumerate(f, start=2):
            if not line.strip():
                continue
            values = line.rstrip("\n").split(",")
            if len(values) != len(names):
                raise RunError(f"{path.name} line {number}: {len(values)} values, the header "
                               f"names {len(names)} columns")
            for name, text in zip(names, values):
                try:
                    float(text)
                except ValueError:
                    raise RunError(f"{path.name} line {number}: {name} is {text.strip()!r}, "
                                   f"not a number") from None


# --- MCAP ---

def _read_mcap(path: Path, topic: str, joint: str, progress) -> dict:
    from drill_twin.recording.reader import McapReadError, Recording

    try:
        recording = Recording(path)
        info = recording.describe()
    except (McapReadError, OSError) as exc:
        raise RunError(f"cannot read {path.name}: {exc}") from None
    if info.cut_before_first_chunk:
        raise RunError(f"{path.name} is {info.state()}: it holds no samples")
    js = sorted(t for t, i in info.topics.items() if i.type_name == JOINT_STATE)
    if topic not in info.topics:
        raise RunError(f"{path.name} has no topic {topic} (JointState topics: "
                       f"{', '.join(js) or 'none'})")
    if info.topics[topic].type_name != JOINT_STATE:
        raise RunError(f"{path.name}: {topic} is {info.topics[topic].type_name}, not "
                       f"{JOINT_STATE}")
    first = recording.first_joint_state(topic)
    if first is None:
        damage = f" ({recording.damage.text()})" if recording.damage else ""
        raise RunError(f"{path.name}: {topic} has no usable messages{damage}")
    if joint not in first.name:
        raise RunError(f"{path.name}: joint {joint!r} not in {topic} (its joints: "
                       f"{', '.join(first.name) or 'none'}); choose it with --table-joint")
    stamps, speed, torque = [], [], []
    for b in recording.joint_state_batches(topic, [joint], progress):
        stamps.append(b.stamp_ns)
        speed.append(b.velocity[:, 0])
        torque.append(b.effort[:, 0])
    ns = np.concatenate(stamps)
    data = np.column_stack([(ns - ns[0]) * 1e-9 + ns[0] * 1e-9, np.concatenate(speed),
                            np.concatenate(torque)])
    damage = recording.damage.text() if recording.damage else ""
    return {"names": list(REQUIRED), "data": data, "first_line": 1, "what": "message",
            "damage": damage}


# --- checks shared by both ---

def _checked(cols: dict, where: str) -> SurfaceRun:
    try:
        return _check(cols, where)
    except RunError as exc:
        if cols.get("damage"):           # the likely cause of a gap: say what was skipped
            raise RunError(f"{exc} ({cols['damage']})") from None
        raise


def _check(cols: dict, where: str) -> SurfaceRun:
    names, data, what = cols["names"], cols["data"], cols["what"]

    def at(i):      # row i as a line (CSV) or message number (MCAP)
        return f"{what} {i + cols['first_line']}"

    bad = ~np.isfinite(data)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise RunError(f"{where} {at(row)}: {names[col]} is {data[row, col]} (not a finite "
                       f"number); {int(bad.any(axis=1).sum())} row(s) have such values")
    t = data[:, names.index("time_s")]
    if t.size < 2:
        raise RunError(f"{where} has {t.size} sample; a RUN needs a time series")
    step = np.diff(t)
    if (step <= 0).any():
        i = int(np.flatnonzero(step <= 0)[0])
        kind = "repeats" if step[i] == 0 else "goes backwards"
        raise RunError(f"{where} {at(i + 1)}: time {kind} ({t[i + 1]:.9g} s after "
                       f"{t[i]:.9g} s); times must increase")
    period = float(np.median(step))
    if (step > 1.5 * period).any():
        i = int(np.flatnonzero(step > 1.5 * period)[0])
        raise RunError(f"{where} {at(i + 1)}: gap of {step[i]:.6g} s after t = {t[i]:.9g} s "
                       f"(the sample period is {period:.6g} s); the observer and the replay "
                       f"need an unbroken series: cut the run at the gap")
    period = (t[-1] - t[0]) / (t.size - 1)
    grid = t[0] + period * np.arange(t.size)
    off = np.abs(t - grid)
    uneven = np.abs(step - period) > 2 * TIME_TOLERANCE * period
    if off.max() > TIME_TOLERANCE * period or uneven.any():
        i = int(np.flatnonzero(uneven)[0] + 1) if uneven.any() else int(np.argmax(off))
        raise RunError(f"{where} {at(i)}: irregular sampling at t = {t[i]:.9g} s (more than "
                       f"{TIME_TOLERANCE:.0%} of the period {period:.6g} s off a uniform grid); "
                       f"resample the run to a constant rate")
    col = {n: data[:, i] for i, n in enumerate(names)}
    extras = {n: v for n, v in col.items() if n not in REQUIRED}
    return SurfaceRun(grid, col["table_speed_rad_s"], col["surface_torque_nm"],
                      float(period), where, extras)
