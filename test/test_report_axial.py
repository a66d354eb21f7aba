"""``drill-twin report`` of the axial string: the axial figure and metrics from a recording
with /drill/axial_states (written here by rosbags, another writer) and from an offline
run's CSV (with the depth of cut); none for a run without axial dynamics."""

import numpy as np
import pytest

from drill_twin.cli.main import main
from drill_twin.physics import simulate
from drill_twin.report.axial import axial_rows
from drill_twin.report.run_report import write_report


def _png_ok(path):
    return path.is_file() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def axial_run():
    return simulate("case5_axial_torsional_2000m", model="lumped_axial", table_torque_nm=9000.0,
                    duration_s=30.0, output_dt_s=0.01)


def test_an_offline_csv_gets_the_axial_figure_and_metrics(axial_run, tmp_path):
    csv_path = axial_run.to_csv(tmp_path / "run.csv")
    assert main(["report", str(csv_path), "--out", str(tmp_path / "rep")]) == 0
    text = (tmp_path / "rep" / "report.md").read_text()
    assert _png_ok(tmp_path / "rep" / "axial.png") and "![" in text and "axial.png" in text
    sel = axial_run.time_s >= 15.0
    rop = 3600 * axial_run.extras["bit_axial_velocity_m_s"][sel].mean()
    d = 1e3 * axial_run.extras["depth_of_cut_m"][sel].mean()
    assert f"| mean rate of penetration (bit axial velocity) | {rop:.2f} m/h |" in text
    assert "| depth of cut per revolution mean" in text and f"{d:.3f} mm (" in text
    assert rop > 1.0            # the run drills (else the figures show little)


def test_a_csv_without_axial_columns_has_no_axial_section(tmp_path):
    res = simulate("case2", model="lumped", table_torque_nm=9250.0, duration_s=20.0,
                   output_dt_s=0.01)
    assert main(["report", str(res.to_csv(tmp_path / "run.csv")), "--out",
                 str(tmp_path / "rep")]) == 0
    text = (tmp_path / "rep" / "report.md").read_text()
    assert "Axial" not in text and not (tmp_path / "rep" / "axial.png").exists()
    assert "| regime |" in text and _png_ok(tmp_path / "rep" / "speeds.png")


def test_a_recording_with_axial_states_gets_the_axial_section(axial_run, tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    JointState, Header, Time = (store.types[t] for t in (
        "sensor_msgs/msg/JointState", "std_msgs/msg/Header", "builtin_interfaces/msg/Time"))
    res, e = axial_run, axial_run.extras
    hoist = np.full(len(res), 30.0 / 3600)
    with Writer(tmp_path / "bag", version=9, storage_plugin=StoragePlugin.MCAP) as w:
        axial = w.add_connection("/drill/axial_states", JointState.__msgtype__, typestore=store)
        joints = w.add_connection("/drill/joint_states", JointState.__msgtype__,
                                  typestore=store)
        for i, ti in enumerate(res.time_s):
            ns = int(round(ti * 1e9))
            head = Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="")
            w.write(axial, ns, store.serialize_cdr(JointState(
                header=head, name=["hook", "bit"], position=np.array([0.0, 0.0]),
                velocity=np.array([hoist[i], e["bit_axial_velocity_m_s"][i]]),
                effort=np.array([e["hook_load_n"][i], e["weight_on_bit_n"][i]])),
                JointState.__msgtype__))
            w.write(joints, ns, store.serialize_cdr(JointState(
                header=head, name=["rotary_table", "bit"],
                position=np.array([res.table_angle_rad[i], res.bit_angle_rad[i]]),
                velocity=np.array([res.table_speed_rad_s[i], res.bit_speed_rad_s[i]]),
                effort=np.array([res.surface_torque_nm[i], res.bit_torque_nm[i]])),
                JointState.__msgtype__))
    (mcap,) = (tmp_path / "bag").glob("*.mcap")
    md = write_report(mcap, tmp_path / "rep")
    text = md.read_text()
    assert "## Axial metrics" in text and _png_ok(md.parent / "axial.png")
    no_cut = {k: v for k, v in res.extras.items() if k != "depth_of_cut_m"}
    for name, value in axial_rows({"time_s": res.time_s, **no_cut}, (15.0, 30.0)):
        assert f"| {name} | {value} |" in text
    assert "depth of cut" not in text          # no topic carries it
