"""One trajectory type for simulations and rig runs, and Plant's public kernel hand-over."""

import importlib
from array import array
from dataclasses import FrozenInstanceError, dataclass
from types import SimpleNamespace

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.physics import Plant, SimResult, simulate
from drill_twin.physics.models import distributed as dl
from drill_twin.physics.models import lumped as lm
from drill_twin.physics.models.contract import IX_STUCK, IX_TH_B, IX_TH_RT, IX_W_B, IX_W_RT, StateLayout
from drill_twin.physics.dispatch import plant_steps
from drill_twin.physics.result import COLUMNS
from drill_twin.rig.config import RigConfig, RigResult
from drill_twin.trajectory import CSV_COLUMNS, Trajectory, signal_field

MODELS = ("lumped", "distributed")
STATE_SIGNALS = ("time_s", "table_speed_rad_s", "bit_speed_rad_s", "bit_torque_nm",
                 "surface_torque_nm", "table_angle_rad", "bit_angle_rad")


@pytest.fixture(scope="module")
def sim():
    return simulate(load_case("case2"), model="distributed", table_torque_nm=9250.0,
                    duration_s=12.0, output_dt_s=0.01)


def _rig_result(sim, n_commands=None):
    """A RigResult from a stand-in monitor (the arrays a live monitor collects)."""
    values = np.column_stack([sim.table_angle_rad, sim.bit_angle_rad, sim.table_speed_rad_s,
                              sim.bit_speed_rad_s, sim.surface_torque_nm, sim.bit_torque_nm])
    commands = sim.table_torque_nm[:n_commands] / load_case("case2").gear_ratio
    monitor = SimpleNamespace(values=array("d", values.ravel()),
                              stamps_ns=array("q", np.round(sim.time_s * 1e9).astype(np.int64)),
                              commands_nm=array("d", commands),
                              axial_stamps_ns=array("q"), axial_values=array("d"))
    cfg = RigConfig(case="case2", controller="open_loop", duration_s=12.0)
    return RigResult.from_monitor(cfg, monitor, wall_time_s=2.0, counts={"received": 5})


def test_sim_result_fields_are_explicit(sim):
    """dir(res) shows the columns: they are fields, not __getattr__ lookups."""
    assert set(COLUMNS) <= set(dir(sim))
    assert sim.signals == STATE_SIGNALS + ("table_torque_nm",)
    assert set(SimResult.signal_specs()) == set(COLUMNS)
    assert SimResult.signal_specs()["bit_speed_rad_s"].unit == "rad/s"
    assert np.array_equal(sim.data, np.column_stack([getattr(sim, c) for c in COLUMNS]))
    assert len(sim) == 1201 and sim.nbytes == sim.data.nbytes


def test_sim_and_rig_results_share_one_trajectory_type(sim):
    rig = _rig_result(sim)
    assert isinstance(sim, Trajectory) and isinstance(rig, Trajectory)
    assert rig.signals == STATE_SIGNALS                 # the rig sees no held table torque
    assert np.abs(rig.time_s - sim.time_s).max() < 1e-12      # stamps in whole ns
    for name in STATE_SIGNALS[1:]:
        assert np.array_equal(getattr(rig, name), getattr(sim, name)), name
    np.testing.assert_equal(rig.summary().to_dict(),                # NaN period == NaN
                            sim.with_signals(time_s=rig.time_s).summary().to_dict())
    assert rig.steps == 1200 and rig.counts == {"received": 5}
    assert rig.title().startswith("rig: case2, distributed model, open_loop")
    assert rig.lines()[0] == rig.title() + ", one process"


def test_rig_commands_are_not_a_signal_on_the_time_axis(sim):
    rig = _rig_result(sim, n_commands=7)               # realtime: any number of commands
    assert rig.motor_torque_cmd_nm.shape == (7,) and "motor_torque_cmd_nm" not in rig.signals


def test_both_results_write_the_same_csv(sim, tmp_path):
    rig = _rig_result(sim)
    a = sim.with_signals(time_s=rig.time_s).to_csv(tmp_path / "sim.csv").read_text()
    b = rig.to_csv(tmp_path / "rig.csv").read_text()
    assert a == b and a.splitlines()[0] == ",".join(CSV_COLUMNS)


def test_both_results_plot(sim, tmp_path):
    import matplotlib.pyplot as plt

    for res, name in ((sim, "sim.png"), (_rig_result(sim), "rig.png")):
        fig = res.plot(tmp_path / name)
        assert (tmp_path / name).stat().st_size > 0 and fig._suptitle.get_text() == res.title()
        plt.close(fig)
    assert sim.title() == "case2_2000m, distributed model, T_rt = 9250 N m, dt = 0.001 s"


def test_results_are_frozen(sim):
    with pytest.raises(FrozenInstanceError):
        sim.bit_speed_rad_s = np.zeros(len(sim))


def test_signals_must_share_the_time_axis(sim):
    with pytest.raises(ValueError, match="bit_torque_nm has 3 samples"):
        sim.with_signals(bit_torque_nm=np.zeros(3))
    with pytest.raises(ValueError, match="1-D"):
        sim.with_signals(bit_torque_nm=np.zeros((len(sim), 2)))
    with pytest.raises(ValueError, match="signal table_speed_rad_s is required"):
        sim.with_signals(table_speed_rad_s=None)
    with pytest.raises(ValueError, match="declares no signal sensed_speed_rad_s"):
        sim.with_signals(sensed_speed_rad_s=np.zeros(len(sim)))
    with pytest.raises(ValueError, match="no signal 'table_torque_nm' in this RigResult"):
        _rig_result(sim).signal("table_torque_nm")


