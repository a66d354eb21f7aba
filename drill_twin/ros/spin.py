"""Executors and the one ``main()`` body every node's console script shares (:func:`run_node`).

``make_executor(kind, context)``: ``"events"`` is :class:`rclpy.experimental.EventsExecutor`,
``"single"`` the :class:`rclpy.executors.SingleThreadedExecutor`. The default (the
``executor`` row of :mod:`drill_twin.run.schema`) is chosen on the numbers of
``benchmarks/bench_rig.py`` (see the README).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import textwrap
import threading

from drill_twin.run.exits import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from drill_twin.run.schema import EXECUTORS, param

DEFAULT_EXECUTOR = param("executor").default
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
    :func:`spin_until_complete` polls, instead of a KeyboardInterrupt raised inside whatever
    callback happens to run (the executor would log it as FATAL and the callback would stop
    half-way). Outside the main thread it installs nothing and never fires.

    A busy executor (a lockstep rig: every callback queues the next event) never returns
    from a timed spin, so a signal also completes the wake-up future that
    :func:`spin_until_complete` spins on (:meth:`wake_for`); from a helper thread, because
    the handler runs in the main thread, which may hold that future's lock just then.

    ``sigint_after``: what SIGINT gets on exit instead of the handler it had (a node's
    clean-up follows the spin, and Ctrl-C pressed again must find it ignored at once: the
    handler restored in between raised a KeyboardInterrupt into the clean-up's first line)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, sigint_after=None):
        self.signum: int | None = None
        self._sigint_after = sigint_after
        self._saved: dict = {}
        self._wakes: dict = {}            # id(future) -> (future, its wake-up future)

    def __enter__(self) -> "StopSignals":
        from drill_twin.run import interrupt

        if threading.current_thread() is threading.main_thread():
            for sig in self.SIGNALS:
                self._saved[sig] = signal.signal(sig, self._on_signal)
        if interrupt.pending():          # a Ctrl-C the stage before could not raise
            self.signum = signal.SIGINT
        return self

    def _on_signal(self, signum, _frame) -> None:
        self.signum = signum
        if self._wakes:
            threading.Thread(target=self._wake_all, daemon=True).start()

    def _wake_all(self) -> None:
        for _future, wake in list(self._wakes.values()):
            if not wake.done():
                wake.set_result(None)

    def wake_for(self, future):
        """A future that completes when ``future`` does or a signal is caught (one per
        future: a spin in slices reuses it)."""
        from rclpy.task import Future

        held = self._wakes.get(id(future))
        if held is not None and held[0] is future:
            return held[1]
        wake = Future()
        self._wakes[id(future)] = (future, wake)
        future.add_done_callback(lambda _f: wake.done() or wake.set_result(None))
        if self.signum is not None and not wake.done():
            wake.set_result(None)
        return wake

    def __exit__(self, *_exc) -> None:
        for sig, handler in self._saved.items():
            if sig == signal.SIGINT and self._sigint_after is not None:
                handler = self._sigint_after
            signal.signal(sig, handler)
        self._saved.clear()
        self._wakes.clear()

    def raise_if_stopped(self) -> None:
        if self.signum is not None:
            raise KeyboardInterrupt(signal.Signals(self.signum).name)


def spin_until_complete(executor, future, timeout_s: float | None = None,
                        stop: StopSignals | None = None) -> bool:
    """Spin until ``future`` is done (True), or ``timeout_s`` passed or ``stop`` caught a
    signal (False); never raises on the time running out.

    Spins in short slices: the experimental EventsExecutor does not return from an unbounded
    spin on SIGINT (it busy-waits on the shut-down context), and a caught signal is noticed
    between slices. It does not return at a slice's end either while every callback queues
    another event (a lockstep rig), so with ``stop`` it spins on ``stop.wake_for(future)``,
    which a caught signal completes: Ctrl-C stops a lockstep run at once.
    """
    import time

    target = future if stop is None else stop.wake_for(future)
    deadline = None if timeout_s is None else time.monotonic() + timeout_s
    while not future.done():
        if stop is not None and stop.signum is not None:
            return False
        left = SLICE_S if deadline is None else min(SLICE_S, deadline - time.monotonic())
        if left <= 0:
            return False
        executor.spin_until_future_complete(target, timeout_sec=left)
    return True


def add_rt_priority_option(parser) -> None:
    """``--rt-priority N`` from its row of :mod:`drill_twin.run.schema` (the row checks it)."""
    row = param("rt_priority")
    parser.add_argument(row.flag, type=int, default=row.default, metavar=row.metavar,
                        help=f"{row.help()}; {row.constraint(with_unit=False)}")


def spin_for(executor, duration_s: float) -> None:
    """Spin ``executor`` for ``duration_s`` of wall time (a drain, not a wait for something)."""
    from rclpy.task import Future

    spin_until_complete(executor, Future(), duration_s)


def run_node(node_class, args=None, prog: str | None = None, description: str | None = None,
             options=None, build=None, finish=None, parameter_help: bool = True,
             params_node: str | None = None, **node_kwargs) -> int:
    """The console script of a node: init rclpy, build the node, spin until Ctrl-C/SIGTERM
    (exit 0) or the node's ``stop_future`` (exit 1), tear down; Ctrl-C and SIGTERM are
    caught (:class:`StopSignals`), the handlers restored afterwards.

    A bad parameter, case file or option is reported on one line and exits 2. Hooks for a
    node that needs more (the recorder): ``options(parser)`` adds the script's own argparse
    options; ``build(opts, **node_kwargs)`` makes the node from them (default:
    ``node_class(**node_kwargs)``); ``finish(node, code)`` runs after spinning, before the
    node is destroyed (close files, print counts) and returns the exit code.
    ``parameter_help``: ``--help`` lists the node's ROS parameters (built once, quietly).
    ``params_node``: the node's key in :data:`drill_twin.run.schema.NODES`; its
    ``--params-file`` files are checked first as case files are
    (:mod:`drill_twin.live.params_file`), and the case they give is the node's ``case_base``.
    """
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions
    from rclpy.task import Future
    from rclpy.utilities import remove_ros_args

    from drill_twin.live.parent import stop_with_parent
    from drill_twin.ros.node_help import ISOLATION
    from drill_twin.ros.node_help import parameter_help as help_text

    stop_with_parent()
    prog = prog or node_class.__name__
    argv = sys.argv if args is None else args
    if params_node is not None:          # before rclpy reads them: the case loader's rules
        from drill_twin.live.params_file import check_params_files

        try:
            base = check_params_files(argv, params_node)
        except ValueError as exc:        # CaseError
            return _bad_input(prog, exc)
        if base is not None:
            node_kwargs["case_base"] = base
    try:
        script_args = remove_ros_args(args=argv)[1:]
    except Exception as exc:  # noqa: BLE001 -- rcl's RCLInvalidROSArgsError
        return _bad_input(prog, f"the ROS arguments cannot be used: {exc}")
    wants_help = any(a in ("-h", "--help") for a in script_args)
    parser = argparse.ArgumentParser(
        prog=prog, description=description or node_class.__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=("\n\n".join(([help_text(node_class)] if parameter_help else [])
                               + [textwrap.fill(ISOLATION, 79)])
                if wants_help else None))
    row = param("executor")
    parser.add_argument(row.flag, choices=row.choices, default=row.default, help=row.help())
    add_rt_priority_option(parser)
    if options is not None:
        options(parser)
    opts = parser.parse_args(script_args)
    try:
        param("rt_priority").check(opts.rt_priority)
    except ValueError as exc:
        parser.error(str(exc))
    if opts.rt_priority is not None:     # before rclpy.init: the middleware threads inherit it
        from drill_twin.live.rt_priority import enable

        enable(opts.rt_priority)
    from drill_twin.live import fastdds

    os.environ.update(fastdds.changes())     # the rig's Fast DDS profile, unless one is named
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 -- rcl's RCLError: ROS arguments it cannot parse
        return _bad_input(prog, f"the ROS arguments cannot be used: {exc}")
    node = executor = None
    code = EXIT_OK
    original = signal.getsignal(signal.SIGINT)     # given back after the clean-up
    try:
        try:
            node = build(opts, **node_kwargs) if build else node_class(**node_kwargs)
        except (ValueError, ParameterException) as exc:   # CaseError, DtError, ParamError,
            return _bad_input(prog, exc)   # OutputPathError; rclpy's parameter type errors
        executor = make_executor(opts.executor)
        executor.add_node(node)
        stop = getattr(node, "stop_future", None) or Future()
        with StopSignals(sigint_after=signal.SIG_IGN) as signals:   # held from here on
            spin_until_complete(executor, stop, stop=signals)
        code = EXIT_FAILED if stop.done() else EXIT_OK
    except (KeyboardInterrupt, ExternalShutdownException):
        code = EXIT_OK
    finally:
        with _ctrl_c_held(original):     # a second Ctrl-C must not cut the clean-up short
            if executor is not None:
                executor.shutdown()
            if node is not None:
                if finish is not None:
                    code = finish(node, code)
                node.destroy_node()
            if rclpy.ok():
                rclpy.shutdown()
    return code


@contextlib.contextmanager
def _ctrl_c_held(restore):
    """SIGINT ignored while a node closes (its recording finished, its node destroyed),
    ``restore`` given back after: the signal that stopped it may come again (a user
    pressing twice, the kernel's parent death signal beside the rig's own), and a
    KeyboardInterrupt there would leave a file half-written. The spin's StopSignals leaves
    SIGINT ignored already (``sigint_after``), so no handler that raises comes back in
    between. SIGTERM and SIGKILL still end a clean-up that hangs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, restore)


def _bad_input(prog: str, exc) -> int:
    """Report bad input on one line (exit 2)."""
    text = " ".join(str(exc).split())
    print(f"{prog}: error: {text}", file=sys.stderr)
    return EXIT_BAD_INPUT
