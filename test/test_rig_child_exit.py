"""A node process of ``drill-twin rig --processes`` that exits before the run is over: the
RigError says what had come in (states, commands) and gives the last lines of every node's
log, the one that exited first. A simulator that stalls at step 0 exits 1, and whether the
controller ever answered is then in the monitor's counts and the controller's own lines."""

from types import SimpleNamespace

import pytest

from drill_twin.errors import RigError
from drill_twin.rig import processes
from drill_twin.rig.config import RigConfig


class _Child:
    def __init__(self, name, code, lines):
        self.name, self._code, self._lines = name, code, lines
        self.proc = SimpleNamespace(poll=lambda: self._code)

    def tail(self, lines=8):
        return "\n".join(f"  [{self.name}] {line}" for line in self._lines[-lines:])


class _Monitor:
    def __init__(self):
        self.done = SimpleNamespace(done=lambda: False)
        self.stamps_ns = [0]

    def counts_text(self):
        return "1 of 601 states, 0 commands"


def test_a_node_that_exits_early_is_reported_with_the_counts_and_every_log(monkeypatch):
    monkeypatch.setattr(processes, "spin_until_complete", lambda *a, **k: None)
    children = [_Child("controller", None, ["ztorque at 50 rpm"]),
                _Child("simulator", 1, ["lockstep stalled: no motor torque command"])]
    signals = SimpleNamespace(raise_if_stopped=lambda: None)
    guard = SimpleNamespace(check=lambda final=False: False)
    with pytest.raises(RigError) as info:
        processes._spin_until_done(None, _Monitor(), children, RigConfig(), signals, guard)
    text = str(info.value)
    assert text.startswith("the simulator process exited with code 1 before the run finished "
                           "(1 of 601 states, 0 commands in):\n")
    lines = text.splitlines()[1:]
    assert lines == ["  [simulator] lockstep stalled: no motor torque command",
                     "  [controller] ztorque at 50 rpm"]
