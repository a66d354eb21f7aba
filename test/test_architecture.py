"""The numerical core imports no ROS: importing every module of the pure packages, in a fresh
interpreter, loads neither rclpy nor drill_twin.ros. The control kernel stands on its own:
it needs the shared JIT helper, not the physics package."""

import subprocess
import sys

PURE = ("case", "physics", "control", "metrics", "sweep", "recording", "report", "paper")
PURE_MODULES = ("compiled", "trajectory")

PROBE = f"""
import importlib, pkgutil, sys
for name in {PURE!r}:
    pkg = importlib.import_module("drill_twin." + name)
    for mod in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
        importlib.import_module(mod.name)
for name in {PURE_MODULES!r}:
    importlib.import_module("drill_twin." + name)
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


def _fresh_import(module: str) -> list[str]:
    """drill_twin modules loaded by importing ``module`` alone in a fresh interpreter."""
    probe = (f"import sys, {module}\n"
             "print(' '.join(sorted(m for m in sys.modules if m.startswith('drill_twin.'))))")
    proc = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.split()


def test_control_kernel_does_not_import_the_physics_package():
    loaded = _fresh_import("drill_twin.control.kernel")
    assert "drill_twin.compiled" in loaded
    assert not [m for m in loaded if m.startswith("drill_twin.physics")], loaded


def test_control_imports_on_its_own_first():
    """No import-order dependence: ``drill_twin.control`` works as the first import."""
    loaded = _fresh_import("drill_twin.control")
    assert "drill_twin.control.laws" in loaded
