"""The on-disk kernel cache follows the source: after an edit of a kernel that a compiled
loop inlines from another file, the loop runs the new kernel (Numba alone keys a cache on
the function's own file, so ``simulate.run_chunk`` would keep the old friction law)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from drill_twin.compiled import HAVE_NUMBA, source_fingerprint

REPO = Path(__file__).resolve().parents[1]
PROBE = f"""
from drill_twin.case import load_case
from drill_twin.physics import simulate
case = load_case({str(REPO / 'config' / 'case2_2000m.yaml')!r}).with_changes(weight_on_bit_n=1000.0)
res = simulate(case, model="distributed", table_torque_nm=9250.0, duration_s=2.0)
print(repr(float(res.bit_speed_rad_s[-1])))
"""


def _run(root: Path, **env) -> float:
    proc = subprocess.run([sys.executable, "-c", PROBE], cwd=root, capture_output=True,
                          text=True, env={**os.environ, "PYTHONPATH": str(root), **env})
    assert proc.returncode == 0, proc.stderr
    return float(proc.stdout.strip())


def test_the_fingerprint_changes_with_any_source_file(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "a.py").write_text("x = 1\n")
    (pkg / "sub" / "b.py").write_text("y = 2\n")
    before = source_fingerprint(pkg)
    (pkg / "sub" / "b.py").write_text("y = 3\n")
    assert source_fingerprint(pkg) != before


@pytest.mark.skipif(not HAVE_NUMBA, reason="the cache only exists with numba")
def test_an_edited_callee_is_not_run_from_a_stale_cache(tmp_path):
    shutil.copytree(REPO / "drill_twin", tmp_path / "drill_twin",
                    ignore=shutil.ignore_patterns("__pycache__"))
    original = _run(tmp_path)
    assert _run(tmp_path) == original                 # cached, same numbers
    friction = tmp_path / "drill_twin" / "physics" / "friction.py"
    text = friction.read_text()
    edited = text.replace("return coulomb_nm + (static_nm - coulomb_nm)",
                          "return 2.0 * coulomb_nm + (static_nm - coulomb_nm)")
    assert edited != text, "the probe edit no longer applies to friction.py"
    friction.write_text(edited)
    after = _run(tmp_path)
    assert after != original, "run_chunk ran the old friction law from its cache"
    assert after == _run(tmp_path, DRILL_TWIN_NO_JIT="1")   # the edited law, compiled or not
