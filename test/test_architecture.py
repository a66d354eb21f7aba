"""The numerical core imports no ROS: importing every module of the pure packages, in a fresh
interpreter, loads neither rclpy nor drill_twin.ros."""

import subprocess
import sys

PURE = ("case", "physics", "control", "metrics", "sweep", "recording", "report", "paper",
        "run")

PROBE = f"""
import importlib, pkgutil, sys
for name in {PURE!r}:
    pkg = importlib.import_module("drill_twin." + name)
    for mod in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
        importlib.import_module(mod.name)
ros = sorted(m for m in sys.modules if m.split(".")[0] in ("rclpy", "rosidl_runtime_py")
             or m.startswith("drill_twin.ros") or m.startswith("drill_twin.rig"))
print(len([m for m in sys.modules if m.startswith("drill_twin.")]))
print(" ".join(ros))
"""


def test_pure_packages_import_no_ros():
    proc = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    count, ros = (proc.stdout.splitlines() + [""])[:2]
    assert int(count) > 40                       # the probe really imported the core
    assert ros == "", f"the numerical core pulled in ROS modules: {ros}"


def test_the_simulators_plain_parts_import_no_rclpy():
    """Pacing and the command gate are plain classes, tested without DDS."""
    probe = ("import sys, drill_twin.ros.pacing, drill_twin.ros.command_gate; "
             "print(' '.join(m for m in sys.modules if m.split('.')[0] == 'rclpy'))")
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == ""
