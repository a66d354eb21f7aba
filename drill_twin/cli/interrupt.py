"""Ctrl-C from the first line of ``drill-twin``: exit 130 without a traceback at any moment.

:func:`install` is the first thing :func:`drill_twin.cli.main.main` does, before any heavy
import (numpy, numba, rclpy): the first SIGINT raises KeyboardInterrupt, as Python's own
handler does, so an import, a compilation or a wait stops at once and unwinds through every
``finally``; the entry point turns it into "interrupted" and 130. Every later SIGINT is
ignored until the process ends, so a second Ctrl-C cannot cut the clean-up short and raise
inside it (the stages that spin ROS install their own handlers, :class:`drill_twin.ros.spin.
StopSignals` and :func:`drill_twin.cli.common.interrupt_on_signals`, and give this one back).

When ``drill-twin`` owns the process (the console script), :func:`release` ignores SIGINT
from the moment the exit code is known, so a late Ctrl-C cannot turn it into a death by
signal while the interpreter shuts down; called from Python (``main([...])``) it restores the
caller's handler instead. Stdlib only: this module is imported before anything else.
"""

from __future__ import annotations

import signal

_state = {"fired": False}


def _on_sigint(_signum, _frame) -> None:
    if _state["fired"]:
        return                   # a second Ctrl-C while the first unwinds: ignored
    _state["fired"] = True
    raise KeyboardInterrupt("SIGINT")


def install():
    """Install the handler; returns the one it replaced (for :func:`release`). A process
    started with SIGINT ignored (a background job of a non-interactive shell, nohup) keeps
    it ignored, as Python itself does."""
    _state["fired"] = False
    previous = signal.getsignal(signal.SIGINT)
    if previous is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, _on_sigint)
    return previous


def interrupted() -> None:
    """Mark the run as interrupted (by this handler or another): later SIGINTs are ignored."""
    _state["fired"] = True


def release(previous, own_process: bool) -> None:
    """After the exit code is known: ignore SIGINT (``own_process``) or restore ``previous``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN if own_process else previous)