@dataclass(frozen=True, kw_only=True, eq=False)
class _Observed(Trajectory):
    """A later result type: one more optional signal, declared as the real ones are."""

    bit_speed_estimate_rad_s: np.ndarray | None = signal_field("rad/s", "bit speed estimate",
                                                               optional=True)


def test_a_new_optional_signal_breaks_no_caller(sim, tmp_path):
    states = {name: getattr(sim, name) for name in STATE_SIGNALS}
    plain = _Observed(**states)                         # a caller that knows nothing of it
    assert plain.bit_speed_estimate_rad_s is None and plain.signals == STATE_SIGNALS
    np.testing.assert_equal(plain.summary().to_dict(), sim.summary().to_dict())
    seen = plain.with_signals(bit_speed_estimate_rad_s=0.5 * sim.bit_speed_rad_s)
    assert seen.signals[-1] == "bit_speed_estimate_rad_s"
    path = seen.to_csv(tmp_path / "o.csv", columns=("time_s", "bit_speed_estimate_rad_s"))
    assert path.read_text().splitlines()[0] == "time_s,bit_speed_estimate_rad_s"
    assert plain.bit_speed_estimate_rad_s is None       # with_signals made a copy


# --- Plant: layout, kernel hand-over, step accounting --------------------------------------

def test_each_model_exposes_its_own_state_layout():
    """The models keep the same quantities at different positions; Plant reads the right ones."""
    assert lm.LAYOUT != dl.LAYOUT
    for model, layout in (("lumped", lm.LAYOUT), ("distributed", dl.LAYOUT)):
        plant = Plant(load_case("case2"), model, 1e-3)
        assert plant.layout == layout
        plant.state[:] = np.arange(plant.state.size) + 10.0
        assert plant.table_speed_rad_s == 10.0 + layout.table_speed_rad_s
        assert plant.bit_speed_rad_s == 10.0 + layout.bit_speed_rad_s
        assert plant.table_angle_rad == 10.0 + layout.table_angle_rad
        assert plant.bit_angle_rad == 10.0 + layout.bit_angle_rad
        assert np.array_equal(layout.as_array(), list(layout))


def test_layout_indices_name_the_layout_fields():
    """Compiled code reads ``idx[IX_*]``: the constants must follow the field order."""
    ix = {"table_speed_rad_s": IX_W_RT, "bit_speed_rad_s": IX_W_B, "table_angle_rad": IX_TH_RT,
          "bit_angle_rad": IX_TH_B, "bit_stuck": IX_STUCK}
    assert [ix[f] for f in StateLayout._fields[:len(ix)]] == list(range(len(ix)))


@pytest.mark.parametrize("model", MODELS)
def test_kernel_args_and_count_steps_drive_the_plant_from_outside(model):
    """A compiled loop on kernel_args() advances the plant itself; count_steps keeps its clock."""
    case = load_case("case2")
    inside, outside = Plant(case, model, 1e-3), Plant(case, model, 1e-3)
    inside.step(9250.0, 1500)
    args = outside.kernel_args()
    assert args.state is outside.state and args.history is outside.history
    plant_steps(*args, np.array([9250.0]), outside.dt_s, 1500)
    outside.count_steps(1500)
    assert outside.steps == inside.steps == 1500 and outside.time_s == inside.time_s
    assert np.array_equal(outside.state, inside.state)
    assert outside.torques_nm() == inside.torques_nm()


def test_steps_are_counted_not_written():
    plant = Plant(load_case("case2"), "lumped", 1e-3)
    with pytest.raises(AttributeError):
        plant.steps = 10
    for bad in (-1, 2.5):
        with pytest.raises(ValueError, match="n_steps"):
            plant.count_steps(bad)
    assert plant.steps == 0


def test_simulate_leaves_its_plant_counted(monkeypatch):
    """simulate() accounts for its steps through count_steps (no private writes)."""
    sim_module = importlib.import_module("drill_twin.physics.simulate")

    made = []

    class Recording(Plant):
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            made.append(self)

    monkeypatch.setattr(sim_module, "Plant", Recording)
    monkeypatch.setattr(sim_module, "CHUNK_STEPS", 700)
    simulate(load_case("case2"), model="lumped", table_torque_nm=9250.0, duration_s=2.0)
    assert made[0].steps == 2000 and made[0].time_s == pytest.approx(2.0)


@pytest.mark.parametrize("model", MODELS)
def test_plant_copy_is_independent(model):
    plant = Plant(load_case("case2"), model, 1e-3)
    plant.step(9250.0, 3000)
    twin = plant.copy()
    assert twin.steps == plant.steps and np.array_equal(twin.state, plant.state)
    twin.step(9250.0, 100)
    assert twin.steps == plant.steps + 100 and plant.steps == 3000
    plant.step(9250.0, 100)
    assert np.array_equal(twin.state, plant.state) and np.array_equal(twin.history,
                                                                      plant.history)
