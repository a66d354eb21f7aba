"""Two rigs at once: apart (two domains; two namespaces on one domain) each is bit for bit the
lone run; together (one domain and namespace), or with a stray command publisher, the rig
stops with the guard's one-line message and exit 1, never a silent mix or a hang.

The rigs side by side run in two threads of this process, each with its own rclpy Context
(its own DDS participant, as two processes would have); a barrier in ``node_hook`` holds
both until both have their nodes, so they are on the graph together, and a second one in
``start_hook`` holds both until both have matched their endpoints (a recording rig matches
later than one without), so they start together; the monitors' receipt times show that the
runs overlapped. The second domain is reserved machine-wide
(drill_twin.live.domains), as the session's is in conftest.
"""

import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace

import numpy as np
import pytest

from drill_twin.live import topics
from drill_twin.live.domains import reserve_domain_id
from drill_twin.recording.reader import describe
from drill_twin.rig import RigConfig
from drill_twin.rig.inprocess import run_inprocess

SIGNALS = ("time_s", "table_angle_rad", "bit_angle_rad", "table_speed_rad_s",
           "bit_speed_rad_s", "surface_torque_nm", "bit_torque_nm", "motor_torque_cmd_nm")
DEADLINE_S = 120.0
SESSION_DOMAIN = int(os.environ["ROS_DOMAIN_ID"])


def _config(**changes) -> RigConfig:
    # 8 s of case 2 under the stiff PI: stick-slip, where any mixed command shows at once
    return RigConfig(case="case2", model="distributed", controller="pi", setpoint_rpm=50.0,
                     duration_s=8.0, **changes)


