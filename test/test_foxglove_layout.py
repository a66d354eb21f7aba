"""docs/foxglove/drill_twin.json is a Foxglove layout file (the app's export/import format:
``configById`` panels, a ``layout`` mosaic of their ids, ``globalVariables``, ``userNodes``,
``playbackConfig``) whose panels show what the README promises, on message paths that exist
in the rig's messages and mean what their labels say."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from drill_twin.live import topics
from drill_twin.recording import cdr, msgdefs

LAYOUT = Path(__file__).resolve().parents[1] / "docs" / "foxglove" / "drill_twin.json"
PANEL_TYPES = {"Plot", "DiagnosticSummary", "DiagnosticStatusPanel"}
PATH = re.compile(r"^(/[\w/]+)\.(\w+)\[(\d+)\]$")
TORQUE_ON_BIT = 1       # topic contract: effort = [pipe torque at the surface, torque on bit]


@pytest.fixture(scope="module")
def layout() -> dict:
    return json.loads(LAYOUT.read_text(encoding="utf-8"))


def _leaves(node):
    if isinstance(node, str):
        return [node]
    assert set(node) >= {"first", "second", "direction"} and node["direction"] in ("row",
                                                                                  "column")
    assert 0 < node.get("splitPercentage", 50) < 100
    return _leaves(node["first"]) + _leaves(node["second"])


def _plots(layout) -> dict:
    return {k: v for k, v in layout["configById"].items() if k.startswith("Plot!")}


def test_the_file_has_the_layout_format(layout):
    assert set(layout) == {"configById", "layout", "globalVariables", "userNodes",
                           "playbackConfig"}
    leaves = _leaves(layout["layout"])
    assert sorted(leaves) == sorted(layout["configById"]) and len(set(leaves)) == len(leaves)
    assert {k.split("!")[0] for k in layout["configById"]} == PANEL_TYPES


def _field(path: str):
    """(topic, field, index) of a message path, checked against the type's definition."""
    match = PATH.match(path)
    assert match, path
    topic, field, index = match.group(1), match.group(2), int(match.group(3))
    type_name = dict(topics.RIG_TOPICS)[topic]
    assert f"float64[] {field}" in msgdefs.msg_text(type_name), (type_name, field)
    return topic, field, index


def test_plots_show_the_speeds_the_torque_on_bit_and_the_phase_plot(layout):
    plots = _plots(layout)
    series = {k: [_field(p["value"]) for p in cfg["paths"]] for k, cfg in plots.items()}
    table, bit = topics.JOINT_NAMES.index("rotary_table"), topics.JOINT_NAMES.index("bit")
    tob = TORQUE_ON_BIT
    js = topics.JOINT_STATES
    assert (js, "velocity", table) in series["Plot!speeds"]
    assert (js, "velocity", bit) in series["Plot!speeds"]
    assert (js, "effort", tob) in series["Plot!bit_torque"]
    # the observer's estimate over the truth: stamped with the time it refers to, so a
    # headerStamp plot puts it on the true bit's time axis
    assert (topics.BIT_ESTIMATE, "velocity", 0) in series["Plot!speeds"]
    assert (topics.BIT_ESTIMATE, "effort", 0) in series["Plot!bit_torque"]
    # what the surface sensors read, over the truth (a scenario's noise, rate and latency)
    assert (topics.SURFACE_MEASUREMENTS, "velocity", 0) in series["Plot!speeds"]
    assert (topics.SURFACE_MEASUREMENTS, "effort", 0) in series["Plot!bit_torque"]
    phase = plots["Plot!torque_vs_speed"]
    assert phase["xAxisVal"] == "custom"
    assert _field(phase["xAxisPath"]["value"]) == (js, "velocity", bit)
    assert series["Plot!torque_vs_speed"] == [(js, "effort", tob)]
    for cfg in plots.values():          # units in every label and title
        assert all(re.search(r"\[(rad/s|N m|N|m/s)\]", p["label"]) for p in cfg["paths"])
        assert re.search(r"\[(rad/s|N m|N|m/s)\]", cfg["foxglovePanelTitle"])
        assert all(p["timestampMethod"] == "headerStamp" for p in cfg["paths"])


