"""The isolation rules without a rig: the guard's conflict rule, namespaces, discovery and the
node processes' environment; then the guard on a real graph (a stray publisher, a second
node of the rig's name, and a reader matched to two writers)."""

import pytest

from drill_twin.live import isolation
from drill_twin.live import topics
from drill_twin.ros.graph_guard import UNKNOWN, conflict

OURS = {("/", "drill_simulator"), ("/", "drill_controller"), ("/", "drill_rig_monitor")}
CMD = "/drill/motor_torque_cmd"


def test_the_rigs_own_publishers_are_no_conflict():
    assert conflict(CMD, [("/", "drill_controller")], OURS, 1) is None
    assert conflict(CMD, [], OURS, 1) is None                       # not up yet
    assert conflict("/clock", [], OURS, 0) is None


def test_a_foreign_node_is_named_even_while_the_count_fits():
    why = conflict(CMD, [("/", "stray")], OURS, 1)
    assert why == ("/drill/motor_torque_cmd has a publisher that is not this rig's (node "
                   "/stray); publishers: /stray")


def test_a_second_node_of_the_rigs_name_is_a_second_rig():
    why = conflict("/drill/joint_states", [("/", "drill_simulator")] * 2, OURS, None)
    assert why.startswith("/drill/joint_states has two publishers from nodes named "
                          "/drill_simulator")


def test_too_many_writers_are_caught_before_their_names_are_known():
    pubs = [("/", "drill_controller"), UNKNOWN]
    assert "2 publishers where this rig has 1" in conflict(CMD, pubs, OURS, 1)
    assert conflict(CMD, [UNKNOWN], OURS, 1) is None                # may be ours: wait
    assert conflict(CMD, pubs, OURS, None) is None                  # no count: names only


def test_the_same_name_in_another_namespace_is_not_ours():
    why = conflict("/clock", [("/", "drill_simulator"), ("/rig2", "drill_simulator")], OURS, 1)
    assert "not this rig's (node /rig2/drill_simulator)" in why


@pytest.mark.parametrize("given, ros", [("", ""), ("/", ""), ("rig1", "/rig1"),
                                        ("/rig1", "/rig1"), ("/a/b_2", "/a/b_2")])
def test_namespaces_are_spelled_as_ros_does(given, ros):
    assert isolation.check_namespace(given) == ros


@pytest.mark.parametrize("bad", ["/1rig", "/rig-1", "/rig/", "//rig", "/a b", "/ä"])
def test_a_namespace_ros_refuses_is_one_line(bad):
    with pytest.raises(ValueError, match="namespace must be /name"):
        isolation.check_namespace(bad)


def test_a_namespace_moves_every_topic_but_clock_which_is_remapped():
    assert [topics.local(t) for t, _ in topics.RIG_TOPICS] == [
        "drill/joint_states", "drill/motor_torque_cmd", "/clock", "diagnostics",
        "drill/bit_estimate", "drill/speed_setpoint", "drill/surface_measurements",
        "drill/downhole_measurements", "drill/motor_torque_cmd_stamped", "drill/axial_states",
        "drill/hoist_speed_cmd"]
    assert isolation.ros_arguments("") == []
    assert isolation.ros_arguments("rig1") == ["-r", "__ns:=/rig1", "-r", "/clock:=/rig1/clock"]


def test_discovery_is_this_host_unless_asked_or_set():
    d = isolation.discovery(False, {})
    assert d.changes == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    assert "this host only" in d.text
    for env in ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, {"ROS_LOCALHOST_ONLY": "0"},
                {"ROS_STATIC_PEERS": "192.168.0.7"}):
        d = isolation.discovery(False, env)
        assert d.changes == {} and "as the environment sets it" in d.text, env
        assert next(iter(env)) in d.text
    d = isolation.discovery(True, {"ROS_LOCALHOST_ONLY": "1"})
    assert d.changes == {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "ROS_LOCALHOST_ONLY": None}
    assert "--network" in d.text