def _same(a, b, estimates=False) -> None:
    names = SIGNALS + (("bit_speed_estimate_rad_s", "bit_torque_estimate_nm") if estimates
                       else ())
    for name in names:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def _side_by_side(configs):
    """Run ``configs`` at once, one thread each: (results, [(first, last) receipt times],
    {index: (the simulator's endpoint names, the monitor)})."""
    barrier = threading.Barrier(len(configs), timeout=60)
    start = threading.Barrier(len(configs), timeout=60)
    results, spans, errors, hooks = [None] * len(configs), [None] * len(configs), [], {}

    def run(i, cfg):
        def hook(sim, ctl, monitor, _executor):
            names = {e: getattr(sim, e).topic_name for e in ("state_pub", "clock_pub",
                                                                 "diagnostics_pub", "command_sub")}
            hooks[i] = (names, monitor)
            barrier.wait()

        try:
            results[i] = run_inprocess(cfg, node_hook=hook, start_hook=start.wait)
            monitor = hooks[i][1]
            spans[i] = (monitor.first_state_s, monitor.last_state_s)
        except BaseException as exc:             # reported in the main thread
            errors.append(exc)
            barrier.abort()
            start.abort()

    threads = [threading.Thread(target=run, args=(i, c)) for i, c in enumerate(configs)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(DEADLINE_S)
    assert not any(t.is_alive() for t in threads), "a rig did not finish"
    if errors:
        raise errors[0]
    return results, spans, hooks


def _overlapped(spans) -> bool:
    return max(first for first, _ in spans) < min(last for _, last in spans)


def test_two_rigs_on_two_domains_at_once_are_each_the_lone_run():
    lone = run_inprocess(_config())
    with reserve_domain_id(1, 101) as other:
        assert other.domain_id != SESSION_DOMAIN
        (a, b), spans, _ = _side_by_side([_config(domain_id=SESSION_DOMAIN),
                                          _config(domain_id=other.domain_id)])
    assert _overlapped(spans), spans
    assert len(a.time_s) == 801
    _same(a, lone)
    _same(b, lone)
    for run in (a, b):           # the last answer may or may not be taken (test_rig_lockstep)
        counts = dict(run.counts)
        assert counts.pop("received") in (800, 801)
        assert counts == {"rejected": 0, "clamped": 0, "dropped": 0, "extra": 0, "timeouts": 0,
                          "bad_states": 0}


def test_two_lockstep_rigs_in_two_namespaces_of_one_domain_are_each_the_lone_run(tmp_path):
    """Observer included and one rig recording: the namespaced topics (and /clock, remapped
    under the namespace) are the rig's own, and the file holds the contract's names."""
    lone = run_inprocess(_config(observer=True))
    path = tmp_path / "a.mcap"
    (a, b), spans, hooks = _side_by_side([
        _config(observer=True, namespace="/rig_a", record=str(path)),
        _config(observer=True, namespace="rig_b")])
    assert _overlapped(spans), spans
    assert hooks[0][0] == {"state_pub": "/rig_a/drill/joint_states", "clock_pub": "/rig_a/clock",
                           "diagnostics_pub": "/rig_a/diagnostics",
                           "command_sub": "/rig_a/drill/motor_torque_cmd"}
    assert hooks[1][0]["clock_pub"] == "/rig_b/clock"
    _same(a, lone, estimates=True)
    _same(b, lone, estimates=True)
    assert a.meta["observer_estimates"] == lone.meta["observer_estimates"] > 0
    info = describe(path)
    assert info.complete
    assert set(info.topics) >= {"/drill/joint_states", "/drill/motor_torque_cmd", "/clock",
                                "/diagnostics", "/drill/bit_estimate"}
    assert set(info.topics) <= {t for t, _ in topics.RIG_TOPICS}       # no namespace in them
    assert info.topics["/drill/joint_states"].count == 801
    assert info.topics["/clock"].count == 801


def test_a_processes_rig_on_its_own_domain_and_namespace_is_the_lone_run(tmp_path):
    """Every node as its own process (simulator, controller, observer, recorder): the
    domain reaches them through ROS_DOMAIN_ID, the namespace through --ros-args -r."""
    from drill_twin.rig.processes import run_processes

    lone = run_inprocess(_config(observer=True))
    path = tmp_path / "p.mcap"
    with reserve_domain_id(1, 101) as other:
        res = run_processes(_config(observer=True, domain_id=other.domain_id,
                                    namespace="/rig_p", record=str(path),
                                    command_timeout_s=10.0))
    _same(res, lone, estimates=True)
    info = describe(path)
    assert info.complete and info.topics["/drill/joint_states"].count == 801
    assert info.topics["/drill/bit_estimate"].count == lone.meta["observer_estimates"]


# --- detection: the CLI, as a user runs it ---
def _rig(*args, record=None):
    cmd = [sys.executable, "-m", "drill_twin.cli.main", "rig", *args]
    if record:
        cmd += ["--record", str(record)]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ))


def _until_progress(proc) -> list:
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if line.startswith("rig [") and "%" in line:
            return seen
    proc.wait(timeout=DEADLINE_S)
    pytest.fail(f"the rig ended before it made progress (rc {proc.returncode}):\n"
                + "".join(seen))


def _finish(proc, seen=()):
    try:
        out, err = proc.communicate(timeout=DEADLINE_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"the rig hung:\n{err[-3000:]}")
    return proc.returncode, out, "".join(seen) + err


def _failure_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.startswith("drill-twin rig: failed:")]
    assert len(lines) == 1, err[-3000:]
    assert "Traceback" not in err, err[-3000:]
    return lines[0]


@pytest.fixture
def stray(env):
    """A node of the test that publishes motor torque commands on the session's domain."""
    from rclpy.node import Node
    from std_msgs.msg import Float64

    from drill_twin.live import topics
    from drill_twin.ros import qos

    def make():
        node = env.add(Node("rig_test_stray", context=env.context))
        pub = node.create_publisher(Float64, topics.MOTOR_TORQUE_CMD, qos.command_qos())
        node.create_timer(0.1, lambda: pub.publish(Float64(data=1000.0)))   # it commands
        return node, pub
    return make


