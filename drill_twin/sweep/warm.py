"""Importing this module loads (or compiles) the numba core once, in the importing process.

The local sweep pool's ``forkserver`` preloads it (through :mod:`drill_twin.sweep.worker_boot`),
so every worker forked from the server
inherits the compiled machine code instead of reading numba's on-disk cache itself (about
0.4 s per worker) or, after an edit of the physics, recompiling (several seconds per worker).
"""

from drill_twin.case import load_case
from drill_twin.physics import DEFAULT_DT_S, MODELS, simulate


def warm_up() -> None:
    """Run every model for a few steps: every compiled function of the open-loop and the
    closed-loop paths is in one compiled loop (``run_chunk``), so this loads all of them."""
    case = load_case("case1")
    for model in MODELS:
        simulate(case, model=model, table_torque_nm=1.0e4, duration_s=0.01, dt_s=DEFAULT_DT_S)


warm_up()
