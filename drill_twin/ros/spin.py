"""Executors and the one ``main()`` body every node's console script shares.

``make_executor(kind, context)``: ``"events"`` is :class:`rclpy.experimental.EventsExecutor`,
``"single"`` the :class:`rclpy.executors.SingleThreadedExecutor`. The default is chosen on the
numbers of ``benchmarks/bench_rig.py`` (see the README).
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading

EXECUTORS = ("events", "single")
DEFAULT_EXECUTOR = "events"
SLICE_S = 0.2


def make_executor(kind: str = DEFAULT_EXECUTOR, context=None):
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        return _with_real_stderr(EventsExecutor, context)
    if kind == "single":
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor(context=context)
    raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}, got {kind!r}")


def _with_real_stderr(factory, context):
    """EventsExecutor enables ``faulthandler`` on ``sys.stderr``, which has no file
    descriptor in a notebook or under pytest's capture; give it the process's real stderr."""
    try:
        sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):
        saved, sys.stderr = sys.stderr, sys.__stderr__
        try:
            return factory(context=context)
        finally:
            sys.stderr = saved
    return factory(context=context)


class StopSignals:
    """``with StopSignals() as stop:`` turns SIGINT and SIGTERM into ``stop.signum``, which
    :func:`spin_until` polls, instead of a KeyboardInterrupt raised inside whatever callback
    happens to run (the executor would log it as FATAL and the callback would stop half-way).
    Outside the main thread it installs nothing and never fires."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.signum: int | None = None
        self._saved: dict = {}

    def __enter__(self) -> "StopSignals":
        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._saved[sig] = signal.signal(sig, self._on_signal)
        return self

    def _on_signal(self, signum, _frame) -> None:
        self.signum = signum

    def __exit__(self, *_exc) -> None:
        for sig, handler in self._saved.items():
            signal.signal(sig, handler)
        self._saved.clear()

    def raise_if_stopped(self) -> None:
        if self.signum is not None:
            raise KeyboardInterrupt(signal.Signals(self.signum).name)


def spin_until(executor, future, timeout_s: float | None = None,
               stop: StopSignals | None = None) -> bool:
    """Spin until ``future`` is done (True), ``timeout_s`` passed or ``stop`` caught a signal
    (False).

    Spins in short slices: the experimental EventsExecutor does not return from an unbounded
    spin on SIGINT (it busy-waits on the shut-down context), and a caught signal is noticed
    between slices.
    """
    import time

    deadline = None if timeout_s is None else time.monotonic() + timeout_s
    while not future.done():
        if stop is not None and stop.signum is not None:
            return False
        left = SLICE_S if deadline is None else min(SLICE_S, deadline - time.monotonic())
        if left <= 0:
            return False
        executor.spin_until_future_complete(future, timeout_sec=left)
    return True


def rt_priority_arg(text: str) -> int:
    """argparse type of ``--rt-priority``: an int in 1..99 (a clear error otherwise)."""
    from drill_twin.ros.rt_priority import check_priority

    try:
        return check_priority(int(text))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc) if text.strip().lstrip("-").isdigit()
                                         else f"not an integer: {text!r}") from None


def add_rt_priority_option(parser) -> None:
    parser.add_argument("--rt-priority", type=rt_priority_arg, default=None, metavar="N",
                        help="run the executor thread under SCHED_FIFO at priority N (1..99) "
                        "and lock memory; if the system refuses, say so and run at normal "
                        "priority (default: normal priority)")


def run_node(node_class, args=None, prog: str | None = None, description: str | None = None,
             **node_kwargs) -> int:
    """Init rclpy, build the node, spin until Ctrl-C/SIGTERM (0) or its ``stop_future`` (1).

    A bad parameter or case file is reported on one line and exits 2.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions
    from rclpy.task import Future
    from rclpy.utilities import remove_ros_args

    from drill_twin.case import CaseError
    from drill_twin.physics import DtError
    from drill_twin.ros.node_help import parameter_help
    from drill_twin.ros.parent import stop_with_parent

    stop_with_parent()
    argv = sys.argv if args is None else args
    wants_help = any(a in ("-h", "--help") for a in remove_ros_args(args=argv)[1:])
    parser = argparse.ArgumentParser(
        prog=prog or node_class.__name__, description=description or node_class.__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=parameter_help(node_class) if wants_help else None)
    parser.add_argument("--executor", choices=EXECUTORS, default=DEFAULT_EXECUTOR,
                        help="rclpy executor")
    add_rt_priority_option(parser)
    opts = parser.parse_args(remove_ros_args(args=argv)[1:])
    if opts.rt_priority is not None:     # before rclpy.init: the middleware threads inherit it
        from drill_twin.ros.rt_priority import enable

        enable(opts.rt_priority)
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = executor = None
    code = 0
    try:
        try:
            node = node_class(**node_kwargs)
        except (CaseError, DtError, ValueError) as exc:
            print(f"{node_class.__name__}: error: {exc}", file=sys.stderr)
            return 2
        executor = make_executor(opts.executor)
        executor.add_node(node)
        stop = getattr(node, "stop_future", None) or Future()
        with StopSignals() as signals:
            spin_until(executor, stop, stop=signals)
        code = 1 if stop.done() else 0
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    finally:
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return code
