"""Numba JIT when available, plain Python otherwise (same code, same results, slower).

Shared by every compiled kernel (physics, control), so neither package imports the other
for it. Set ``DRILL_TWIN_NO_JIT=1`` to force the pure-Python path (debugging, coverage).
"""

import os

HAVE_NUMBA = False
if os.environ.get("DRILL_TWIN_NO_JIT", "") not in ("1", "true", "yes"):
    try:
        import numba as _numba

        HAVE_NUMBA = True
    except ImportError:  # pragma: no cover - numba is pinned in requirements.txt
        HAVE_NUMBA = False


def njit(fn):
    """Compile ``fn`` in nopython mode with on-disk caching; identity without numba.

    fastmath stays off so that a kernel called from Python and the same kernel inlined in a
    compiled loop give bit-identical results (lockstep vs offline agreement).
    """
    if HAVE_NUMBA:
        return _numba.njit(cache=True, fastmath=False)(fn)
    return fn
