"""drill_twin.run.interrupt in this process: the first SIGINT raises KeyboardInterrupt, later
ones are ignored (the clean-up is not cut short), one Python drops (raised in a weakref
callback, as importlib's module locks have) stays pending, silently, and the next stage
honours it; an inherited SIG_IGN is kept, and ``main([...])`` called from Python gives the
caller's handler back."""

import os
import signal

import pytest

from drill_twin.run import interrupt
from drill_twin.cli.main import main


@pytest.fixture
def saved_handler():
    saved = signal.getsignal(signal.SIGINT)
    yield saved
    signal.signal(signal.SIGINT, saved)


def test_the_first_sigint_interrupts_and_later_ones_are_ignored(saved_handler):
    previous = interrupt.install()
    assert previous is saved_handler
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)  # the handler runs as os.kill returns
        pytest.fail("no KeyboardInterrupt")
    os.kill(os.getpid(), signal.SIGINT)      # while the first unwinds: ignored
    interrupt.release(previous, own_process=False)
    assert signal.getsignal(signal.SIGINT) is saved_handler
    assert not interrupt.pending()           # nothing left for the rest of this process


def test_a_process_that_ignores_sigint_keeps_ignoring_it(saved_handler):
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    previous = interrupt.install()
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    interrupt.release(previous, own_process=False)
    assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN


def test_main_from_python_restores_the_callers_handler(saved_handler, capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    assert signal.getsignal(signal.SIGINT) is saved_handler
    assert main(["simulate", "--table-torque", "9250", "--duration", "nan"]) == 2
    assert signal.getsignal(signal.SIGINT) is saved_handler


def test_a_sigint_python_drops_stays_pending_and_the_next_stage_honours_it(saved_handler,
                                                                           capsys):
    import gc
    import weakref

    from drill_twin.ros.spin import StopSignals

    class Thing:
        pass

    previous = interrupt.install()
    try:
        thing = Thing()
        ref = weakref.ref(thing, lambda _r: os.kill(os.getpid(), signal.SIGINT))
        del thing                            # the callback runs, the KeyboardInterrupt in it
        gc.collect()                         # is "ignored" by Python
        assert ref() is None and interrupt.pending()
        assert "Traceback" not in capsys.readouterr().err   # the drop was silent
        with StopSignals() as stop:
            assert stop.signum == signal.SIGINT              # a spin stage stops at once
        with pytest.raises(KeyboardInterrupt):
            interrupt.check()
    finally:
        interrupt.caught()
        interrupt.release(previous, own_process=False)
    assert not interrupt.pending()


def test_an_rclpy_object_cut_half_built_by_the_interrupt_dies_silently(saved_handler,
                                                                       monkeypatch):
    """The interrupt can land inside an rclpy constructor (RcutilsLogger.__init__ during a
    node's start-up); the half-built object's __del__ then raises (an attribute its
    __init__ never set), which Python hands to sys.unraisablehook (printed as a traceback).
    Once the interrupt fired, that is dropped; before, and for anything not rclpy's, the
    previous hook still gets it."""
    import gc
    import sys

    from rclpy.impl.rcutils_logger import RcutilsLogger

    class Mine:
        def __del__(self):
            raise AttributeError("our own bug")

    def half_built():
        RcutilsLogger.__new__(RcutilsLogger)   # __init__ never ran: __del__ fails
        gc.collect()

    seen = []
    monkeypatch.setattr(sys, "unraisablehook", lambda args: seen.append(args.object))
    previous = interrupt.install()            # keeps that hook as the previous one
    try:
        half_built()
        assert [o.__qualname__ for o in seen] == ["RcutilsLogger.__del__"]  # not yet fired
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            pytest.fail("no KeyboardInterrupt")
        half_built()
        Mine()
        gc.collect()
        assert [o.__qualname__ for o in seen] == ["RcutilsLogger.__del__",
                                                  f"{Mine.__qualname__}.__del__"]
    finally:
        interrupt.caught()
        interrupt.release(previous, own_process=False)


def test_a_ctrl_c_a_library_turns_into_a_failure_of_its_own_exits_130(saved_handler, monkeypatch,
                                                                      capsys):
    """A message type's C-extension import reports a KeyboardInterrupt that lands in it as
    an ImportError (rosidl's import_type_support): that error is not a traceback and exit 1,
    the entry point knows a Ctrl-C arrived and exits 130, 'interrupted', as at any moment."""
    import drill_twin.cli.simulate as simulate

    def swallowing_run(args):
        try:
            signal.raise_signal(signal.SIGINT)      # the handler runs before this returns
        except KeyboardInterrupt:
            raise ImportError("could not import the type support") from None
        pytest.fail("no KeyboardInterrupt")

    monkeypatch.setattr(simulate, "run", swallowing_run)
    assert main(["simulate"]) == 130
    assert capsys.readouterr().err.rstrip().endswith("drill-twin simulate: interrupted")
    assert signal.getsignal(signal.SIGINT) is saved_handler


def test_an_error_without_a_ctrl_c_is_not_taken_for_one(saved_handler, monkeypatch):
    import drill_twin.cli.simulate as simulate

    def failing_run(args):
        raise ImportError("a real one")

    monkeypatch.setattr(simulate, "run", failing_run)
    with pytest.raises(ImportError, match="a real one"):
        main(["simulate"])


def test_a_ctrl_c_a_c_extension_prints_with_pyerr_print_is_silent(saved_handler, tmp_path,
                                                                  monkeypatch, capfd):
    """numpy's import_array() (in numba's, scipy's, h5py's extension modules) calls
    PyErr_Print() when its import of numpy fails, then raises an ImportError: a Ctrl-C that
    landed in that import used to print a KeyboardInterrupt traceback before "interrupted".
    PyRun_SimpleString ends in the same PyErr_Print. Once the interrupt fired, that print is
    silent; any other error still prints its traceback."""
    import ctypes
    import sys

    (tmp_path / "kbd_in_import.py").write_text(
        "import signal\nsignal.raise_signal(signal.SIGINT)\n")
    (tmp_path / "error_in_import.py").write_text("raise ValueError('a real one')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    previous = interrupt.install()
    try:
        assert ctypes.pythonapi.PyRun_SimpleString(b"import error_in_import") == -1
        assert "ValueError: a real one" in capfd.readouterr().err      # before any Ctrl-C
        assert ctypes.pythonapi.PyRun_SimpleString(b"import kbd_in_import") == -1
        assert interrupt.pending()
        assert capfd.readouterr().err == ""
        sys.modules.pop("error_in_import", None)
        assert ctypes.pythonapi.PyRun_SimpleString(b"import error_in_import") == -1
        assert "ValueError: a real one" in capfd.readouterr().err      # and after one
    finally:
        interrupt.caught()
        interrupt.release(previous, own_process=False)
    assert sys.excepthook is not interrupt.excepthook         # the caller's hook is back
