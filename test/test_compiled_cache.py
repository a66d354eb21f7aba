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
CALLEE = "from drill_twin.compiled import njit\n\n@njit\ndef law(x):\n    return {} * x\n"
CALLER = """from drill_twin.compiled import njit
from drill_twin.callee import law

@njit
def loop(n):
    total = 0.0
    for i in range(n):
        total += law(float(i))
    return total
"""
PROBE = "from drill_twin.caller import loop; print(repr(loop(10)))"


def _package(root: Path) -> Path:
    """A copy of the package's JIT helper with a compiled caller in one file and the kernel
    it inlines in another: the shape of simulate.run_chunk and the physics kernels."""
    pkg = root / "drill_twin"
    pkg.mkdir()
    for name in ("__init__.py", "compiled.py"):
        shutil.copy(REPO / "drill_twin" / name, pkg / name)
    (pkg / "callee.py").write_text(CALLEE.format("2.0"))
    (pkg / "caller.py").write_text(CALLER)
    return pkg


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
    pkg = _package(tmp_path)
    assert _run(tmp_path) == 90.0
    assert any((pkg / "__pycache__").rglob("caller.loop-*.nbi")), "nothing was cached"
    assert _run(tmp_path) == 90.0                     # loaded from the cache
    (pkg / "callee.py").write_text(CALLEE.format("3.0"))
    assert _run(tmp_path) == 135.0, "loop ran the old law from its cache"
