"""A node and the CLI refuse the same bad run parameter with the same message.

Each bad value goes to RigConfig.check(), to ``drill-twin rig`` (one-line error, exit 2,
prefixed with the option when one row's rule failed), to the node at start
(``parameter_overrides``), and, for the parameters that may change live, to a running node's
``set_parameters``; the messages must be identical. One node script run in its own process
shows the same words on stderr with exit 2.
"""

import math
import subprocess
import sys

import pytest
from rclpy.parameter import Parameter

from drill_twin.cli.main import main
from drill_twin.rig import RigConfig
from drill_twin.ros.nodes.controller_node import ControllerNode
from drill_twin.ros.nodes.simulator_node import SimulatorNode
from drill_twin.run.schema import param
from rig_helpers import make_simulator, overrides, simulator_params

# (parameter, bad value, the message every reader must give)
SIMULATOR_CASES = [
    ("case", "case9", "unknown case 'case9'; shipped cases are: case1, "),
    ("model", "quantum",
     "model must be one of distributed, lumped, multi_section, lumped_axial, got 'quantum'"),
    ("dt_s", 1e-7, "dt_s must be >= 1e-06 s, got 1e-07"),
    ("dt_s", 3e-3, "1/publish_rate_hz = 0.01 s must be a whole number of dt_s = 0.003 s steps"),
    ("dt_s", 0.7, "dt_s=0.7 s is too large for case2_2000m with the distributed model"),
    ("publish_rate_hz", 0.0, "publish_rate_hz must be in [0.1, 10000] Hz, got 0.0"),
    ("publish_rate_hz", math.nan, "publish_rate_hz must be in [0.1, 10000] Hz, got nan"),
    ("publish_rate_hz", 300.0,
     "1/publish_rate_hz = 0.00333333 s must be a whole number of dt_s = 0.001 s steps"),
    ("clock_mode", "sometimes", "clock_mode must be one of lockstep, realtime, got 'sometimes'"),
    ("duration_s", 0.015, "duration_s = 0.015 s must be a whole number of control periods "
                          "(1/publish_rate_hz = 0.01 s)"),
    ("duration_s", 1e10, "duration_s must be in [0, 1e+09] s, got 10000000000.0"),
    ("command_timeout_s", 1e-9, "command_timeout_s must be in [0.001, 3600] s, got 1e-09"),
    ("command_timeout_s", math.inf, "command_timeout_s must be in [0.001, 3600] s, got inf"),
    ("command_timeout_policy", "explode",
     "command_timeout_policy must be one of hold, zero, got 'explode'"),
]
CONTROLLER_CASES = [
    ("controller", "bang_bang",
     "controller must be one of open_loop, pi, soft_torque, ztorque, got 'bang_bang'"),
    ("speed_setpoint_rpm", math.nan, "speed_setpoint_rpm must be in [-1000, 1000] rpm, got nan"),
    ("speed_setpoint_rpm", 2000.0,
     "speed_setpoint_rpm must be in [-1000, 1000] rpm, got 2000.0"),
]
CASES = SIMULATOR_CASES + CONTROLLER_CASES
# rules between rows and the case loader's errors: no option prefix
ROW_RULES = {"1/publish_rate_hz", "dt_s=", "duration_s = ", "unknown case"}


def _ids(cases):
    return [f"{name}={value}" for name, value, _ in cases]


def _cli_value(value) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def rig_config_message(name, value) -> str:
    with pytest.raises(ValueError) as info:
        RigConfig(**{param(name).attr: value}).check()
    return str(info.value)


def cli_message(name, value, capsys) -> str:
    assert main(["rig", param(name).flag, _cli_value(value), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err, err
    return err


def node_message(env, node_class, name, value) -> str:
    params = simulator_params(**{name: value}) if node_class is SimulatorNode else \
        {"case": "case2", name: value}
    with pytest.raises(ValueError) as info:
        node_class(context=env.context, parameter_overrides=overrides(params))
    return str(info.value)


@pytest.mark.parametrize("name, value, message", CASES, ids=_ids(CASES))
def test_rig_config_cli_and_node_give_the_same_message(env, capsys, name, value, message):
    node_class = SimulatorNode if (name, value, message) in SIMULATOR_CASES else ControllerNode
    from_config = rig_config_message(name, value)
    from_node = node_message(env, node_class, name, value)
    assert from_config.startswith(message), from_config
    assert from_node == from_config
    prefix = "" if any(message.startswith(r) for r in ROW_RULES) else f"{param(name).flag}: "
    assert cli_message(name, value, capsys) == f"drill-twin rig: error: {prefix}{from_config}"


LIVE = [c for c in CASES if param(c[0]).live]


@pytest.mark.parametrize("name, value, message", LIVE, ids=_ids(LIVE))
def test_a_live_change_is_refused_with_the_same_message(env, name, value, message):
    if name == "speed_setpoint_rpm":
        node = env.add(ControllerNode(context=env.context,
                                      parameter_overrides=overrides({"case": "case2"})))
    else:
        node = make_simulator(env)
    before = node.get_parameter(name).value
    (result,) = node.set_parameters([Parameter(name, value=value)])
    assert not result.successful
    assert result.reason == rig_config_message(name, value) == message
    assert node.get_parameter(name).value == before


def test_read_only_parameters_are_refused_live(env):
    sim = make_simulator(env)
    for name, value in (("publish_rate_hz", 10.0), ("dt_s", 5e-4), ("model", "lumped"),
                        ("duration_s", 1.0), ("autostart", True)):
        (result,) = sim.set_parameters([Parameter(name, value=value)])
        assert not result.successful and f"read-only parameter: {name}" in result.reason


def test_the_node_script_refuses_with_the_same_words_and_exit_2():
    proc = subprocess.run([sys.executable, "-m", "drill_twin.ros.nodes.simulator_node", "--ros-args",
                           "-p", "publish_rate_hz:=0.0"], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.strip().splitlines()[-1] == (
        "simulator_node: error: " + rig_config_message("publish_rate_hz", 0.0))


def test_a_wrong_ros_type_at_start_names_the_parameter(env):
    with pytest.raises(ValueError, match=r"parameter 'publish_rate_hz': .*INTEGER.*DOUBLE"):
        SimulatorNode(context=env.context,
                      parameter_overrides=overrides(simulator_params(publish_rate_hz=100)))
