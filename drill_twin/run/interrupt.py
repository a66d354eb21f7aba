"""Ctrl-C from the first line of ``drill-twin``: exit 130 without a traceback at any moment.

:func:`install` is the first thing :func:`drill_twin.cli.main.main` does, before any heavy
import (numpy, numba, rclpy): the first SIGINT raises KeyboardInterrupt, as Python's own
handler does, so an import, a compilation or a wait stops at once and unwinds through every
``finally``; the entry point turns it into "interrupted" and 130. Every later SIGINT is
ignored until the process ends, so a second Ctrl-C cannot cut the clean-up short. SIGTERM
is handled the same way for the whole command (a stage that takes the signals over, such as
:func:`drill_twin.cli.common.interrupt_on_signals`, gives them back to this handler), so one
between two stages or while the last outputs are written also exits 130, never -15.

Python cannot raise everywhere: a KeyboardInterrupt raised inside a weakref callback, a
``__del__`` or a garbage-collector callback (importlib's module locks use one) is "ignored"
(printed with a traceback, then dropped), and library code may catch it. A C extension can
also print it: numpy's ``import_array()``, in the module init of every extension built on
numpy's C API (numba's ``_helperlib``, ``_dispatcher``, ``_nrt_python``, scipy's, h5py's),
calls ``PyErr_Print()`` when its import of numpy fails and then raises an ImportError of its
own, so a Ctrl-C that landed in that import printed a KeyboardInterrupt traceback before
"interrupted". ``PyErr_Print`` prints through ``sys.excepthook``: :func:`excepthook` keeps
our KeyboardInterrupt silent there once it fired, and hands anything else to the previous
hook. So the signal stays *pending* until the entry point has caught it:
:func:`unraisable` keeps a drop silent, and the stages honour a pending one where they start
(:func:`check` after the options are parsed, :class:`drill_twin.ros.spin.StopSignals` and
:func:`drill_twin.cli.common.interrupt_on_signals` when they take over the signals, the
entry point at the end).

When ``drill-twin`` owns the process (the console script), :func:`release` ignores SIGINT
from the moment the exit code is known, so a late Ctrl-C cannot turn it into a death by
signal while the interpreter shuts down; called from Python (``main([...])``) it restores the
caller's handler and hook instead. A process started with SIGINT ignored (a background job,
nohup) keeps it ignored, as Python itself does. Stdlib only: imported before anything else.
"""

from __future__ import annotations

import signal
import sys

_state = {"fired": False, "caught": False, "hook": None, "term": None, "excepthook": None}


def _on_sigint(signum, _frame) -> None:
    if _state["fired"]:
        return                   # a second Ctrl-C while the first unwinds: ignored
    _state["fired"] = True
    raise KeyboardInterrupt(signal.Signals(signum).name)


def unraisable(args) -> None:
    """``sys.unraisablehook`` while installed: our KeyboardInterrupt dropped where Python
    cannot raise stays pending, silently; so does, once it fired, an error in the
    ``__del__`` of an rclpy object (the interrupt can cut an rclpy constructor short, and
    the half-built object's ``__del__`` then fails: ``RcutilsLogger.__del__`` reads an
    attribute its ``__init__`` never set); anything else goes to the previous hook."""
    if _state["fired"] and (issubclass(args.exc_type, KeyboardInterrupt)
                            or _rclpy_finaliser(args.object)):
        return
    (_state["hook"] or sys.__unraisablehook__)(args)


def excepthook(exc_type, value, tb) -> None:
    """``sys.excepthook`` while installed: our KeyboardInterrupt, printed by a C extension
    that caught it (``PyErr_Print``), is silent once it fired; anything else goes to the
    previous hook."""
    if _state["fired"] and issubclass(exc_type, KeyboardInterrupt):
        return
    (_state["excepthook"] or sys.__excepthook__)(exc_type, value, tb)


def _rclpy_finaliser(obj) -> bool:
    """``obj`` (what an unraisable exception was raised in) is an rclpy ``__del__``."""
    return getattr(obj, "__name__", "") == "__del__" and \
        str(getattr(obj, "__module__", "") or "").startswith("rclpy.")


def install():
    """Install the handler (and the hook); returns what it replaced, for :func:`release`."""
    _state.update(fired=False, caught=False, hook=sys.unraisablehook,
                  excepthook=sys.excepthook)
    previous = signal.getsignal(signal.SIGINT)
    if previous is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, _on_sigint)
        sys.unraisablehook = unraisable
        sys.excepthook = excepthook
    # SIGTERM as Ctrl-C for the whole command, not only while a stage holds the signals
    # (interrupt_on_signals): one between two stages or at the end exits 130, not -15
    _state["term"] = signal.getsignal(signal.SIGTERM)
    if _state["term"] is not signal.SIG_IGN:
        signal.signal(signal.SIGTERM, _on_sigint)
    return previous


def pending() -> bool:
    """A SIGINT arrived and its KeyboardInterrupt has not reached the entry point."""
    return _state["fired"] and not _state["caught"]


def fired() -> bool:
    """A SIGINT (or SIGTERM) arrived since :func:`install`, caught or not."""
    return _state["fired"]


def check() -> None:
    """Raise KeyboardInterrupt if a SIGINT is pending (a stage starting honours it)."""
    if pending():
        raise KeyboardInterrupt("SIGINT")


def caught() -> None:
    """The entry point has the interrupt: later SIGINTs are ignored, nothing is pending."""
    _state.update(fired=True, caught=True)


def release(previous, own_process: bool) -> None:
    """After the exit code is known: ignore SIGINT (``own_process``) or restore ``previous``
    and the two hooks."""
    if own_process:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        return
    signal.signal(signal.SIGINT, previous)
    if _state["term"] is not None:
        signal.signal(signal.SIGTERM, _state["term"])
    if sys.unraisablehook is unraisable:
        sys.unraisablehook = _state["hook"] or sys.__unraisablehook__
    if sys.excepthook is excepthook:
        sys.excepthook = _state["excepthook"] or sys.__excepthook__
    _state.update(fired=False, caught=False)     # the caller's own handling from here on