@pytest.mark.parametrize("processes", [False, True], ids=["one_process", "processes"])
def test_a_stray_command_publisher_stops_the_rig_before_it_starts(stray, env, processes):
    node, _pub = stray()
    # long enough (lockstep, ~60 000 steps) that discovery shows the stray node before the
    # end: a rig that finishes before it discovers a writer also never got its messages
    proc = _rig("--duration", "600", "--quiet", *(["--processes"] if processes else []))
    # the test's executor spins so that the stray node stays discoverable and answers
    env.spin_until_or_fail(lambda: proc.poll() is not None, "the rig to stop", DEADLINE_S)
    code, out, err = _finish(proc)
    assert code == 1, err[-3000:]
    line = _failure_line(err)
    assert f"on ROS domain {SESSION_DOMAIN}, namespace /: /drill/motor_torque_cmd has a " \
           "publisher that is not this rig's (node /rig_test_stray)" in line, line
    assert "--domain-id N or --namespace NS" in line
    assert "closed-loop steps" not in out            # no summary of a mixed run


def test_a_stray_command_publisher_that_comes_up_mid_run_stops_it(stray, env):
    proc = _rig("--clock", "realtime", "--duration", "60")
    seen = _until_progress(proc)
    t0 = time.monotonic()
    stray()
    env.spin_until_or_fail(lambda: proc.poll() is not None, "the rig to stop", DEADLINE_S)
    latency_s = time.monotonic() - t0
    code, out, err = _finish(proc, seen)
    assert code == 1, err[-3000:]
    assert "(node /rig_test_stray)" in _failure_line(err)
    assert latency_s < 30.0, latency_s        # far below the 60 s run: it stopped, not ended
    print(f"stray publisher to rig exit: {latency_s:.2f} s")


def test_a_second_rig_on_the_same_domain_and_namespace_stops_both(tmp_path):
    """A realtime rig runs; a lockstep rig starts on the same domain and namespace. The
    running one stops with the message. The second stops too, or, if the first was gone
    before it looked, ran alone, and then its recording is the lone run's bit for bit.
    The second is long enough to be seen (200 s lockstep, about 12 s alone): discovery
    under load took up to about 7 s here, and a 20 s run (1.3 s) came and went unseen by
    either rig in 2 of 14 tries (then neither had a message of the other: nothing mixed)."""
    first = _rig("--clock", "realtime", "--duration", "60")
    seen = _until_progress(first)
    second_mcap = tmp_path / "second.mcap"
    second = _rig("--duration", "200", "--quiet", record=second_mcap)
    code1, _out1, err1 = _finish(first, seen)
    code2, out2, err2 = _finish(second)
    assert code1 == 1, err1[-3000:]
    line = _failure_line(err1)
    assert "another rig or a stray node" in line and "namespace /:" in line, line
    # named by the graph, or (the second rig's writer already gone when the names came) by
    # the count of writers its readers matched
    assert ("drill_simulator" in line or "drill_controller" in line
            or "a reader of this rig matched 2 writers where this rig has 1" in line), line
    if code2 == 1:
        assert "another rig or a stray node" in _failure_line(err2)
        return
    assert code2 == 0, err2[-3000:]
    lone_mcap = tmp_path / "lone.mcap"
    run_inprocess(replace(_config(), duration_s=200.0, record=str(lone_mcap)))
    assert _payloads(second_mcap) == _payloads(lone_mcap)


