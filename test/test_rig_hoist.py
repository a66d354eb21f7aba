"""The hoist on the rig: ``/drill/axial_states`` and ``/drill/hoist_speed_cmd``.

In lockstep with ``hoist_answers`` every state waits for a torque and a hoist answer (in
either order) and the run is the offline one bit for bit: the live Plant stepped with the
same inputs and ``simulate()`` with the same per-period programs. Bad hoist commands are
refused and counted, a second answer is counted and not applied; the recorder writes both
topics (read back with rosbags) and the replay plays them."""

import math

import numpy as np
import pytest
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from rig_helpers import RosEnv, make_simulator, plant_row, state_row

from drill_twin.case import load_case
from drill_twin.live import topics
from drill_twin.physics import Plant, simulate
from drill_twin.ros import qos

CASE5 = "case5_axial_torsional_2000m"
TICKS, STEPS = 120, 10              # control periods of 10 ms, dt 1 ms
BAD = {30: math.nan, 31: math.inf, 32: 50.0}      # refused: the last valid speed is held


def _programs(case):
    k = np.arange(TICKS)
    motor = (10520.0 + 600.0 * np.sin(0.11 * k)) / case.gear_ratio
    hoist = case.block_speed_m_s - 0.25 * np.sin(0.07 * k)          # picks up, lowers
    return motor, hoist


class HoistStepper:
    """The test as a lockstep controller that commands the hoist: one torque and one hoist
    answer per state; records the joint and axial states."""

    def __init__(self, env, sim):
        self.env, self.sim = env, sim
        self.node = env.add(Node("rig_test_hoist", context=env.context))
        self.states, self.axial = [], []
        self.node.create_subscription(JointState, topics.JOINT_STATES,
                                      lambda msg: self.states.append(state_row(msg)),
                                      qos.state_qos())
        self.node.create_subscription(JointState, topics.AXIAL_STATES, self._on_axial,
                                      qos.state_qos())
        self.torque = self.node.create_publisher(Float64, topics.MOTOR_TORQUE_CMD,
                                                 qos.command_qos())
        self.hoist = self.node.create_publisher(Float64, topics.HOIST_SPEED_CMD,
                                                qos.command_qos())

    def _on_axial(self, msg):
        assert list(msg.name) == list(topics.AXIAL_JOINTS)
        self.axial.append(state_row(msg))

    def step(self, motor_nm, hoist_m_s, hoist_first=False):
        n = len(self.states)
        sends = [(self.torque, motor_nm), (self.hoist, hoist_m_s)]
        for pub, value in (reversed(sends) if hoist_first else sends):
            pub.publish(Float64(data=float(value)))
        self.env.spin_until_or_fail(lambda: len(self.states) > n and len(self.axial) > n,
                                    f"the states after answer {n}")
        assert len(self.states) == n + 1


def _reference(case, motor, hoist):
    """(joint rows, axial rows) of the live Plant stepped as the node steps it."""
    plant = Plant(case, "lumped_axial", 1e-3)
    held = case.block_speed_m_s
    joints, axial = [plant_row(plant)], [_axial_row(plant)]
    for k in range(TICKS):
        held = held if k in BAD else hoist[k]
        plant.step(case.gear_ratio * motor[k], STEPS, hoist_speed_m_s=held)
        joints.append(plant_row(plant))
        axial.append(_axial_row(plant))
    return np.array(joints), np.array(axial), plant


def _axial_row(p):
    return np.array([p.steps * round(p.dt_s * 1e9), p.hook_travel_m, p.bit_travel_m,
                     p.hoist_speed_m_s, p.bit_axial_velocity_m_s, p.hook_load_n,
                     p.weight_on_bit_n])


@pytest.fixture(scope="module")
def lockstep_run(tmp_path_factory):
    """One lockstep run with the recorder, its rows, the sim's counts and the file."""
    from drill_twin.ros.nodes.recorder_node import RecorderNode

    case = load_case(CASE5)
    motor, hoist = _programs(case)
    path = tmp_path_factory.mktemp("hoist") / "run.mcap"
    env = RosEnv()
    try:
        sim = make_simulator(env, case=CASE5, model="lumped_axial", hoist_answers=True,
                             duration_s=TICKS * STEPS * 1e-3)
        rec = env.add(RecorderNode(context=env.context, output_path=path))
        ctl = HoistStepper(env, sim)
        env.wait_matched((ctl.torque, 2), (ctl.hoist, 2), (sim.state_pub, 2),
                         (sim.axial_pub, 2))
        assert sim.hoist_sub.get_publisher_count() >= 1 and sim.ready()
        sim.start()
        env.spin_until_or_fail(lambda: ctl.states and ctl.axial, "the states at t = 0")
        for k in range(TICKS):
            if k == 50:         # a second hoist answer: counted, not applied
                ctl.hoist.publish(Float64(data=float(hoist[k])))
                env.spin_until_or_fail(lambda: sim.pacing.answered("hoist"), "the first")
                ctl.hoist.publish(Float64(data=-4.0))
                env.spin_until_or_fail(lambda: sim.gate.hoist_extra == 1, "the extra")
                n = len(ctl.states)
                ctl.torque.publish(Float64(data=float(motor[k])))
                env.spin_until_or_fail(lambda: len(ctl.states) > n and len(ctl.axial) > n,
                                       "the state after the torque answer")
                continue
            ctl.step(motor[k], BAD.get(k, hoist[k]), hoist_first=bool(k % 2))
        env.spin_until_or_fail(lambda: sim.finished, "the end of the run")
        env.spin_until_or_fail(lambda: rec.counts.received.get(topics.HOIST_SPEED_CMD, 0)
                               == TICKS + 1 and rec.counts.received.get(topics.AXIAL_STATES, 0)
                               == TICKS + 1, "the recorder to have everything")
        rec.close()
        return dict(states=np.array(ctl.states), axial=np.array(ctl.axial),
                    counts=sim.gate.counts(), failure=sim.failure, path=path,
                    motor=motor, hoist=hoist, case=case)
    finally:
        env.close()


