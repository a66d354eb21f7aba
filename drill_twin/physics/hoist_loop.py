"""``simulate(autodriller=...)``: the offline loop with the hoist's own loop, period by period.

Each control period the autodriller (:class:`~drill_twin.control.Autodriller`) reads the
plant's state at the period's start, the hook load and the weight on bit, as the torque law
does, and its block speed is held over the period (the plant's hoist input ``u[1]``); the
period itself is one call of the compiled loop (:meth:`~drill_twin.physics.loop.OutputBuffer.
run`), with the torque law inside it as in every closed-loop run. A scenario with an
autodriller runs the same way (:mod:`drill_twin.scenario.offline`).
"""

from __future__ import annotations

import numpy as np

from drill_twin.physics.loop import CHUNK_STEPS, torque_samples
from drill_twin.physics.result import SimResult


def run_with_autodriller(plant, buf, autodriller, n_steps: int, every: int, torque_nm,
                         law: tuple, progress=None, controller=None) -> SimResult:
    """Run ``plant`` for ``n_steps`` into ``buf``; ``law``: the torque law's (kind, state,
    gains, set-point) (kind < 0: ``torque_nm``, a number or a function of time, open loop)."""
    plant.require_axial("an autodriller")
    kind, cstate, gains, setpoint = law
    dt = plant.dt_s
    period_s = every * dt
    n_periods = -(-n_steps // every)
    commands = np.zeros(n_periods + 1)       # [0]: the case's; [j + 1]: period j's
    commands[0] = plant.hoist_speed_m_s
    report = max(1, CHUNK_STEPS // every)
    for j in range(n_periods):
        k0 = j * every
        n = min(every, n_steps - k0)
        v = autodriller.update(plant.hook_load_n, plant.weight_on_bit_n, period_s)
        commands[j + 1] = v
        torque = np.zeros(1) if kind >= 0 else \
            torque_samples(torque_nm, (k0 + np.arange(n) + 0.5) * dt)
        buf.run(plant, k0, n, torque, kind, cstate, gains, setpoint, every, np.array([v]))
        if progress is not None and ((j + 1) % report == 0 or j + 1 == n_periods):
            progress((k0 + n) / n_steps)
    last_u = buf.held[0] if kind >= 0 else float(
        torque_samples(torque_nm, np.array([(n_steps + 0.5) * dt]))[-1])
    rows = buf.finish(plant, last_u)
    steps = np.rint(rows[:, 0] / dt).astype(np.int64)
    extras = buf.extras()
    # the block speed in force at each row (as /drill/axial_states gives it): the one held
    # over the period that ends there
    extras["hoist_speed_m_s"] = commands[np.minimum(-(-steps // every), n_periods)]
    return SimResult.from_rows(rows, case=plant.case, model=plant.model, dt_s=dt,
                               controller=controller, extras=extras,
                               meta={"autodriller": autodriller.describe()})
