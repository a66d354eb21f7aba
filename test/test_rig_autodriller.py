"""The autodriller on the lockstep rig: the controller node runs the scenario's autodriller
beside its torque law (one /drill/hoist_speed_cmd per /drill/axial_states), the simulator
waits for both answers, and the run is ``simulate(scenario=...)`` bit for bit."""

import numpy as np
import pytest

from drill_twin.physics import simulate
from drill_twin.rig import RigConfig, run_rig

SCENARIO = """
name: adrig
case: case5_axial_torsional_2000m
model: lumped_axial
duration_s: 5.0
speed_setpoint_rpm: 60.0
controller: {{law: soft_torque, control_period_s: 0.01}}
{autodriller}
"""


def _file(tmp_path, autodriller):
    path = tmp_path / "adrig.yaml"
    path.write_text(SCENARIO.format(autodriller=autodriller))
    return path


@pytest.mark.parametrize("processes", [False, True], ids=["one_process", "processes"])
def test_the_lockstep_rig_runs_the_autodriller_as_the_offline_core(tmp_path, processes):
    path = _file(tmp_path, "autodriller: {weight_on_bit_n: 100000.0, "
                           "gains: {max_block_acceleration_m_s2: 0.01}}")
    rig = run_rig(RigConfig.from_scenario(path, processes=processes))
    assert rig.success, rig.message
    off = simulate(scenario=path, output_dt_s=0.01)
    assert len(rig) == len(off) == 501
    assert np.array_equal(rig.bit_speed_rad_s, off.bit_speed_rad_s)
    assert np.array_equal(rig.bit_torque_nm, off.bit_torque_nm)
    if not processes:       # (a processes rig's counts are its last /diagnostics)
        assert rig.counts["hoist_received"] == 501 and rig.counts["hoist_extra"] == 0
    for name in ("weight_on_bit_n", "hook_load_n", "bit_axial_velocity_m_s", "hoist_speed_m_s"):
        assert np.array_equal(rig.extras[name], off.extras[name]), name
    # the hoist did move the string: without the autodriller the torque on bit differs
    assert off.extras["hoist_speed_m_s"][-1] > 0.0
    held = simulate(scenario=_file(tmp_path, ""), output_dt_s=0.01)
    assert not np.array_equal(held.bit_torque_nm, off.bit_torque_nm)
