"""Plots of simulation runs. matplotlib is imported here only, inside the functions."""

from __future__ import annotations

from drill_twin.units import RPM_PER_RAD_S


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_run(res, path=None):
    """Table and bit speed [rpm] and torque on bit [N m] against time; saved if ``path``.

    ``res``: any :class:`~drill_twin.trajectory.Trajectory` (a simulation or a rig run).
    """
    plt = _pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    t = res.time_s
    ax1.plot(t, res.table_speed_rad_s * RPM_PER_RAD_S, label="rotary table", lw=1.2)
    ax1.plot(t, res.bit_speed_rad_s * RPM_PER_RAD_S, label="bit", lw=1.0)
    ax1.set_ylabel("speed [rpm]")
    ax1.legend(loc="upper right")
    ax1.grid(alpha=0.3)
    ax2.plot(t, res.bit_torque_nm, color="tab:red", lw=1.0, label="torque on bit $T_{ab}$")
    ax2.plot(t, res.surface_torque_nm, color="tab:gray", lw=0.8, label="surface pipe torque")
    ax2.set_ylabel("torque [N m]")
    ax2.set_xlabel("time [s]")
    ax2.legend(loc="upper right")
    ax2.grid(alpha=0.3)
    fig.suptitle(res.title())
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