def test_two_lockstep_rigs_started_together_on_one_domain_never_mix(tmp_path):
    """The issue's case: two lockstep rigs started at once, same domain, no namespace. Each
    stops with the message, or ran alone and is the lone run bit for bit; they overlap (a
    long run), so at least one saw the other."""
    paths = [tmp_path / "one.mcap", tmp_path / "two.mcap"]
    procs = [_rig("--duration", "200", "--quiet", record=p) for p in paths]
    results = [_finish(p) for p in procs]
    stopped = [code == 1 for code, _out, _err in results]
    for code, _out, err in results:
        assert code in (0, 1), err[-3000:]
        if code == 1:
            assert "another rig or a stray node" in _failure_line(err)
    assert any(stopped), "neither rig saw the other"
    if not all(stopped):
        lone_mcap = tmp_path / "lone.mcap"
        run_inprocess(replace(_config(), duration_s=200.0, record=str(lone_mcap)))
        lone = _payloads(lone_mcap)
        for path, gone in zip(paths, stopped):
            if not gone:
                assert _payloads(path) == lone


def _payloads(path) -> dict:
    from drill_twin.recording.reader import Recording

    out = {}
    for msg in Recording(path).messages({"/drill/joint_states", "/drill/motor_torque_cmd"}):
        out.setdefault(msg.topic, []).append(bytes(msg.data))
    return out


def test_without_a_discovery_setting_the_rig_stays_on_this_host():
    env = {k: v for k, v in os.environ.items()
           if k not in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_LOCALHOST_ONLY",
                        "ROS_STATIC_PEERS")}
    proc = subprocess.run([sys.executable, "-m", "drill_twin.cli.main", "rig", "--duration",
                           "0.5", "--quiet", "--processes"], capture_output=True, text=True,
                          env=env, timeout=DEADLINE_S)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (f"drill-twin rig: ROS domain {SESSION_DOMAIN} (ROS_DOMAIN_ID), namespace / (none), "
            "discovery: this host only (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; --network to "
            "open it to the LAN)") in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "drill_twin.cli.main", "rig", "--duration",
                           "0.5", "--quiet", "--network", "--namespace", "/rig_net"],
                          capture_output=True, text=True, env=env, timeout=DEADLINE_S)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "namespace /rig_net, discovery: the network (--network" in proc.stderr


def test_bad_isolation_options_are_one_line_exit_2():
    for args, text in ((["--namespace", "/rig-1"], "--namespace: namespace must be /name"),
                       (["--domain-id", "233"], "--domain-id: domain_id must be in [0, 232]"),
                       (["--domain-id", "-1"], "--domain-id: domain_id must be in [0, 232]")):
        proc = subprocess.run([sys.executable, "-m", "drill_twin.cli.main", "rig", *args],
                              capture_output=True, text=True, timeout=DEADLINE_S)
        assert proc.returncode == 2, proc.stderr
        assert text in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_sigint_still_stops_a_namespaced_rig_cleanly():
    proc = _rig("--clock", "realtime", "--duration", "60", "--namespace", "/rig_sig")
    seen = _until_progress(proc)
    proc.send_signal(signal.SIGINT)
    code, _out, err = _finish(proc, seen)
    assert code == 130, err[-3000:]


def test_replay_into_a_namespace_publishes_under_it(ros, tmp_path):
    """A recording (names without a namespace) replays under --namespace: the states and
    /clock at /rig_r/..., nothing on the contract's own names."""
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64

    from rig_helpers import spin_until_or_fail

    from drill_twin.case import load_case
    from drill_twin.live.isolation import node_arguments
    from drill_twin.physics import simulate
    from drill_twin.recording.export import write_result_mcap
    from drill_twin.ros.nodes.replay_node import ReplayNode

    ctx, ex, nodes = ros
    res = simulate(load_case("case2"), model="distributed", table_torque_nm=9250.0,
                   duration_s=0.5, output_dt_s=0.01)
    path = write_result_mcap(res, tmp_path / "run.mcap")
    deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    got = {"/rig_r/drill/joint_states": [], "/rig_r/clock": [], "/drill/joint_states": [],
           "/clock": []}
    listener = Node("listener", context=ctx)
    nodes.append(listener)
    ex.add_node(listener)
    for topic, cls in (("/rig_r/drill/joint_states", JointState), ("/rig_r/clock", Clock),
                       ("/drill/joint_states", JointState), ("/clock", Clock)):
        listener.create_subscription(cls, topic, got[topic].append, deep)
    listener.create_subscription(Float64, "/rig_r/drill/motor_torque_cmd", lambda _m: None,
                                 deep)
    rp = ReplayNode(path, context=ctx, start_paused=True, rate=10.0,
                    cli_args=node_arguments("/rig_r"))
    nodes.append(rp)
    ex.add_node(rp)
    spin_until_or_fail(ex, rp.matched, what="the listener to match")
    rp.start()
    n = len(res.time_s)
    spin_until_or_fail(ex, lambda: rp.finished and len(got["/rig_r/drill/joint_states"]) == n
                       and len(got["/rig_r/clock"]) == n, what="every message")
    assert got["/drill/joint_states"] == [] and got["/clock"] == []
    np.testing.assert_array_equal([m.velocity[1] for m in got["/rig_r/drill/joint_states"]],
                                  res.bit_speed_rad_s)