def test_the_paths_read_the_right_numbers_from_a_real_message(layout):
    """Each plotted path, applied to a JointState the simulator's way (decoded by rosbags),
    gives the value its label names."""
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg

    type_name = "sensor_msgs/msg/JointState"
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(msgdefs.full_definition(type_name), type_name))
    truth = {"table speed": 1.5, "bit speed": 3.25, "pipe torque at the surface": 9000.0,
             "torque on bit": 7123.0, "estimated bit speed": 3.5,
             "estimated torque on bit": 7000.0, "measured table speed": 1.625,
             "measured surface torque": 9050.0, "weight on bit": 103680.0,
             "hook load": 1.6e6, "block speed": 0.0083, "bit axial velocity": 0.0091}
    payload = cdr.encode_joint_states(
        np.array([5]), topics.JOINT_NAMES, np.array([[0.1, 0.2]]),
        np.array([[truth["table speed"], truth["bit speed"]]]),
        np.array([[truth["pipe torque at the surface"], truth["torque on bit"]]]))[0]
    estimate = cdr.encode_joint_states(         # the observer's way: one joint, no position
        np.array([5]), topics.ESTIMATE_JOINTS, np.empty((1, 0)),
        np.array([[truth["estimated bit speed"]]]),
        np.array([[truth["estimated torque on bit"]]]))[0]
    from drill_twin.ros.messages import MeasurementBytes      # the simulator's own bytes

    measured = MeasurementBytes().pack(5, truth["measured table speed"],
                                       truth["measured surface torque"])
    from drill_twin.ros.messages import JointStateBytes

    axial = JointStateBytes(topics.AXIAL_JOINTS).pack(     # the simulator's axial state
        5, -0.1, 0.2, truth["block speed"], truth["bit axial velocity"], truth["hook load"],
        truth["weight on bit"])
    msgs = {topics.AXIAL_STATES: store.deserialize_cdr(axial, type_name),
            topics.JOINT_STATES: store.deserialize_cdr(bytes(payload), type_name),
            topics.BIT_ESTIMATE: store.deserialize_cdr(bytes(estimate), type_name),
            topics.SURFACE_MEASUREMENTS: store.deserialize_cdr(measured, type_name)}
    for cfg in _plots(layout).values():
        for p in cfg["paths"]:
            topic, field, index = _field(p["value"])
            name = max((k for k in truth if p["label"].startswith(k)), key=len)
            assert getattr(msgs[topic], field)[index] == truth[name], p["label"]


def test_the_axial_panel_shows_wob_hook_load_and_the_axial_speeds(layout):
    plots = _plots(layout)
    ax = topics.AXIAL_STATES
    hook, bit = topics.AXIAL_JOINTS.index("hook"), topics.AXIAL_JOINTS.index("bit")
    forces = [_field(p["value"]) for p in plots["Plot!axial_forces"]["paths"]]
    speeds = [_field(p["value"]) for p in plots["Plot!axial_speeds"]["paths"]]
    assert forces == [(ax, "effort", bit), (ax, "effort", hook)]
    assert speeds == [(ax, "velocity", hook), (ax, "velocity", bit)]


def test_diagnostics_panels_follow_the_simulators_status(layout):
    from drill_twin.ros.messages import diagnostics_msg

    cfg = layout["configById"]
    assert cfg["DiagnosticSummary!rig"]["topicToRender"] == topics.DIAGNOSTICS
    detail = cfg["DiagnosticStatusPanel!rig"]
    status = diagnostics_msg(0, f"{topics.SIMULATOR_NODE}: commands", False, "ok", {}).status[0]
    assert detail["topicToRender"] == topics.DIAGNOSTICS
    assert (detail["selectedHardwareId"], detail["selectedName"]) == (status.hardware_id,
                                                                        status.name)
