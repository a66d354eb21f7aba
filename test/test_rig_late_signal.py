"""A stop signal that arrives after the run's last state, while the rig drains and stops its
nodes, still stops the caller: ``run_rig`` raises KeyboardInterrupt (``drill-twin rig`` then
exits 130) instead of returning the result as if nothing came. Before, the rig caught the
signal and checked for it only while it spun for the monitor, so a SIGTERM sent to a loop
of ``run_rig`` calls (a sweep, a notebook) could be dropped and the loop went on.

The signal is sent from inside the stop itself: the in-process rig's node teardown, and
with ``--processes`` the stop of the node processes."""

import os
import signal

import pytest

from drill_twin.rig import RigConfig, inprocess, processes, run_rig


def _signalling(original):
    def stop(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)      # the handler runs before the next line
        return original(*args, **kwargs)
    return stop


def test_a_sigterm_during_the_teardown_of_the_in_process_rig_stops_the_caller(monkeypatch):
    monkeypatch.setattr(inprocess, "teardown", _signalling(inprocess.teardown))
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt, match="SIGTERM"):
        run_rig(RigConfig(duration_s=1.0))
    assert signal.getsignal(signal.SIGTERM) is before      # the caller's handler is back


def test_a_sigterm_while_the_node_processes_stop_stops_the_caller(monkeypatch):
    monkeypatch.setattr(processes, "_stop_all", _signalling(processes._stop_all))
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt, match="SIGTERM"):
        run_rig(RigConfig(duration_s=1.0, processes=True))
    assert signal.getsignal(signal.SIGTERM) is before