def test_lockstep_with_the_hoist_is_the_offline_plant_bit_for_bit(lockstep_run):
    r = lockstep_run
    joints, axial, _ = _reference(r["case"], r["motor"], r["hoist"])
    assert r["failure"] is None
    assert np.array_equal(r["states"], joints)
    assert np.array_equal(r["axial"], axial)
    assert r["axial"][:, 6].max() > 0.0 and r["axial"][:, 6].min() == 0.0   # on and off bottom
    assert r["axial"][:, 4].min() < 0.0 < r["axial"][:, 4].max()
    assert r["counts"]["hoist_rejected"] == len(BAD) and r["counts"]["hoist_extra"] == 1
    assert r["counts"]["hoist_received"] == TICKS + 1 and r["counts"]["extra"] == 0


def test_lockstep_with_the_hoist_is_simulate_bit_for_bit(lockstep_run):
    """simulate() with the same programs held per control period (sampled mid-step, as it
    samples the torque) gives the rig's states and axial outputs at every period."""
    r = lockstep_run
    case, period = r["case"], STEPS * 1e-3
    held = np.array([r["hoist"][k] for k in range(TICKS)])
    for k in sorted(BAD):
        held[k] = held[k - 1]

    def at(values):
        return lambda t: values[np.minimum((np.asarray(t) / period).astype(int), TICKS - 1)]

    res = simulate(case, model="lumped_axial", table_torque_nm=at(case.gear_ratio * r["motor"]),
                   hoist_speed_m_s=at(held), duration_s=TICKS * period, output_dt_s=period)
    for i, name in enumerate(("table_angle_rad", "bit_angle_rad", "table_speed_rad_s",
                              "bit_speed_rad_s", "surface_torque_nm", "bit_torque_nm")):
        assert np.array_equal(getattr(res, name), r["states"][:, 1 + i]), name
    for col, name in ((4, "bit_axial_velocity_m_s"), (5, "hook_load_n"),
                      (6, "weight_on_bit_n")):
        assert np.array_equal(res.extras[name], r["axial"][:, col]), name