def test_a_writer_that_came_and_went_before_the_start_still_stops_the_rig():
    """A stray command publisher matches the rig's readers and is gone before the rig spins
    (the graph shows nothing by the first poll): the matched events of the simulator's
    command reader (the one reader of commands in one process: the monitor takes its
    commands from it) still count it, so the run fails instead of starting with whatever it
    may have queued."""
    import rclpy
    from rclpy.node import Node
    from std_msgs.msg import Float64

    from drill_twin.live import topics
    from drill_twin.rig import RigError
    from drill_twin.ros import qos
    from rig_helpers import spin_until_or_fail
    from drill_twin.ros.spin import make_executor

    def hook(sim, _ctl, _monitor, _executor):
        ctx = rclpy.Context()
        rclpy.init(args=[], context=ctx)
        ex = make_executor("single", ctx)
        try:
            stray = Node("rig_test_passing", context=ctx)
            ex.add_node(stray)
            stray.create_publisher(Float64, topics.MOTOR_TORQUE_CMD, qos.command_qos())
            spin_until_or_fail(ex, lambda: sim.command_sub.get_publisher_count() == 2,
                               what="the stray writer to match the simulator")
            stray.destroy_node()
            spin_until_or_fail(ex, lambda: sim.command_sub.get_publisher_count() == 1,
                               what="the stray writer to be gone")
        finally:
            ex.shutdown()
            rclpy.shutdown(context=ctx)

    with pytest.raises(RigError, match=r"/drill/motor_torque_cmd: a reader of this rig "
                                       r"matched 2 writers where this rig has 1"):
        run_inprocess(replace(_config(), duration_s=2.0), node_hook=hook)


def _passing(hook_body):
    """A node hook that runs ``hook_body(stray node, executor, sim, ctl, monitor)`` on a
    stray node of its own context, then destroys it: a writer that came and went before the
    rig's graph guard was up."""
    import rclpy
    from rclpy.node import Node

    from drill_twin.ros.spin import make_executor

    def hook(sim, ctl, monitor, executor):
        ctx = rclpy.Context()
        rclpy.init(args=[], context=ctx)
        ex = make_executor("single", ctx)
        try:
            stray = Node("rig_test_passing", context=ctx)
            ex.add_node(stray)
            hook_body(stray, ex, executor, sim, ctl, monitor)
            stray.destroy_node()
        finally:
            ex.shutdown()
            rclpy.shutdown(context=ctx)
    return hook


