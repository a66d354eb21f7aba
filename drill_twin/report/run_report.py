"""A run report from an MCAP recording: PNG figures and a Markdown summary.

Works on our recordings and on any rosbag2 MCAP with a ``sensor_msgs/msg/JointState`` topic:
the table and bit joints are picked by name, the torque on bit is the bit joint's effort,
the surface torque the table joint's, the twist is table position minus bit position.
Time is the header stamp (or the receive time when the stamps do not advance), counted from
the first sample. The metrics are :func:`drill_twin.metrics.summarize` over the full-rate
samples; the file is read chunk by chunk (:class:`drill_twin.recording.reader.Recording`).
A damaged chunk is skipped and counted: the report says so, and :class:`NothingUsable` is
raised when nothing of the topic remains (or the file was cut before its first chunk). A
recording with ``/drill/axial_states`` (axial dynamics) gets the axial section
(:mod:`drill_twin.report.axial`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drill_twin.files.atomic import write_text
from drill_twin.metrics import summarize
from drill_twin.report import figures
from drill_twin.report.axial import axial_section, read_axial_states
from drill_twin.report.markdown import render
from drill_twin.report.observer_overlay import observer_section
from drill_twin.recording.reader import Damage, McapReadError, Recording
from drill_twin.report.series import Growing, Thinned

JOINT_STATE = "sensor_msgs/msg/JointState"
FIGURE_ROWS = 200_000
REPORT_NAME = "report.md"


class ReportError(ValueError):
    """The recording cannot give this report (missing topic, joint, or samples)."""


class NothingUsable(ReportError):
    """The file is readable but holds nothing of the topic to report (cut off before its
    first chunk, or every sample in damaged chunks): the command exits 1, not 2."""


def _check_topic(recording, info, topic, joints):
    if info.cut_before_first_chunk:
        raise NothingUsable(f"{info.path.name} is {info.state()}")
    js = sorted(t for t, i in info.topics.items() if i.type_name == JOINT_STATE)
    if topic not in info.topics:
        raise ReportError(f"{info.path.name} has no topic {topic} (JointState topics: "
                          f"{', '.join(js) or 'none'})")
    if info.topics[topic].type_name != JOINT_STATE:
        raise ReportError(f"{topic} is {info.topics[topic].type_name}, not {JOINT_STATE}")
    first = recording.first_joint_state(topic)
    if first is None:
        damage = f" ({recording.damage.text()})" if recording.damage else ""
        raise NothingUsable(f"{topic} has no usable messages in {info.path.name}{damage}")
    missing = [j for j in joints if j not in first.name]
    if missing:
        raise ReportError(f"joint {', '.join(missing)} not in {topic} (its names: "
                          f"{', '.join(first.name) or 'none'}); choose with --table-joint/"
                          "--bit-joint")


def read_series(path, topic, joints, progress=None, capacity=0):
    """Full-rate (t, table speed, bit speed, torque on bit) and thinned figure rows
    (t, w_rt, w_b, surface torque, bit torque, twist), time base name, first time [ns].
    ``path``: a file or an open :class:`~drill_twin.recording.reader.Recording`."""
    recording = path if isinstance(path, Recording) else Recording(path)
    full, thin = Growing(4, capacity), Thinned(6, FIGURE_ROWS)
    base = t0 = None
    for b in recording.joint_state_batches(topic, joints, progress):
        if base is None:
            moving = len(b) < 2 or np.ptp(b.stamp_ns) > 0
            base = "header stamps" if moving else "receive times (stamps do not advance)"
            clock = b.stamp_ns if moving else b.log_ns
            t0 = int(clock[0])
        ns = b.stamp_ns if base == "header stamps" else b.log_ns
        t = (ns - t0) * 1e-9
        w = b.velocity
        full.add(np.column_stack([t, w[:, 0], w[:, 1], b.effort[:, 1]]))
        thin.add(np.column_stack([t, w[:, 0], w[:, 1], b.effort[:, 0], b.effort[:, 1],
                                  b.position[:, 0] - b.position[:, 1]]))
    return full.data, thin.data, base, t0


def _in_time_order(a: np.ndarray) -> np.ndarray:
    if len(a) > 1 and np.any(np.diff(a[:, 0]) < 0):
        return a[np.argsort(a[:, 0], kind="stable")]
    return a


def write_report(mcap_path, out_dir, topic: str = "/drill/joint_states", progress=None,
                 start_s: float | None = None, table_joint: str = "rotary_table",
                 bit_joint: str = "bit") -> Path:
    """Write the figures and ``report.md`` into ``out_dir``; returns the Markdown path.

    ``start_s``: the metrics window (and the torque-speed and phase figures) start this many
    seconds after the first sample (default: the second half). ``progress(fraction)`` is
    called while the file is read. Raises :class:`ReportError` on unusable input.
    """
    return build_report(mcap_path, out_dir, topic, progress, start_s, table_joint,
                        bit_joint).path


@dataclass
class Report:
    """What :func:`build_report` wrote: ``report.md``'s path and the damage skipped."""

    path: Path
    damage: Damage


