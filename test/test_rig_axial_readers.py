"""The rig starts only once every reader of the axial states is matched.

``/drill/axial_states`` is volatile: a reader matched after the first state misses the states
before it. The monitor waits for every axial state of a run with axial dynamics, so the
simulator must wait for the monitor's reader too, not only the recorder's (a run in separate
processes once lost its first 13 axial states this way, and the monitor then waited for them
until the stall timeout). Both rig modes are checked here; the runs themselves are in
``test_scenario_hoist.py`` and ``test_rig_hoist.py``. In one process the monitor has no
reader: it keeps the bytes the simulator publishes (its ``state_tap`` and ``axial_tap``), so
the simulator waits for the controller's and the recorder's readers only.
"""

from collections import Counter
from types import SimpleNamespace

from drill_twin.live import topics
from drill_twin.rig.inprocess import _checks
from drill_twin.rig.processes import axial_readers


def test_the_separate_processes_wait_for_the_monitor_the_controller_and_the_recorder():
    assert axial_readers(True, False, 0) == 1          # the monitor alone
    assert axial_readers(True, True, 0) == 2           # and the autodriller's controller
    assert axial_readers(True, True, 1) == 3           # and the recorder
    assert axial_readers(True, False, True) == 2
    assert axial_readers(False, True, 1) == 0          # no axial states at all


def _nodes(axial: bool, hoist: bool):
    pub = SimpleNamespace
    sim = SimpleNamespace(state_pub=pub(), setpoint_pub=pub(), measurement_pub=pub(),
                          downhole_pub=pub(), clock_pub=pub(), diagnostics_pub=pub(),
                          axial_pub=pub() if axial else None)
    ctl = SimpleNamespace(command_pub=pub(), feedback_topic=topics.JOINT_STATES,
                          hoist_pub=pub() if hoist else None)
    return sim, ctl


def test_one_process_waits_for_every_axial_reader_and_the_monitor_has_none():
    for hoist, recorded, expected in ((False, 0, 0), (True, 0, 1), (True, 1, 2)):
        sim, ctl = _nodes(axial=True, hoist=hoist)
        readers = Counter({topics.AXIAL_STATES: recorded, topics.JOINT_STATES: recorded})
        checks = _checks(sim, ctl, readers, True)
        axial = [n for _w, p, n in checks if p is sim.axial_pub]
        assert axial == [expected], (hoist, recorded)
        states = [n for _w, p, n in checks if p is sim.state_pub]
        assert states == [1 + recorded], (hoist, recorded)     # the controller (+ recorder)
    sim, ctl = _nodes(axial=False, hoist=False)
    assert all(p is not None for _w, p, _n in _checks(sim, ctl, Counter(), True))
