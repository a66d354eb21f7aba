"""The report's Markdown summary: what was read, the stick-slip metrics (rpm), the figures."""

from __future__ import annotations

import math

from drill_twin.units import RPM_PER_RAD_S


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return str(n)


def metric_rows(s) -> list[tuple[str, str]]:
    """(metric, value) rows of a :class:`~drill_twin.metrics.StickSlipSummary`, speeds in rpm."""
    r = RPM_PER_RAD_S
    period = f"{s.stick_period_s:.2f} s" if math.isfinite(s.stick_period_s) else "n/a"
    return [
        ("regime", s.regime),
        ("mean rotary-table speed", f"{s.mean_table_speed_rad_s * r:.2f} rpm"),
        ("mean bit speed", f"{s.mean_bit_speed_rad_s * r:.2f} rpm"),
        ("bit speed min / max", f"{s.bit_speed_min_rad_s * r:.2f} / "
                                f"{s.bit_speed_max_rad_s * r:.2f} rpm"),
        ("stick-slip severity (max - min) / (2 mean bit speed)", f"{s.severity:.3f}"),
        ("stick time fraction", f"{s.stick_fraction:.3f}"),
        ("stick-slip cycles (period)", f"{s.stick_cycles} ({period})"),
        ("peak bit speed / mean table speed", f"{s.peak_ratio:.2f}"),
    ]


def render(*, info, topic, joints, samples, time_base, t_span, summary, figures,
           notes=(), sections=()) -> str:
    """The whole ``report.md`` text. ``figures``: (caption, file name) pairs;
    ``sections``: more Markdown lines, after the metrics."""
    state = info.state()
    rate = (samples - 1) / (t_span[1] - t_span[0]) if samples > 1 and t_span[1] > t_span[0] \
        else float("nan")
    lines = [
        f"# Run report: {info.path.name}",
        "",
        "| | |",
        "|---|---|",
        f"| file | `{info.path.name}`, {_size(info.size)}, {state} |",
        f"| topic | `{topic}` (sensor_msgs/msg/JointState), {samples} samples, "
        f"{rate:.1f} Hz |",
        f"| joints | table `{joints[0]}`, bit `{joints[1]}`; torque on bit = effort of "
        f"`{joints[1]}` |",
        f"| time | {t_span[0]:.2f} s to {t_span[1]:.2f} s ({time_base}) |",
        f"| metrics window | {summary.window_start_s:.2f} s to {summary.window_end_s:.2f} s |",
        "",
        "## Stick-slip metrics",
        "",
        "| metric | value |",
        "|---|---|",
        *(f"| {k} | {v} |" for k, v in metric_rows(summary)),
        "",
        *sections,
        "## Figures",
        "",
    ]
    for caption, name in figures:
        lines += [f"**{caption}**", "", f"![{caption}]({name})", ""]
    if notes:
        lines += ["## Notes", "", *(f"- {n}" for n in notes), ""]
    lines += ["## Topics in the file", "", "| topic | type | messages |", "|---|---|---|"]
    lines += [f"| `{t.topic}` | {t.type_name} | {t.count} |"
              for t in sorted(info.topics.values(), key=lambda x: x.topic)]
    return "\n".join(lines) + "\n"
