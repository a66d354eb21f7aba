"""The report's figures (PNG). Inputs are SI arrays; rpm and kN m appear only on the axes.

* speeds vs time (rotary table and bit, rpm);
* torque on bit vs time (and the surface pipe torque when recorded);
* torque on bit vs bit speed over the metrics window, as the paper's Figs 12-13;
* a phase portrait of the bit: speed vs twist (table angle - bit angle), or vs its
  acceleration when the recording has no angles.
"""

from __future__ import annotations

import numpy as np

from drill_twin.metrics.stick_slip import RPM_PER_RAD_S
from drill_twin.report.plots import _pyplot

DPI = 110


def _save(fig, path):
    plt = _pyplot()
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _shade(ax, window):
    if window is not None:
        ax.axvspan(window[0], window[1], color="tab:green", alpha=0.07, lw=0,
                   label="metrics window")


def speeds(path, t_s, table_rad_s, bit_rad_s, window=None, title=""):
    """Table and bit speed [rpm] against time [s]."""
    fig, ax = _pyplot().subplots(figsize=(10, 4))
    ax.plot(t_s, table_rad_s * RPM_PER_RAD_S, lw=1.2, label="rotary table")
    ax.plot(t_s, bit_rad_s * RPM_PER_RAD_S, lw=0.9, label="bit")
    _shade(ax, window)
    ax.set(xlabel="time [s]", ylabel="speed [rpm]", title=title or "speeds")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")
    return _save(fig, path)


def bit_torque(path, t_s, bit_torque_nm, surface_torque_nm=None, window=None, title=""):
    """Torque on bit T_ab [kN m] (and the surface pipe torque) against time [s]."""
    fig, ax = _pyplot().subplots(figsize=(10, 4))
    if surface_torque_nm is not None and np.isfinite(surface_torque_nm).any():
        ax.plot(t_s, surface_torque_nm / 1e3, color="tab:gray", lw=0.8,
                label="surface pipe torque")
    ax.plot(t_s, bit_torque_nm / 1e3, color="tab:red", lw=0.9, label="torque on bit $T_{ab}$")
    _shade(ax, window)
    ax.set(xlabel="time [s]", ylabel="torque [kN m]", title=title or "torque on bit")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right")
    return _save(fig, path)


def torque_vs_speed(path, bit_rad_s, bit_torque_nm, title=""):
    """Torque on bit [kN m] against bit speed [rpm] (the paper's Figs 12-13)."""
    fig, ax = _pyplot().subplots(figsize=(6, 5))
    ax.plot(bit_rad_s * RPM_PER_RAD_S, bit_torque_nm / 1e3, color="tab:red", lw=0.6)
    ax.set(xlabel="bit speed [rpm]", ylabel="torque on bit $T_{ab}$ [kN m]",
           title=title or "torque on bit vs bit speed")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def phase_portrait(path, x, bit_rad_s, xlabel, title=""):
    """Bit speed [rpm] against ``x`` (twist [rad] or bit acceleration [rad/s^2])."""
    fig, ax = _pyplot().subplots(figsize=(6, 5))
    ax.plot(x, bit_rad_s * RPM_PER_RAD_S, color="tab:purple", lw=0.6)
    ax.set(xlabel=xlabel, ylabel="bit speed [rpm]", title=title or "phase portrait of the bit")
    ax.grid(alpha=0.3)
    return _save(fig, path)