def test_the_recording_has_both_topics_as_published(lockstep_run):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    r = lockstep_run
    with AnyReader([r["path"]], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        got = {topics.AXIAL_STATES: [], topics.HOIST_SPEED_CMD: []}
        for c, _, raw in reader.messages():
            if c.topic in got:
                got[c.topic].append(reader.deserialize(raw, c.msgtype))
    assert types[topics.AXIAL_STATES] == "sensor_msgs/msg/JointState"
    assert types[topics.HOIST_SPEED_CMD] == "std_msgs/msg/Float64"
    rows = np.array([[m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, *m.position,
                      *m.velocity, *m.effort] for m in got[topics.AXIAL_STATES]])
    assert np.array_equal(rows, r["axial"])
    assert all(list(m.name) == ["hook", "bit"] for m in got[topics.AXIAL_STATES])
    sent = [m.data for m in got[topics.HOIST_SPEED_CMD]]
    assert len(sent) == TICKS + 1 and sent.count(-4.0) == 1 and math.isnan(sent[30])


def test_the_replay_plays_the_axial_states(lockstep_run):
    from drill_twin.ros.nodes.replay_node import ReplayNode

    r = lockstep_run
    env = RosEnv()
    try:
        got = []
        node = env.add(Node("axial_listener", context=env.context))
        node.create_subscription(JointState, topics.AXIAL_STATES,
                                 lambda msg: got.append(state_row(msg)), qos.state_qos())
        rp = env.add(ReplayNode(r["path"], rate=20.0, topics=[topics.AXIAL_STATES,
                                                              topics.HOIST_SPEED_CMD],
                                context=env.context, start_paused=True))
        env.spin_until_or_fail(lambda: rp._pubs[topics.AXIAL_STATES].get_subscription_count(),
                               "the listener to match")
        rp.start()
        env.spin_until_or_fail(lambda: rp.finished and len(got) == TICKS + 1, "the replay")
        assert rp.published[topics.HOIST_SPEED_CMD] == TICKS + 1
        assert np.array_equal(np.array(got), r["axial"])
    finally:
        env.close()


def test_realtime_hoist_commands_are_held_and_bad_ones_refused(capfd):
    env = RosEnv()
    try:
        sim = make_simulator(env, case=CASE5, model="lumped_axial", clock_mode="realtime",
                             publish_rate_hz=100.0)
        node = env.add(Node("rig_test_hoist_rt", context=env.context))
        pub = node.create_publisher(Float64, topics.HOIST_SPEED_CMD, qos.command_qos())
        env.wait_matched((pub, 1))
        for value, rejected in ((-0.3, 0), (math.nan, 1), (-9.0, 2)):
            received = sim.gate.hoist_received
            pub.publish(Float64(data=value))
            env.spin_until_or_fail(lambda: sim.gate.hoist_received > received, "the command")
            assert sim.gate.hoist_rejected == rejected
        sim.start()
        env.spin_until_or_fail(lambda: sim.tick >= 3, "three ticks")
        assert sim.plant.hoist_speed_m_s == -0.3 and sim.plant.hook_travel_m < 0.0
    finally:
        env.close()
    err = capfd.readouterr().err
    assert "hoist speed command nan m/s rejected" in err and "kept the last valid one" in err


def test_without_axial_dynamics_there_is_no_axial_topic_and_no_hoist_answer():
    env = RosEnv()
    try:
        sim = make_simulator(env, case="case2", model="lumped_axial")
        assert sim.axial_pub is None
        with pytest.raises(ValueError, match="hoist_answers needs axial dynamics: the lumped "
                                             "model of case2"):
            make_simulator(env, case="case2", model="lumped", hoist_answers=True)
    finally:
        env.close()


def test_pacing_with_hoist_answers_advances_on_the_second_answer_in_either_order():
    from drill_twin.live.pacing import Event, Pacing

    p = Pacing(True, 1.0, "hold", 3, hoist_answers=True)
    p.start(0)
    assert p.command(True, 1, "torque") == [] and p.answered("torque")
    assert p.missing() == ("hoist",) and p.tick == 0
    assert p.command(True, 2, "hoist") == [Event.ADVANCE] and not p.answered("torque")
    assert p.command(False, 3, "hoist") == [] and p.answered("hoist")    # a refused one too
    assert p.command(True, 4, "torque") == [Event.ADVANCE] and p.tick == 2
    assert p.command(True, 5, "torque") == []
    assert p.watchdog(5 + 2 * 10**9) == [Event.STALLED]        # the hoist never answered
    assert p.command(True, 6 + 2 * 10**9, "hoist") == [Event.ANSWERED_AGAIN, Event.ADVANCE,
                                                       Event.FINISHED]
    assert Pacing(False, 1.0, "hold", hoist_answers=True).channels == ("torque",)
    assert Pacing(True, 1.0, "hold").channels == ("torque",)


def test_a_rig_run_with_axial_dynamics_keeps_the_axial_states_and_writes_their_columns(
        tmp_path):
    """The rig's result holds /drill/axial_states at every state (the offline Plant's
    numbers: the built-in controller answers the torque, the hoist holds the case's block
    speed) and its CSV gains their columns; a torsional rig's CSV is unchanged."""
    from drill_twin.rig import RigConfig, run_rig
    from drill_twin.rig.config import AXIAL_COLUMNS

    cfg = RigConfig(case=CASE5, model="lumped_axial", controller="pi", setpoint_rpm=60.0,
                    duration_s=1.0)
    rig = run_rig(cfg)
    assert tuple(rig.extras) == AXIAL_COLUMNS and len(rig.time_s) == 101
    case = load_case(CASE5)
    plant = Plant(case, "lumped_axial", 1e-3)
    rows = [_axial_row(plant)]
    for motor in rig.motor_torque_cmd_nm[:-1]:
        plant.step(case.gear_ratio * motor, STEPS)
        rows.append(_axial_row(plant))
    got = np.column_stack([rig.extras[n] for n in AXIAL_COLUMNS])
    assert np.array_equal(got, np.array(rows)[:, 1:])
    assert rig.extras["hoist_speed_m_s"][0] == case.block_speed_m_s
    header = rig.to_csv(tmp_path / "rig.csv").read_text().splitlines()[0].split(",")
    assert header[-6:] == list(AXIAL_COLUMNS)
    plain = run_rig(RigConfig(case="case2", model="lumped", duration_s=0.2))
    assert plain.extras is None
    assert "weight_on_bit_n" not in plain.to_csv(tmp_path / "plain.csv").read_text()
