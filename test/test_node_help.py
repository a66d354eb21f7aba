"""``--help`` of the node console scripts lists every ROS parameter with its unit, read from
the node itself, and prints no log line."""

import subprocess
import sys

import pytest

from drill_twin.case import case_keys


@pytest.mark.parametrize("module, own", [
    ("drill_twin.ros.nodes.simulator_node", ("model = 'distributed'", "dt_s = 0.001",
                                       "publish_rate_hz = 100", "clock_mode = 'lockstep'",
                                       "command_timeout_s = 2", "command_timeout_policy")),
    ("drill_twin.ros.nodes.controller_node", ("controller = 'pi'", "speed_setpoint_rpm = 0",
                                        "kp_nm_s_rad = ", "ki_nm_rad = ")),
    ("drill_twin.ros.nodes.observer_node", ("model = 'distributed'",
                                      "surface_topic = '/drill/joint_states'",
                                      "min_estimate_subscribers = 1")),
])
def test_node_help_lists_parameters_with_units(module, own):
    proc = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    text = proc.stdout
    assert "--ros-args --params-file" in text
    assert "-r __ns:=/NS -r /clock:=/NS/clock" in " ".join(text.split())   # isolation
    for needle in own:
        assert needle in text, needle
    lines = {line.split(" = ")[0].strip(): line for line in text.splitlines() if " = " in line}
    for key in case_keys():                      # every case key, with its unit where it has one
        assert key.name in lines, key.name
        if key.kind is not str:
            assert f"[{key.unit}]" in lines[key.name], lines[key.name]


class PublicParameterApi:
    """A real node seen only through rclpy's public parameter API (no ``_parameters``)."""

    def __init__(self, context):
        from rcl_interfaces.msg import ParameterDescriptor
        from rclpy.node import Node

        self._node = Node("help_probe", context=context)
        self._node.declare_parameter("speed_rpm", 3.0, ParameterDescriptor(
            description="a speed [rpm]", additional_constraints="in [0, 10] rpm"))

    def list_parameters(self, prefixes, depth):
        return self._node.list_parameters(prefixes, depth)

    def describe_parameters(self, names):
        return self._node.describe_parameters(names)

    def get_parameter(self, name):
        return self._node.get_parameter(name)

    def destroy_node(self):
        self._node.destroy_node()


def test_parameter_help_needs_only_the_public_parameter_api():
    from drill_twin.ros.node_help import parameter_help

    text = parameter_help(PublicParameterApi)
    assert "  speed_rpm = 3: a speed [rpm] (in [0, 10] rpm)" in text.splitlines()