def build_report(mcap_path, out_dir, topic: str = "/drill/joint_states", progress=None,
                 start_s: float | None = None, table_joint: str = "rotary_table",
                 bit_joint: str = "bit") -> Report:
    """:func:`write_report`, returning also what was skipped as damaged."""
    try:
        recording = Recording(mcap_path)
        info = recording.describe()
    except (McapReadError, OSError) as exc:
        raise ReportError(f"cannot read {mcap_path}: {exc}") from None
    joints = (table_joint, bit_joint)
    _check_topic(recording, info, topic, joints)
    full, thin, base, t0 = read_series(recording, topic, joints, progress,
                                       info.topics[topic].count)
    if not len(full):
        raise NothingUsable(f"{topic} has no usable messages in {info.path.name} "
                            f"({recording.damage.text()})")
    full, thin = _in_time_order(full), _in_time_order(thin)
    if not np.isfinite(full[:, 1:3]).all():
        raise ReportError(f"{topic}: the joints {table_joint}/{bit_joint} have no velocity")
    try:
        s = summarize(full[:, 0], full[:, 1], full[:, 2], start_s=start_s)
    except ValueError as exc:
        raise ReportError(str(exc)) from None
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names, notes = _figures(out, thin, (s.window_start_s, s.window_end_s), info.path.name)
    if not np.isfinite(thin[:, 4]).any():
        notes.append(f"`{bit_joint}` has no effort: no torque figures.")
    sections = observer_section(recording, info, out, full, t0, base, info.path.name,
                                names, notes)
    sections = list(sections) + axial_section(read_axial_states(recording, info, t0, base),
                                              out, (s.window_start_s, s.window_end_s),
                                              info.path.name, names)
    if recording.damage:
        notes.append(f"{recording.damage.text()}: the report is computed without them.")
    text = render(info=info, topic=topic, joints=joints, samples=len(full), time_base=base,
                  t_span=(float(full[0, 0]), float(full[-1, 0])), summary=s, figures=names,
                  notes=notes, sections=sections)
    path = out / REPORT_NAME
    write_text(path, text)
    return Report(path, recording.damage)


def _figures(out: Path, thin: np.ndarray, window, name: str):
    t, w_rt, w_b, t_s, t_b, twist = thin.T
    win = thin[(t >= window[0]) & (t <= window[1])]
    made, notes = [], []
    made.append(("Rotary-table and bit speed",
                 figures.speeds(out / "speeds.png", t, w_rt, w_b, window, name).name))
    if np.isfinite(t_b).any():
        made.append(("Torque on bit", figures.bit_torque(
            out / "bit_torque.png", t, t_b, t_s, window, name).name))
        made.append(("Torque on bit vs bit speed (metrics window, cf. the paper's Figs 12-13)",
                     figures.torque_vs_speed(out / "torque_vs_speed.png", win[:, 2], win[:, 4],
                                             name).name))
    if np.isfinite(win[:, 5]).all() and len(win):
        x, label = win[:, 5], "twist $\\theta_{rt} - \\theta_b$ [rad]"
    else:
        x, label = np.gradient(win[:, 2], win[:, 0]) if len(win) > 1 else win[:, 2] * 0, \
            "bit acceleration [rad/s$^2$]"
        notes.append("no joint positions: the phase portrait uses the bit acceleration.")
    made.append(("Phase portrait of the bit (metrics window)",
                 figures.phase_portrait(out / "phase.png", x, win[:, 2], label, name).name))
    return made, notes
