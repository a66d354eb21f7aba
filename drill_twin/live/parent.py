"""A node process started by the rig stops with it (Linux), even when the rig is SIGKILLed.

The rig sets ``DRILL_TWIN_PARENT_PID`` in each child's environment; the child's ``main()``
calls :func:`stop_with_parent` first thing. The kernel then sends SIGINT when the parent
dies (``PR_SET_PDEATHSIG``), which the node handles as Ctrl-C (the recorder finishes its
file). This runs in the child itself, not as a ``preexec_fn`` between fork and exec, which
is unsafe in the rig's multi-threaded (DDS) process.
"""

from __future__ import annotations

import os
import signal
import sys

PARENT_ENV = "DRILL_TWIN_PARENT_PID"
PR_SET_PDEATHSIG = 1


def child_environment(base: dict | None = None) -> dict:
    """The environment for a node process of this (rig) process: ``base`` (default
    ``os.environ``), the parent's pid and the rig's Fast DDS profile
    (:mod:`drill_twin.live.fastdds`, unless ``base`` names one)."""
    from drill_twin.live import fastdds

    env = os.environ if base is None else base
    return {**env, **fastdds.changes(env), PARENT_ENV: str(os.getpid())}


def stop_with_parent() -> None:
    """If started by a rig: SIGINT when it dies; exit now if it already has."""
    parent = os.environ.pop(PARENT_ENV, None)
    if parent is None or not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGINT))
    except (OSError, AttributeError):
        return
    if os.getppid() != int(parent):      # the rig died before prctl took effect
        sys.exit(130)
