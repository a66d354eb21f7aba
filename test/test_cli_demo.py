"""``drill-twin demo`` (what ``make demo`` runs): the case-2 rig records run.mcap, prints a
stick-slip summary, and writes its report. The recording is read back with rosbags."""

import re

import numpy as np

from drill_twin.cli.main import main

RPM_PER_RAD_S = 60.0 / (2.0 * np.pi)


def test_demo_records_the_rig_and_reports_stick_slip(tmp_path, capsys):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "regime:              stick_slip" in printed
    assert "commands: received 6001, rejected 0" in printed

    mcap = out / "run.mcap"
    with AnyReader([mcap], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        conns = [c for c in reader.connections if c.topic == "/drill/joint_states"]
        states = [reader.deserialize(raw, c.msgtype) for c, _t, raw in reader.messages(conns)]
    assert len(states) == 6001                      # t = 0 and one per 10 ms control period
    t = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in states])
    np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-9)
    table = np.array([m.velocity[0] for m in states]) * RPM_PER_RAD_S
    bit = np.array([m.velocity[1] for m in states]) * RPM_PER_RAD_S
    window = t >= 30.0
    mean_rpm = float(re.search(r"mean table speed:\s+([\d.]+) rpm", printed).group(1))
    assert abs(mean_rpm - table[window].mean()) < 0.01
    assert bit[window].min() < 0.5 and bit[window].max() > 2.0 * mean_rpm   # sticks, then slips

    report = out / "report"
    md = (report / "report.md").read_text()
    assert f"| mean rotary-table speed | {mean_rpm:.2f} rpm |" in md
    for png in ("speeds.png", "bit_torque.png", "torque_vs_speed.png", "phase.png"):
        assert (report / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
