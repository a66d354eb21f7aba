"""The report's axial section: a run of the axial string (axial dynamics) gets a figure of
the bit's axial velocity, the weight on bit and (from an offline run's CSV) the depth of cut,
and their numbers over the metrics window; a run without them gets nothing.

Two sources, the same figure and rows:

* a recording with ``/drill/axial_states`` (the rig publishes it with axial dynamics:
  ``name = [hook, bit]``, velocity = [block speed, bit axial velocity] [m/s], effort = [hook
  load, weight on bit] [N]), on the time axis of the joint states (the same stamps);
* the CSV of ``drill-twin simulate --out`` (its last columns ``bit_axial_velocity_m_s,
  weight_on_bit_n, hook_load_n, depth_of_cut_m`` when the axial side is on), which alone has
  the depth of cut (no topic carries it).
"""

from __future__ import annotations

import numpy as np

from drill_twin.live import topics

AXIAL_TOPIC = topics.AXIAL_STATES
FIGURE = "axial.png"
JOINT_STATE = "sensor_msgs/msg/JointState"
M_H_PER_M_S = 3600.0


def read_axial_states(recording, info, t0_ns: int, time_base: str) -> dict | None:
    """The axial series of a recording (None without ``/drill/axial_states``), times from
    ``t0_ns`` on the joint states' time base."""
    topic = info.topics.get(AXIAL_TOPIC)
    if topic is None or topic.type_name != JOINT_STATE:
        return None
    parts = []
    for b in recording.joint_state_batches(AXIAL_TOPIC, topics.AXIAL_JOINTS):
        ns = b.stamp_ns if time_base == "header stamps" else b.log_ns
        parts.append(np.column_stack([(ns - t0_ns) * 1e-9, b.velocity[:, 0], b.velocity[:, 1],
                                      b.effort[:, 0], b.effort[:, 1]]))
    if not parts:
        return None
    rows = np.concatenate(parts)
    rows = rows[np.argsort(rows[:, 0], kind="stable")]
    names = ("time_s", "hoist_speed_m_s", "bit_axial_velocity_m_s", "hook_load_n",
             "weight_on_bit_n")
    return {n: rows[:, i] for i, n in enumerate(names)}


def axial_rows(series: dict, window) -> list[tuple[str, str]]:
    """(metric, value) rows over the metrics window: mean rate of penetration, weight on bit
    mean and range, hook load mean, depth of cut mean (when there)."""
    t = series["time_s"]
    sel = (t >= window[0]) & (t <= window[1])
    if not sel.any():
        return []
    v, w = series["bit_axial_velocity_m_s"][sel], series["weight_on_bit_n"][sel]
    rows = [("mean rate of penetration (bit axial velocity)", f"{v.mean() * M_H_PER_M_S:.2f} m/h"),
            ("bit axial velocity min / max", f"{v.min() * M_H_PER_M_S:.1f} / "
                                             f"{v.max() * M_H_PER_M_S:.1f} m/h"),
            ("weight on bit mean (min / max)", f"{w.mean() / 1e3:.2f} kN ({w.min() / 1e3:.2f} "
                                               f"/ {w.max() / 1e3:.2f} kN)"),
            ("weight on bit off the rock (W = 0)", f"{np.mean(w <= 0.0):.3f} of the time")]
    if "hook_load_n" in series:
        rows.append(("hook load mean", f"{series['hook_load_n'][sel].mean() / 1e3:.2f} kN"))
    if "depth_of_cut_m" in series:
        d = series["depth_of_cut_m"][sel]
        rows.append(("depth of cut per revolution mean (min / max)",
                     f"{d.mean() * 1e3:.3f} mm ({d.min() * 1e3:.3f} / {d.max() * 1e3:.3f} mm)"))
    return rows


def axial_figure(path, series: dict, window=None, title: str = ""):
    """Bit axial velocity (and the block speed) [m/h], weight on bit (and the hook load)
    [kN] and the depth of cut [mm/rev] when there, against time [s]."""
    from drill_twin.report.figures import _pyplot, _save, _shade

    t = series["time_s"]
    cut = "depth_of_cut_m" in series
    fig, axes = _pyplot().subplots(3 if cut else 2, 1, figsize=(10, 8 if cut else 6),
                                   sharex=True, squeeze=False)
    axes = list(axes[:, 0])
    axes[0].set_title(title or "axial motion")
    axes[0].plot(t, series["bit_axial_velocity_m_s"] * M_H_PER_M_S, lw=0.8,
                 color="tab:orange", label="bit axial velocity")
    if "hoist_speed_m_s" in series:
        axes[0].plot(t, series["hoist_speed_m_s"] * M_H_PER_M_S, lw=1.2, color="tab:blue",
                     label="block speed")
    axes[0].set_ylabel("down [m/h]")
    axes[1].plot(t, series["weight_on_bit_n"] / 1e3, lw=0.8, color="tab:red",
                 label="weight on bit")
    axes[1].set_ylabel("weight on bit [kN]")
    if "hook_load_n" in series:
        hook = axes[1].twinx()
        hook.plot(t, series["hook_load_n"] / 1e3, lw=0.8, color="tab:gray", label="hook load")
        hook.set_ylabel("hook load [kN]", color="tab:gray")
    if cut:
        axes[2].plot(t, series["depth_of_cut_m"] * 1e3, lw=0.8, color="tab:green")
        axes[2].axhline(0.0, color="k", lw=0.5)
        axes[2].set_ylabel("depth of cut [mm/rev]")
    for ax in axes:
        _shade(ax, window)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    return _save(fig, path)


def axial_section(series: dict | None, out, window, name: str, figures: list) -> list[str]:
    """The report's Markdown lines for the axial series (none without them); appends the
    figure to ``figures``."""
    if series is None or not len(series["time_s"]):
        return []
    made = axial_figure(out / FIGURE, series, window, f"axial motion: {name}")
    figures.append(("Bit axial velocity, weight on bit" + (", depth of cut" if
                    "depth_of_cut_m" in series else ""), made.name))
    return ["## Axial metrics", "", "| metric | value |", "|---|---|",
            *(f"| {k} | {v} |" for k, v in axial_rows(series, window)), ""]