def test_a_stray_set_point_that_reached_the_controller_fails_the_run():
    """A latched set-point of another source reaches the rig's controller (it replaces the
    rig's own in the keep-last-1 queue) and is gone before the guard looks: the readers of
    the set-point witness the second writer, so the run fails, never a success at another
    speed."""
    from std_msgs.msg import Float64

    from drill_twin.rig import RigError
    from drill_twin.ros import qos
    from rig_helpers import spin_until_or_fail

    def body(stray, ex, rig_executor, sim, ctl, _monitor):
        pub = stray.create_publisher(Float64, topics.SPEED_SETPOINT, qos.setpoint_qos())
        pub.publish(Float64(data=9.0))
        spin_until_or_fail(ex, lambda: pub.get_subscription_count() >= 1, what="the match")
        spin_until_or_fail(rig_executor, lambda: ctl.law.setpoint_rad_s == 9.0,
                           what="the stray set-point to reach the controller")

    with pytest.raises(RigError, match=r"/drill/speed_setpoint: a reader of this rig matched 2 "
                                       r"writers where this rig has 1"):
        run_inprocess(replace(_config(), duration_s=1.0), node_hook=_passing(body))


def test_a_stray_command_that_reached_the_simulator_fails_the_run():
    """A command of another source reaches the simulator before the first state, gone before
    the guard looks and missed by the witnesses: what arrived still says so (more commands
    than the rig's controller sent), the run fails."""
    from std_msgs.msg import Float64

    from drill_twin.rig import RigError
    from drill_twin.ros import qos
    from rig_helpers import spin_until_or_fail

    class Blind(dict):                 # a witness that missed the writer's match
        def __setitem__(self, _key, _value):
            pass

    def body(stray, ex, rig_executor, sim, _ctl, monitor):
        monitor.matched_writers = Blind()
        sim.matched_writers = Blind()  # the one reader of commands here (the monitor's tap)
        pub = stray.create_publisher(Float64, topics.MOTOR_TORQUE_CMD, qos.command_qos())
        spin_until_or_fail(ex, lambda: pub.get_subscription_count() >= 1, what="the match")
        pub.publish(Float64(data=2000.0))
        spin_until_or_fail(rig_executor, lambda: sim.gate.received >= 1,
                           what="the stray command to reach the simulator")

    with pytest.raises(RigError, match=r"reached this rig: the simulator received \d+ motor "
                                       r"torque commands where this rig's controller sent"):
        run_inprocess(replace(_config(), duration_s=1.0), node_hook=_passing(body))


def test_a_stray_state_that_reached_the_controller_fails_the_run():
    """A state of another source reaches the rig's controller before the first one of the
    rig, gone before the guard looks and missed by the witnesses. The monitor never sees it
    (it keeps the simulator's own states), but the controller answered one state more than
    the simulator published: the run fails and says so."""
    from sensor_msgs.msg import JointState

    from drill_twin.rig import RigError
    from drill_twin.ros import messages as m
    from drill_twin.ros import qos
    from rig_helpers import spin_until_or_fail

    class Blind(dict):                 # a witness that missed the writer's match
        def __setitem__(self, _key, _value):
            pass

    def body(stray, ex, rig_executor, sim, ctl, monitor):
        for node in (sim, ctl, monitor):
            node.matched_writers = Blind()
        pub = stray.create_publisher(JointState, topics.JOINT_STATES, qos.state_qos())
        spin_until_or_fail(rig_executor, lambda: ctl.state_sub is not None,
                           what="the controller to join the states")
        spin_until_or_fail(ex, lambda: pub.get_subscription_count() >= 1, what="the match")
        msg = JointState(name=["rotary_table", "bit"], position=[0.0, 0.0],
                         velocity=[1.0, 1.0], effort=[0.0, 0.0])
        msg.header.stamp = m.time_msg(-1_000_000_000)     # before the rig's first state
        pub.publish(msg)
        spin_until_or_fail(rig_executor, lambda: ctl.updates >= 1,
                           what="the stray state to reach the controller")

    with pytest.raises(RigError, match=r"reached this rig: the controller answered or refused "
                                       r"(\d+) states where this rig's simulator published"):
        run_inprocess(replace(_config(), duration_s=1.0), node_hook=_passing(body))
