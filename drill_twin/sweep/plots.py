"""Pictures of sweeps and maps (matplotlib imported inside the functions, Agg backend)."""

from __future__ import annotations

import math

REGIME_COLORS = {"smooth": "tab:green", "stick_slip": "tab:red", "stopped": "tab:gray"}
MODEL_MARKERS = {"distributed": "o", "lumped": "s"}
MODEL_LABELS = {"distributed": "D-L", "lumped": "lumped"}
SSI_CAP = 3.0          # severities above this (and inf when the bit stands) plot at the cap
DPI = 100


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _capped(values, cap=SSI_CAP):
    return [min(v, cap) if math.isfinite(v) else cap for v in values]


def plot_sweep(result, path=None, title: str | None = None):
    """Mean table speed [rpm] and severity against table torque, regimes coloured; the
    critical and minimum levels of each model marked. Saved to ``path`` if given."""
    plt = pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for k, model in enumerate(result.models):
        rows = result.rows[model]
        torque = [r["table_torque_nm"] for r in rows]
        colors = [REGIME_COLORS[r["regime"]] for r in rows]
        mk, label = MODEL_MARKERS.get(model, "o"), MODEL_LABELS.get(model, model)
        ax1.plot(torque, [r["mean_table_speed_rpm"] for r in rows], color="0.6", lw=0.6)
        ax1.scatter(torque, [r["mean_table_speed_rpm"] for r in rows], c=colors, marker=mk,
                    s=14, edgecolors="none")
        ax1.scatter([], [], c="0.3", marker=mk, s=14, label=label)
        ax2.scatter(torque, _capped([r["ssi"] for r in rows]), c=colors, marker=mk, s=14,
                    edgecolors="none")
        for b, ls, what in ((result.critical(model), "--", "critical"),
                            (result.minimum(model), ":", "minimum")):
            if b.found:
                ax1.axvline(b.torque_nm, color="k", ls=ls, lw=0.8)
                ax1.annotate(f"{label} {what}\n{b.speed_rpm:.1f} rpm", (b.torque_nm, b.speed_rpm),
                             xytext=(4, 8 if k % 2 == 0 else -24), textcoords="offset points",
                             fontsize=7)
    for regime, color in REGIME_COLORS.items():
        ax2.scatter([], [], c=color, s=14, label=regime.replace("_", "-"))
    ax1.set_ylabel("mean table speed [rpm]")
    ax1.legend(loc="upper left", fontsize=8, title="marker: model", title_fontsize=8)
    ax1.grid(alpha=0.3)
    ax2.set_ylabel(f"stick-slip severity (capped at {SSI_CAP:g})")
    ax2.set_xlabel("rotary-table torque [N m]")
    ax2.legend(loc="upper right", fontsize=8)
    ax2.grid(alpha=0.3)
    s = result.settings
    fig.suptitle(title or f"{result.case.case_name}: constant-torque sweep from rest, "
                 f"{s.duration_s:g} s runs, steady state over t >= {s.window_start_s:g} s",
                 fontsize=10)
    fig.tight_layout()
    return _save(plt, fig, path)


def _save(plt, fig, path):
    from drill_twin.report.figures import save_figure

    if path is not None:
        save_figure(fig, path, dpi=DPI)
        plt.close(fig)
    return fig


def plot_map(result, path=None):
    """Heat map of severity over (set-point rpm, the first axis: WOB or block speed), the
    smooth/stick-slip boundary contoured and stopped cells grey: the safe operating window
    at a glance."""
    import numpy as np

    plt = pyplot()
    axis = result.axis
    rpm = np.array(result.setpoints_rpm)
    level = np.array(result.levels) * axis.plot_scale         # in the axis's plot unit
    ssi = np.full((level.size, rpm.size), np.nan)
    slip = np.zeros_like(ssi)
    stopped = np.zeros_like(ssi)
    for (i, j), r in result.grid().items():
        ssi[i, j] = _capped([r["ssi"]])[0]
        slip[i, j] = r["regime"] != "smooth"
        stopped[i, j] = r["regime"] == "stopped"
    fig, ax = plt.subplots(figsize=(8, 5.5))
    shown = np.where(stopped > 0, np.nan, ssi)
    mesh = ax.pcolormesh(rpm, level, shown, shading="nearest", cmap="magma_r",
                         vmin=0.0, vmax=SSI_CAP)
    fig.colorbar(mesh, ax=ax, label=f"stick-slip severity (capped at {SSI_CAP:g})")
    if stopped.any():
        ax.pcolormesh(rpm, level, np.where(stopped > 0, 1.0, np.nan), shading="nearest",
                      cmap="Greys", vmin=0, vmax=2)
    if rpm.size > 1 and level.size > 1 and 0 < slip.sum() < slip.size:
        ax.contour(rpm, level, slip, levels=[0.5], colors="tab:cyan", linewidths=1.5)
        ax.plot([], [], color="tab:cyan", label="smooth / stick-slip boundary")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel("surface speed set-point [rpm]")
    ax.set_ylabel(axis.label)
    s = result.settings
    ax.set_title(f"{result.case.case_name}, {result.model} model, {result.law} speed control:\n"
                 f"severity over t >= {s.window_start_s:g} s of {s.duration_s:g} s runs "
                 f"(grey: stopped)", fontsize=9)
    fig.tight_layout()
    return _save(plt, fig, path)