def test_the_node_processes_get_the_domain_and_the_discovery_range():
    env = isolation.environment(7, False, {"PATH": "/bin", "ROS_DOMAIN_ID": "3"})
    assert env == {"PATH": "/bin", "ROS_DOMAIN_ID": "7",
                   "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    env = isolation.environment(None, True, {"ROS_DOMAIN_ID": "3", "ROS_LOCALHOST_ONLY": "1"})
    assert env == {"ROS_DOMAIN_ID": "3", "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    assert isolation.effective_domain(None, {}) == 0
    assert isolation.describe(None, "rig1", False, {"ROS_DOMAIN_ID": "3"}).startswith(
        "ROS domain 3 (ROS_DOMAIN_ID), namespace /rig1, discovery: this host only")


def test_applied_restores_the_environment(monkeypatch):
    import os

    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)
    monkeypatch.setenv("ROS_LOCALHOST_ONLY", "1")
    with isolation.applied(True):
        assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
        assert "ROS_LOCALHOST_ONLY" not in os.environ
    assert "ROS_AUTOMATIC_DISCOVERY_RANGE" not in os.environ
    assert os.environ["ROS_LOCALHOST_ONLY"] == "1"


# --- on a real graph ---
def _guard_rig(env, namespace=""):
    """A rig's command publisher and its guard, in ``namespace``."""
    from rclpy.node import Node
    from std_msgs.msg import Float64

    from drill_twin.ros import qos
    from drill_twin.ros.graph_guard import GraphGuard

    kw = {"cli_args": isolation.node_arguments(namespace)} if namespace else {}
    ctl = env.add(Node("drill_controller", context=env.context, **kw))
    ctl.create_publisher(Float64, topics.local(CMD), qos.command_qos())
    seen = []
    guard = GraphGuard(ctl, [t for t, _ in topics.RIG_TOPICS],
                       {(ctl.get_namespace(), ctl.get_name())}, own_nodes=[ctl],
                       where="the test", on_conflict=seen.append)
    return ctl, guard, seen


def _stray(env, namespace="", name="rig_test_stray", topic=None):
    """A node's command publisher (``topic``: an absolute name instead)."""
    from rclpy.node import Node
    from std_msgs.msg import Float64

    from drill_twin.ros import qos

    node = env.add(Node(name, context=env.context, namespace=namespace or None))
    return node.create_publisher(Float64, topic or topics.local(CMD), qos.command_qos())


def test_the_guard_names_a_stray_command_publisher(env):
    ctl, guard, seen = _guard_rig(env)
    assert guard.expected[CMD] == 1 and guard.expected["/clock"] == 0
    env.spin_until_or_fail(lambda: ctl.count_publishers(CMD) == 1, "own publisher")
    assert guard.check() is None
    _stray(env)
    guard.start(0.01)
    env.spin_until_or_fail(lambda: seen, "the guard to fire")
    assert seen == [guard.conflict]
    assert guard.conflict.startswith("another rig or a stray node on the test: "
                                     "/drill/motor_torque_cmd has a publisher that is not "
                                     "this rig's (node /rig_test_stray)")
    assert "\n" not in guard.conflict


def test_the_guard_sees_a_second_rigs_controller_of_the_same_name(env):
    ctl, guard, _seen = _guard_rig(env)
    _stray(env, name="drill_controller")          # another rig's controller, same namespace
    env.spin_until_or_fail(lambda: guard.check(), "the guard to see two writers")
    assert ("two publishers from nodes named /drill_controller" in guard.conflict
            or "2 publishers where this rig has 1" in guard.conflict), guard.conflict


def test_another_namespace_is_left_alone_and_its_clock_too(env):
    ctl, guard, _seen = _guard_rig(env, "/rig_a")
    assert guard.full[CMD] == "/rig_a/drill/motor_torque_cmd"
    assert guard.full["/clock"] == "/rig_a/clock"
    other = _stray(env, "/rig_b", name="drill_controller")
    clock = _stray(env, "/rig_b", name="drill_simulator", topic="/rig_b/clock")
    env.spin_until_or_fail(lambda: ctl.count_publishers("/rig_b/drill/motor_torque_cmd") == 1
                           and ctl.count_publishers("/rig_b/clock") == 1, "rig_b's publishers")
    assert other.topic_name == "/rig_b/drill/motor_torque_cmd"
    assert clock.topic_name == "/rig_b/clock"
    assert guard.check() is None


def test_a_writer_that_came_and_went_still_stops_the_run(env):
    """A reader of the rig once matched two writers (its matched events count them all):
    the graph shows nothing now, but the run may hold the gone writer's messages."""
    from drill_twin.ros.graph_guard import NAME_WAIT_S

    ctl, guard, seen = _guard_rig(env)
    matched = {CMD: 1}
    guard.witnesses.append(matched)
    env.spin_until_or_fail(lambda: ctl.count_publishers(CMD) == 1, "own publisher")
    assert guard.check() is None
    matched[CMD] = 2
    assert guard.check() is None                 # waits for a name the graph may still give
    assert guard.check(final=True).endswith(
        "/drill/motor_torque_cmd: a reader of this rig matched 2 writers where this rig has 1 "
        "(one of them may be gone); stopped rather than mix its streams (keep rigs apart "
        "with --domain-id N or --namespace NS)")
    assert NAME_WAIT_S <= 1.0 and seen == [guard.conflict]
