"""``--help`` of the node console scripts lists every ROS parameter with its unit, read from
the node itself, and prints no log line."""

import subprocess
import sys

import pytest

from drill_twin.case import CASE_KEYS


@pytest.mark.parametrize("module, own", [
    ("drill_twin.ros.simulator_node", ("model = 'distributed'", "dt_s = 0.001",
                                       "publish_rate_hz = 100", "clock_mode = 'lockstep'",
                                       "command_timeout_s = 2", "command_timeout_policy")),
    ("drill_twin.ros.controller_node", ("controller = 'pi'", "speed_setpoint_rpm = 0",
                                        "kp_nm_s_rad = ", "ki_nm_rad = ")),
])
def test_node_help_lists_parameters_with_units(module, own):
    proc = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    text = proc.stdout
    assert "--ros-args --params-file" in text
    for needle in own:
        assert needle in text, needle
    lines = {line.split(" = ")[0].strip(): line for line in text.splitlines() if " = " in line}
    for key in CASE_KEYS:                        # every case key, with its unit where it has one
        assert key.name in lines, key.name
        if key.kind is not str:
            assert f"[{key.unit}]" in lines[key.name], lines[key.name]
