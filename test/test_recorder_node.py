"""RecorderNode in-process: what is published is what rosbags reads back from the file."""

import time

import numpy as np
import pytest
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from drill_twin.recording.output import OutputPathError
from drill_twin.recording.reader import describe, iter_messages
from rig_helpers import spin_until_or_fail

from drill_twin.ros import qos as rig_qos
from drill_twin.ros.nodes.recorder_node import DEFAULT_TOPICS, RecorderNode

N = 300




def _read_back(path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([path], default_typestore=get_typestore(Stores.EMPTY)) as r:
        types = {c.topic: (c.msgtype, c.msgcount) for c in r.connections}
        msgs = {}
        for c, log_ns, raw in r.messages():
            msgs.setdefault(c.topic, []).append((log_ns, r.deserialize(raw, c.msgtype)))
    return types, msgs


def test_recorded_topics_types_counts_and_values_match_what_was_published(ros, tmp_path):
    ctx, ex, nodes = ros
    rec = RecorderNode(context=ctx, output_path=tmp_path / "run.mcap")
    pub_node = Node("test_rig", context=ctx)
    nodes += [pub_node, rec]
    ex.add_node(rec)
    ex.add_node(pub_node)
    js = pub_node.create_publisher(JointState, "/drill/joint_states", rig_qos.state_qos())
    # deep reliable histories: a burst from this test must not outrun DDS resends
    cmd = pub_node.create_publisher(Float64, "/drill/motor_torque_cmd", rig_qos.state_qos())
    clk = pub_node.create_publisher(Clock, "/clock", rig_qos.state_qos())
    spin_until_or_fail(ex, lambda: all(p.get_subscription_count() for p in (js, cmd, clk)),
               what="the recorder to match")
    t_before = time.time_ns()
    rng = np.random.default_rng(1)
    sent = rng.normal(size=(N, 4))
    for i in range(N):
        stamp_ns = 1_000_000 * i + 7
        m = JointState(name=["rotary_table", "bit"], position=[i * 0.1, -i * 0.1],
                       velocity=list(sent[i, :2]), effort=list(sent[i, 2:]))
        m.header.stamp.sec, m.header.stamp.nanosec = divmod(stamp_ns, 10**9)
        c = Clock()
        c.clock = m.header.stamp
        clk.publish(c)
        js.publish(m)
        cmd.publish(Float64(data=float(i)))
        ex.spin_once(timeout_sec=0)
    spin_until_or_fail(ex, lambda: rec.counts.total_received == 3 * N, what="all messages")
    counts = rec.close()
    assert counts.written == {**{t: 0 for t in DEFAULT_TOPICS},    # the rig's topics
                              "/drill/joint_states": N, "/drill/motor_torque_cmd": N,
                              "/clock": N}
    assert counts.received == counts.written
    types, msgs = _read_back(rec.writer.path)
    assert types == {"/drill/joint_states": ("sensor_msgs/msg/JointState", N),
                     "/drill/motor_torque_cmd": ("std_msgs/msg/Float64", N),
                     "/clock": ("rosgraph_msgs/msg/Clock", N)}
    got = [m for _, m in msgs["/drill/joint_states"]]
    np.testing.assert_array_equal([m.velocity for m in got], sent[:, :2])
    np.testing.assert_array_equal([m.effort for m in got], sent[:, 2:])
    assert [m.data for _, m in msgs["/drill/motor_torque_cmd"]] == [float(i) for i in range(N)]
    logs = [t for t, _ in msgs["/drill/joint_states"]]
    assert t_before <= logs[0] and np.all(np.diff(logs) >= 0) and logs[-1] <= time.time_ns()
    pubs = {m.topic: [] for m in iter_messages(rec.writer.path)}
    for m in iter_messages(rec.writer.path):
        pubs[m.topic].append((m.log_time_ns, m.publish_time_ns))
    assert [p for _, p in pubs["/drill/joint_states"]] == [10**6 * i + 7 for i in range(N)]
    assert [p for _, p in pubs["/clock"]] == [10**6 * i + 7 for i in range(N)]
    assert all(lg == p for lg, p in pubs["/drill/motor_torque_cmd"])   # no stamp: receive time
    info = describe(rec.writer.path)
    assert info.complete and info.compression == {"zstd"}
    assert info.topics["/drill/joint_states"].qos[0]["reliability"] == "reliable"


def test_unknown_topic_type_is_discovered_and_best_effort_publishers_are_followed(ros, tmp_path):
    ctx, ex, nodes = ros
    rec = RecorderNode(context=ctx, output_path=tmp_path / "run.mcap",
                       topics=["/drill/controller/diagnostics", "/drill/motor_torque_cmd"])
    pub_node = Node("test_pubs", context=ctx)
    nodes += [pub_node, rec]
    ex.add_node(rec)
    ex.add_node(pub_node)
    diag = pub_node.create_publisher(String, "/drill/controller/diagnostics", 10)
    best = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    cmd = pub_node.create_publisher(Float64, "/drill/motor_torque_cmd", best)
    i = 0

    def publish_and_check():
        nonlocal i
        i += 1
        diag.publish(String(data=f"d{i}"))
        cmd.publish(Float64(data=float(i)))
        r = rec.counts.received
        return r["/drill/controller/diagnostics"] >= 5 and r["/drill/motor_torque_cmd"] >= 5

    spin_until_or_fail(ex, publish_and_check, what="discovery of the type and of the best-effort offer")
    counts = rec.close()
    assert counts.written == counts.received
    types, msgs = _read_back(rec.writer.path)
    assert types["/drill/controller/diagnostics"][0] == "std_msgs/msg/String"
    got = [m.data for _, m in msgs["/drill/controller/diagnostics"]]
    assert got == [f"d{k}" for k in range(int(got[0][1:]), int(got[0][1:]) + len(got))]
    qos = describe(rec.writer.path).topics["/drill/motor_torque_cmd"].qos
    assert [q["reliability"] for q in qos] == ["best_effort"]


def test_an_existing_output_fails_at_start_and_leaves_the_context_usable(ros, tmp_path):
    ctx, ex, nodes = ros
    taken = tmp_path / "run.mcap"
    taken.write_bytes(b"an earlier run")
    with pytest.raises(OutputPathError, match="exists"):
        RecorderNode(context=ctx, output_path=taken)
    assert taken.read_bytes() == b"an earlier run"
    rec = RecorderNode(context=ctx, output_path=taken, overwrite=True)
    nodes.append(rec)
    assert rec.get_name() == "drill_recorder"
    rec.close()
    assert describe(taken).complete


def test_sigint_is_ignored_from_the_moment_the_spin_ends(tmp_path, monkeypatch, capsys):
    """A node's clean-up (the recording finished, the node destroyed) must find Ctrl-C
    ignored from its first line: the spin's StopSignals used to give SIGINT back its own
    handler, and a Ctrl-C pressed again in the instant before the clean-up ignored it raised
    a KeyboardInterrupt there (test_recorder_process.py's repeated Ctrl-C caught it once in
    a ten-run series). After run_node the caller's handler is back."""
    import signal

    from drill_twin.recording.writer import RecordingWriter
    from drill_twin.ros import spin
    from drill_twin.ros.nodes import recorder_node

    def failing_tick(self, now_s=None):
        self.failed = "injected: the recorder stops by itself"

    seen = []

    class Watched(spin.StopSignals):
        def __exit__(self, *exc):
            super().__exit__(*exc)
            seen.append(signal.getsignal(signal.SIGINT))

    monkeypatch.setattr(RecordingWriter, "tick", failing_tick)
    monkeypatch.setattr(spin, "StopSignals", Watched)
    before = signal.getsignal(signal.SIGINT)
    recorder_node.main(["recorder_node", "--output", str(tmp_path / "run.mcap")])
    capsys.readouterr()
    assert seen == [signal.SIG_IGN]
    assert signal.getsignal(signal.SIGINT) is before


def test_recorder_script_runs_through_run_node(tmp_path, monkeypatch, capsys):
    """``recorder_node.main`` in this process (pytest's stderr has no file descriptor, which
    the EventsExecutor needs: run_node hands it the real one), its writer failing after the
    start: it stops by itself, finishes the file, prints the counts and the error, exits 1,
    and leaves the SIGINT/SIGTERM handlers as it found them."""
    import signal

    from drill_twin.recording.writer import RecordingWriter
    from drill_twin.ros.nodes import recorder_node

    def failing_tick(self, now_s=None):
        self.failed = f"write to {self.path} failed (injected); recording stopped"

    monkeypatch.setattr(RecordingWriter, "tick", failing_tick)
    handlers = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    path = tmp_path / "run.mcap"
    code = recorder_node.main(["recorder_node", "--output", str(path), "--executor", "events"])
    out, err = capsys.readouterr()
    assert code == 1
    assert "total: received 0, written 0" in out
    assert f"recorder_node: error: write to {path} failed (injected)" in err
    assert {sig: signal.getsignal(sig) for sig in handlers} == handlers
    assert describe(path).intact_bytes > 0
