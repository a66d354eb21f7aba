"""drill_twin.cli.interrupt in this process: the first SIGINT raises KeyboardInterrupt, later
ones are ignored (the clean-up is not cut short), an inherited SIG_IGN is kept, and
``main([...])`` called from Python gives the caller's handler back."""

import os
import signal

import pytest

from drill_twin.cli import interrupt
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
