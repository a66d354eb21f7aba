"""Test-session setup: an own ROS domain per session and localhost-only discovery.

This runs before any test imports rclpy, so every node spun in the suite lives in a DDS
domain no other session on the machine uses: the id is reserved machine-wide for the whole
session (:mod:`drill_twin.live.domains`), so concurrent sessions never share one. Under
pytest-xdist (``make test`` runs ``-n auto``) each worker is a session of its own: it
reserves its own id rather than the one it inherits from the controlling process, so tests
running side by side never see each other's nodes.
"""

import os
import signal

import pytest

from drill_twin.live.domains import reserve_domain_id

if "ROS_DOMAIN_ID" not in os.environ or os.environ.get("PYTEST_XDIST_WORKER"):
    _DOMAIN = reserve_domain_id(1, 101)      # held until the session's process exits
    os.environ["ROS_DOMAIN_ID"] = str(_DOMAIN.domain_id)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("MPLBACKEND", "Agg")

# The suite checks what Ctrl-C does to the commands it starts. A session started in the
# background of a non-interactive shell (`make test &`, nohup) inherits SIGINT ignored, and
# so would every child, which then never sees a Ctrl-C; give the children the default.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

# Property-based tests: the suite runs a fixed, derandomized set of examples (reliable, no
# example database); HYPOTHESIS_PROFILE=search explores far more, randomly, to find new
# counterexamples, which the tests then keep as @example.
from hypothesis import HealthCheck, settings  # noqa: E402

settings.register_profile("suite", max_examples=150, deadline=None, derandomize=True,
                          database=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("search", max_examples=5000, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "suite"))


@pytest.fixture
def ros():
    """(context, single-threaded executor, node list) of one test; the nodes listed are
    destroyed before the context shuts down."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    nodes = []
    yield ctx, ex, nodes
    for n in nodes:
        n.destroy_node()
    ex.shutdown()
    rclpy.shutdown(context=ctx)


@pytest.fixture
def env():
    """A :class:`rig_helpers.RosEnv` (own Context and rig executor) for one test."""
    from rig_helpers import RosEnv

    e = RosEnv()
    yield e
    e.close()


# Under pytest-xdist (`make test`: `-n auto --dist loadfile --no-loadscope-reorder`) each file
# runs on one worker, so a module-scoped fixture (a rig, an evaluate battery, a colcon build)
# starts once, not once per worker that drew one of its tests. Files are handed out in the
# order below: the longest first, so that none of them starts last on one worker while the
# other idles. The list only orders; a file missing from it runs in its usual place.
LONGEST_FIRST = (   # measured per file, 2026-12-24 (README, Tests)
    "test_case_properties.py", "test_evaluate.py", "test_rig_isolation.py",
    "test_node_params_file.py", "test_physics_multi_chain.py", "test_rig_signals.py",
    "test_recording_integrity.py", "test_cli_scenario.py", "test_cli_number_properties.py",
    "test_recipes.py", "test_evaluate_dask.py",
    "test_colcon.py", "test_rig_startup_signals.py", "test_cli_demo.py", "test_paper_report.py",
    "test_physics_convergence.py", "test_cli_interrupt.py", "test_architecture.py",
)


def pytest_collection_modifyitems(config, items):
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))   # stable: order kept


def pytest_sessionstart(session):
    """The controller of an xdist run loads (or, after an edit, compiles) the compiled core
    once before the workers start: otherwise each worker, and each command a test starts
    while the on-disk cache is still cold, compiles the same kernels (tens of seconds of
    CPU each)."""
    if getattr(session.config.option, "numprocesses", None) and \
            not os.environ.get("PYTEST_XDIST_WORKER"):
        try:
            import drill_twin.sweep.warm  # noqa: F401  (importing it runs every model briefly)
        except Exception:       # broken code: the tests themselves report it, one by one
            pass
