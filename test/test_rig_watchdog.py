"""The lockstep watchdog: a controller that stops answering is reported, not waited on.

The simulator's steady-clock watchdog is the only wall-clock element of lockstep; the test
waits for it by spinning on the simulator's ``stop_future`` with a deadline far above
``command_timeout_s``, so a missing watchdog fails the test instead of hanging it.
"""

import time

import pytest
from drill_twin.rig import RigConfig, RigError
from drill_twin.rig.inprocess import run_inprocess
from rig_helpers import DEADLINE_S, Stepper, diagnostic_values, make_simulator

TIMEOUT_S = 0.25


def test_a_silent_controller_is_reported_after_the_timeout_and_may_resume(env, capfd):
    sim = make_simulator(env, command_timeout_s=TIMEOUT_S)
    stepper = Stepper(env, sim)
    stepper.start()
    for _ in range(3):
        stepper.step(1000.0)
    last_answer_s = time.monotonic()
    env.spin_until_or_fail(sim.stop_future.done, "the watchdog")
    assert time.monotonic() - last_answer_s >= TIMEOUT_S      # not before the timeout
    assert sim.stalled and sim.tick == 3 and len(stepper.states) == 4   # no step taken
    assert sim.failure == sim.stop_future.result()
    assert sim.failure.startswith("lockstep stalled: no motor torque command answered step 3 "
                                  "(t = 0.030 s) within command_timeout_s = 0.25 s")
    assert "/drill/joint_states" in sim.failure
    assert sim.failure in capfd.readouterr().err            # logged as an error, once
    env.spin_until_or_fail(lambda: any(diagnostic_values(d)["message"] == "stalled"
                               for d in stepper.diagnostics), "the stalled diagnostics")
    assert diagnostic_values(stepper.diagnostics[-1])["timeouts"] == "1"
    # the controller comes back: the step it owed is taken and the run goes on
    stepper.step(1000.0)
    assert not sim.stalled and sim.tick == 4
    assert "controller answered step 3 again" in capfd.readouterr().err
    # ... and a second silence is reported again (completing the done future again is fine)
    env.spin_until_or_fail(lambda: sim.stalled, "the second stall")
    assert sim.stalled and sim.timeouts == 2 and "answered step 4 " in sim.failure


def test_run_inprocess_raises_a_clear_error_when_the_controller_stops(monkeypatch):
    """The real controller node goes silent after 50 answers: RigError, not a hang."""
    answers = 50
    cfg = RigConfig(duration_s=5.0, command_timeout_s=TIMEOUT_S)

    def hook(sim, ctl, monitor, executor):
        send = ctl._send

        def send_then_stop(value):
            if ctl.updates <= answers:
                send(value)

        monkeypatch.setattr(ctl, "_send", send_then_stop)
        # a broken watchdog would spin forever: end the run at a deadline instead, which
        # makes run_inprocess return normally and the pytest.raises below fail
        deadline = monitor.create_timer(DEADLINE_S, lambda: monitor.done.done()
                                        or monitor.done.set_result("deadline"))
        assert deadline is not None

    with pytest.raises(RigError, match=r"lockstep stalled: no motor torque command answered "
                                       r"step 50 \(t = 0\.500 s\) within command_timeout_s = "
                                       r"0\.25 s"):
        run_inprocess(cfg, node_hook=hook)


def test_the_answer_window_opens_when_the_state_is_sent(env):
    """The watchdog times the controller from the moment the state at t = 0 went out, so the
    simulator's own work in publishing it is not counted against the controller (it used to
    be: the first publish JIT-loaded the physics, ~0.3 s, and a 0.25 s timeout tripped at
    step 0 in a fresh process)."""
    sim = make_simulator(env, command_timeout_s=TIMEOUT_S)
    sent_ns = []
    publish = sim._publish_state

    def publish_and_note():
        publish()
        sent_ns.append(sim._steady.now().nanoseconds)

    sim._publish_state = publish_and_note
    sim.start()
    assert len(sent_ns) == 1 and sim.pacing.last_event_ns >= sent_ns[0]
