"""Checking a run loads no compiled code: ``drill-twin evaluate`` checks every run of its
battery in its own process before any run starts, and the first call of any compiled kernel
in a process costs about 0.9 s of CPU (numba's start-up), all before the first run. A check
that calls a kernel from Python (the step limit's ``psi`` did) would bring that back; and a
bit-rock law can still be registered after a check (registration is refused once a kernel
has run)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = """
import sys
from pathlib import Path
from drill_twin.compiled import HAVE_NUMBA, any_compiled
from drill_twin.rig import RigConfig

assert HAVE_NUMBA
files = sorted(Path(sys.argv[1]).glob("*.yaml"))
assert len(files) >= 8, files
for f in files:
    for law in ("pi", "soft_torque", "ztorque", "open_loop"):
        RigConfig.from_scenario(str(f), controller=law).check()
print("checked", len(files), "compiled", any_compiled())
"""


def test_checking_the_standard_battery_loads_no_compiled_kernel():
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(ROOT / "scenarios" / "standard")],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.split() == ["checked", "8", "compiled", "False"]
