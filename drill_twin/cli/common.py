"""Helpers every subcommand shares: bad-input errors, output paths, progress, rpm."""

from __future__ import annotations

import argparse
import os
import sys
import time
from contextlib import contextmanager
from pathlib import Path


class BadInput(Exception):
    """Bad options or input files: reported on one line, exit code 2."""


@contextmanager
def bad_input_from(*exc_types):
    """Turn the core's ValueError-style exceptions into :class:`BadInput`; a run parameter's
    error (:class:`~drill_twin.run.schema.ParamError`) is prefixed with its option."""
    try:
        yield
    except exc_types as exc:
        flag = getattr(exc, "flag", None)
        raise BadInput(f"{flag}: {exc}" if flag else str(exc)) from None


@contextmanager
def interrupt_on_signals():
    """SIGTERM stops a run as Ctrl-C does: a KeyboardInterrupt in the main thread, so the
    run's own cleanup (finished work flushed, workers stopped) runs and the command exits
    130. After the first SIGINT or SIGTERM both are ignored until the cleanup is over."""
    import signal
    import threading

    from drill_twin.run import interrupt

    interrupt.check()                    # a Ctrl-C the stage before could not raise
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    sigs = (signal.SIGINT, signal.SIGTERM)

    def interrupt(signum, _frame):
        for s in sigs:
            signal.signal(s, signal.SIG_IGN)
        raise KeyboardInterrupt(signal.Signals(signum).name)

    saved = {s: signal.signal(s, interrupt) for s in sigs}
    try:
        yield
    finally:
        for s, handler in saved.items():
            signal.signal(s, handler)


@contextmanager
def memory_advice(advice: str):
    """A run refused by the memory budget, reported with this command's options as advice."""
    from drill_twin.physics.budget import MemoryBudgetError

    try:
        yield
    except MemoryBudgetError as exc:
        raise BadInput(exc.text(advice)) from None


def output_path(path: str | os.PathLike | None, overwrite: bool = True) -> Path | None:
    """Check, before any work, that ``path`` can be written; create its folder."""
    if path is None:
        return None
    from drill_twin.recording.output import OutputPathError, check_output_path

    try:
        return check_output_path(path, overwrite)
    except OutputPathError as exc:
        raise BadInput(str(exc)) from None


# matplotlib can name these, but not write them here: pgf needs a LaTeX installation
PLOT_FORMATS_NEEDING_MORE = {"pgf"}


def plot_path(path: str | os.PathLike | None, overwrite: bool = True) -> Path | None:
    """:func:`output_path` for a figure: its extension must be a format matplotlib writes
    (none: PNG, written to exactly this path). Checked without drawing anything."""
    p = output_path(path, overwrite)
    if p is None:
        return None
    fmt = p.suffix[1:].lower()
    if fmt:
        from matplotlib.backend_bases import FigureCanvasBase

        formats = sorted(set(FigureCanvasBase.get_supported_filetypes())
                         - PLOT_FORMATS_NEEDING_MORE)
        if fmt not in formats:
            raise BadInput(f"cannot draw a plot as {p.name}: '.{fmt}' is not a figure format "
                           f"(use {', '.join('.' + f for f in formats)})")
    return p


def distinct_outputs(**outputs: Path | None) -> None:
    """Refuse two options naming the same file (``--out X --mcap X`` would write one over
    the other); a character device such as /dev/null may take several."""
    from drill_twin.recording.output import is_device

    seen: dict[str, str] = {}
    for option, path in outputs.items():
        if path is None or is_device(path):
            continue
        real = os.path.realpath(path)
        name = "--" + option.replace("_", "-")
        if real in seen:
            raise BadInput(f"{seen[real]} and {name} are the same file {path}; give each "
                           f"output its own path")
        seen[real] = name


def output_dir(path: str | os.PathLike) -> Path:
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BadInput(f"cannot create output folder {p}: {exc.strerror}") from None
    if not os.access(p, os.W_OK):
        raise BadInput(f"output folder {p} is not writable")
    return p


class Progress:
    """A progress bar on stderr: redrawn in place on a terminal, every 10 % otherwise."""

    def __init__(self, label: str, stream=None, enabled: bool = True):
        self.label, self.stream, self.enabled = label, stream or sys.stderr, enabled
        self.tty = getattr(self.stream, "isatty", lambda: False)()
        self.start, self.last_decile = time.monotonic(), -1

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        fraction = min(max(fraction, 0.0), 1.0)
        elapsed = time.monotonic() - self.start
        eta = elapsed * (1 - fraction) / fraction if fraction > 0 else float("nan")
        bar = "#" * int(30 * fraction)
        text = f"{self.label} [{bar:<30}] {100 * fraction:5.1f}% {elapsed:6.1f} s (eta {eta:5.1f} s)"
        if self.tty:
            self.stream.write("\r" + text + ("\n" if fraction >= 1.0 else ""))
            self.stream.flush()
        elif int(fraction * 10) > self.last_decile:
            self.last_decile = int(fraction * 10)
            print(text, file=self.stream, flush=True)


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows ``(default: X)`` after an option's help unless the help already says what the
    default is, or there is none to show (``None``, ``False`` of a flag)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default" in text or action.default in (None, False, argparse.SUPPRESS) \
                or action.default == []:
            return text
        return super()._get_help_string(action)
