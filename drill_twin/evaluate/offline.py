"""A built-in law's evaluation run through the offline core (plain numpy; no ROS).

The lockstep rig runs the offline closed loop bit for bit (``test/test_rig_scenarios.py``;
``test/test_evaluate.py`` compares the scorecards), so a built-in law needs no rig to be
scored: :func:`run_offline` runs ``simulate(scenario=...)`` with the law, gains, step and
control period the rig would use (its :class:`~drill_twin.rig.RigConfig`), sampled once per
control period as the rig publishes its states, and gives the same
:class:`~drill_twin.evaluate.outcome.RunOutcome` the rig run gives, without a recording.
The command counts are the simulator gate's for that run: one command per state, none
rejected (a built-in law sends finite commands), those beyond the motor's limit clamped.
"""

from __future__ import annotations

import time

import numpy as np

from drill_twin.evaluate.outcome import RunOutcome


def run_offline(job: dict) -> RunOutcome:
    """The outcome of one built-in law's job (the dict :func:`~drill_twin.evaluate.session.
    prepare` builds) through ``simulate()``; a failure of the core is a failed run."""
    from drill_twin.evaluate.plan import ControllerSpec
    from drill_twin.evaluate.plan import job_config
    from drill_twin.physics import simulate

    spec = ControllerSpec.from_dict(job["controller"])
    wall, cpu = time.monotonic(), time.process_time()
    try:
        cfg = job_config(job)
        case = cfg.check()
        res = simulate(scenario=cfg.scenario, controller=cfg.offline_controller(case),
                       dt_s=cfg.dt_s, output_dt_s=1.0 / cfg.publish_rate_hz)
    except Exception as exc:      # a bug of ours must not cost the other runs
        return RunOutcome.failed(spec.label, job["scenario_name"],
                                 f"the offline run raised {type(exc).__name__}: {exc}",
                                 path="offline")
    command = res.table_torque_nm / case.gear_ratio
    counts = {"received": len(res), "rejected": 0,
              "clamped": int(np.count_nonzero(np.abs(command[:-1]) > case.max_motor_torque_nm))}
    return RunOutcome.from_trajectory(res, spec.label, job["scenario_name"], counts=counts,
                                      wall_s=time.monotonic() - wall,
                                      cpu_s=time.process_time() - cpu, path="offline")
