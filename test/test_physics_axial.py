"""The lumped axial-torsional model and the rgd bit-rock law (docs/model.md, Axial-torsional
lumped model): axial side off = the lumped model bit for bit; steady drilling against its
closed form; a run from rest stays physical (the bit drills, WOB follows the law)."""

import math

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.physics import Plant, simulate
from drill_twin.physics.laws import rgd
from drill_twin.physics.models import lumped_axial

CASE5 = "case5_axial_torsional_2000m"


def test_axial_dynamics_off_is_the_lumped_model_bit_for_bit():
    case = load_case("case2")
    a = simulate(case, model="lumped", table_torque_nm=9250.0, duration_s=8.0)
    b = simulate(case, model="lumped_axial", table_torque_nm=9250.0, duration_s=8.0)
    for col in ("table_speed_rad_s", "bit_speed_rad_s", "bit_torque_nm", "surface_torque_nm",
                "bit_angle_rad"):
        assert np.array_equal(getattr(a, col), getattr(b, col)), col


def _closed_form(case, speed, v0):
    """Steady drilling at table speed ``speed`` and block speed ``v0``, from the law alone:
    d = 2 pi V / Omega per revolution, W = a zeta eps d + a sigma l,
    T = a^2 eps d / 2 + a mu gamma (a sigma l) / 2."""
    a, eps, zeta = case.bit_radius_m, case.rgd_intrinsic_specific_energy_pa, case.rgd_force_ratio
    d = 2.0 * math.pi * v0 / speed
    wf = a * case.rgd_contact_strength_pa * case.rgd_wear_flat_length_m
    wob = a * zeta * eps * d + wf
    tob = 0.5 * a * a * eps * d + 0.5 * a * case.rgd_contact_friction_coefficient \
        * case.rgd_bit_constant * wf
    return d, wob, tob


@pytest.mark.parametrize("rpm", [60.0, 120.0])
def test_steady_drilling_is_the_closed_form_and_the_step_keeps_it(rpm):
    case = load_case(CASE5)
    speed = rpm * math.pi / 30.0
    v0 = case.block_speed_m_s
    d, wob, tob = _closed_form(case, speed, v0)
    assert d == pytest.approx(2.0 * math.pi * 30.0 / 3600.0 / speed, rel=1e-12)
    plant = Plant(case, "lumped_axial", 1e-3, drive="table_speed")
    plant.start_steady(speed, tob + case.bha_damping_nm_s_rad * speed)
    # 2 s: 8 (60 rpm) or 16 blade passages. Not longer: steady drilling of case 5 is linearly
    # unstable (the regenerative axial mode of the delay), round-off grows ~1e3x per 2.5 s
    plant.step_table_speed(speed, 2000)
    out = plant.extra_outputs()
    ax = lumped_axial.axial_constants(case)
    assert plant.bit_speed_rad_s == pytest.approx(speed, rel=1e-9)
    assert out["bit_axial_velocity_m_s"] == pytest.approx(v0, rel=1e-9)
    assert out["depth_of_cut_m"] == pytest.approx(d, rel=1e-9)
    assert out["weight_on_bit_n"] == pytest.approx(wob, rel=1e-9)
    assert out["hook_load_n"] == pytest.approx(
        ax["buoyed_weight_n"] - ax["damping_n_s_m"] * v0 - wob, rel=1e-9)
    assert plant.torques_nm()[1] == pytest.approx(tob, rel=1e-9)
    assert rgd.torque_on_bit_nm(case, d, rgd.contact_limit_n(case)) == pytest.approx(tob)


def test_from_rest_the_bit_tags_bottom_and_drills_as_far_as_the_block_and_the_stretch():
    """Lowered at 30 m/h onto the rock at 60 rpm (table speed held): the bit's penetration
    over the last 30 s is the block's travel plus the change of the springs' stretch (hook
    load / K_a), and WOB stays within what the law can give (finite, never negative)."""
    case = load_case(CASE5)
    speed = 2.0 * math.pi
    plant = Plant(case, "lumped_axial", 1e-3, drive="table_speed")
    k_a = lumped_axial.axial_constants(case)["stiffness_n_m"]
    wobs, depth, hook = [], [], []
    for k in range(60000):
        plant.step_table_speed(min(speed, speed * k / 5000.0))
        if k % 50 == 49:
            out = plant.extra_outputs()
            wobs.append(out["weight_on_bit_n"])
            hook.append(out["hook_load_n"])
            depth.append(plant.state[lumped_axial.U])
    depth, hook, wobs = np.array(depth), np.array(hook), np.array(wobs)
    travel = 30.0 * case.block_speed_m_s
    assert depth[-1] - depth[-601] == pytest.approx(travel + (hook[-1] - hook[-601]) / k_a,
                                                    rel=1e-6)
    assert depth[-1] > 0.1     # it drilled (the first ~0.3 m of block travel loads the bit)
    assert np.all(np.isfinite(wobs)) and wobs.min() >= 0.0


def _limit_cycle(dt_s, duration_s=60.0, nodes=None):
    """Case 5 from rest, the table speed ramped to 60 rpm over 5 s and held, the block at
    30 m/h: (period [s], bit speed min and max [rad/s], WOB min and max [N]) over the last
    30 s, sampled every 1 ms."""
    case = load_case(CASE5)
    w0, sub = 2.0 * math.pi, int(round(1e-3 / dt_s))
    plant = Plant(case, "lumped_axial", dt_s, drive="table_speed")
    if nodes is not None:           # a coarser surface in the same (larger) ring
        plant.params[lumped_axial.NODES] = float(nodes)
    t, w, wob = [], [], []
    for k in range(int(round(duration_s / 1e-3))):
        for i in range(sub):
            plant.step_table_speed(min(w0, w0 * (k * 1e-3 + (i + 1) * dt_s) / 5.0))
        t.append((k + 1) * 1e-3)
        w.append(plant.bit_speed_rad_s)
        wob.append(plant.extra_outputs()["weight_on_bit_n"])
    t, w, wob = np.array(t), np.array(w), np.array(wob)
    keep = t > duration_s / 2
    x = w[keep] - w0
    up = t[keep][:-1][(x[:-1] < 0.0) & (x[1:] >= 0.0)]
    assert up.size > 20
    return np.array([np.mean(np.diff(up)), w[keep].min(), w[keep].max(), wob[keep].min(),
                     wob[keep].max()])


def test_the_limit_cycle_converges_in_dt():
    """Period, bit-speed range and WOB range at dt = 1 and 0.5 ms within 0.5 % of 0.25 ms
    (measured: period 0.32901 / 0.32899 / 0.32899 s, bit speed 5.725-7.131 / 5.733-7.132 /
    5.731-7.129 rad/s, WOB 75.60-113.30 / 75.61-113.30 / 75.61-113.30 kN)."""
    ref = _limit_cycle(2.5e-4)
    for dt in (1e-3, 5e-4):
        got = _limit_cycle(dt)
        assert np.all(np.abs(got - ref) <= 5e-3 * np.abs(ref)), (dt, got, ref)
    assert ref[3] > 0.0 and ref[1] > 0.0      # the bit stays on the rock and turning


def test_simulate_keeps_the_axial_outputs_and_the_csv_has_their_columns(tmp_path):
    """simulate() writes the model's extra outputs at every kept sample, equal to the live
    Plant's at the same steps (one step function); the CSV gains their columns when the axial
    side is on, and is unchanged otherwise."""
    case = load_case(CASE5)
    res = simulate(case, model="lumped_axial", table_torque_nm=10520.0, duration_s=6.0,
                   output_dt_s=0.01)
    assert tuple(res.extras) == lumped_axial.EXTRA
    plant = Plant(case, "lumped_axial", 1e-3)
    for k in range(len(res)):
        got = plant.extra_outputs()
        for name in lumped_axial.EXTRA:
            assert res.extras[name][k] == got[name], (k, name)
        if k < len(res) - 1:
            plant.step(10520.0, 10)
    path = res.to_csv(tmp_path / "axial.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[-4:] == list(lumped_axial.EXTRA)
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert np.allclose(table[:, -3], res.extras["weight_on_bit_n"], rtol=1e-8)
    plain = simulate(load_case("case2"), model="lumped_axial", table_torque_nm=9250.0,
                     duration_s=1.0)
    assert plain.extras is None
    assert plain.to_csv(tmp_path / "plain.csv").read_text().splitlines()[0] == \
        "time_s,table_speed_rad_s,bit_speed_rad_s,bit_torque_nm,surface_torque_nm"


def test_picked_up_off_bottom_the_bit_leaves_the_rock_and_tags_the_old_surface():
    """Drilling at 60 rpm, then the block raised at 0.2 m/s for 3 s (the first ~0.3 m only
    unload the bit) and lowered at 0.2 m/s:
    off the rock the weight on bit is exactly 0 and nothing is cut; coming down, the bit
    touches nothing until it is back within one blade's cut (2 pi V / (N Omega)) of the depth
    it left, and ends on the rock again below that depth (landing at 0.2 m/s it may bounce:
    the cutting force a zeta eps d gives back what the bit pressed in)."""
    case = load_case(CASE5)
    speed = 2.0 * math.pi
    d, _, tob = _closed_form(case, speed, case.block_speed_m_s)
    plant = Plant(case, "lumped_axial", 1e-3, drive="table_speed")
    plant.start_steady(speed, tob + case.bha_damping_nm_s_rad * speed)
    plant.step_table_speed(speed, 1000)
    left_at = plant.state[lumped_axial.U]
    blade_cut = d / case.bit_blade_count
    plant.set_case(case.with_changes(block_speed_m_s=-0.2))
    up = []
    for _ in range(3000):
        plant.step_table_speed(speed)
        up.append((plant.state[lumped_axial.U], plant.extra_outputs()["weight_on_bit_n"]))
    plant.set_case(case.with_changes(block_speed_m_s=0.2))
    down = []
    for _ in range(5000):
        plant.step_table_speed(speed)
        down.append((plant.state[lumped_axial.U], plant.extra_outputs()["weight_on_bit_n"]))
    up, down = np.array(up), np.array(down)
    off = up[:, 0] < left_at - blade_cut
    assert off[-1] and np.all(up[off, 1] == 0.0)
    assert up[:, 0].min() < left_at - 0.01               # well clear of the rock
    above = down[:, 0] < left_at - blade_cut * (1.0 + 1e-9)
    assert np.all(down[above, 1] == 0.0)
    assert down[-1, 0] > left_at and np.all(down[-500:, 1] > 0.0)


@pytest.mark.parametrize("model", ["lumped", "distributed"])
def test_axial_dynamics_in_a_model_without_axial_state_is_a_one_line_case_error(model):
    from drill_twin.case import CaseError

    with pytest.raises(CaseError, match="axial_dynamics 1.0 needs a model with the bit's "
                                        r"axial motion \(--model lumped_axial\)"):
        simulate(load_case(CASE5), model=model, table_torque_nm=9000.0, duration_s=0.01,
                 dt_s=1e-4)      # the distributed model needs a small step for its light BHA


def test_axial_dynamics_needs_the_rgd_law():
    """A case-level rule: the case with the axial side on and the paper's law is refused as it
    is made, whatever model would run it; and a switch is 0 or 1, nothing between."""
    from drill_twin.case import CaseError

    with pytest.raises(CaseError, match="axial_dynamics 1.0 needs bit_rock_law: rgd"):
        load_case(CASE5).with_changes(bit_rock_law="stribeck")
    with pytest.raises(CaseError, match="'axial_dynamics' is a switch, 0.0 .off. or 1.0"):
        load_case(CASE5).with_changes(axial_dynamics=0.5)


def test_a_live_change_keeps_the_hook_load_and_refuses_a_new_blade_count():
    case = load_case(CASE5)
    plant = Plant(case, "lumped_axial", 1e-3, drive="table_speed")
    plant.step_table_speed(2.0, 3000)
    before = plant.extra_outputs()
    plant.set_case(case.with_changes(hook_stiffness_n_m=5.0e6))
    after = plant.extra_outputs()
    assert after["hook_load_n"] == pytest.approx(before["hook_load_n"], rel=1e-12)
    assert after["weight_on_bit_n"] == before["weight_on_bit_n"]
    with pytest.raises(ValueError, match="bit_blade_count and axial_dynamics are fixed"):
        plant.set_case(case.with_changes(bit_blade_count=5.0))


def test_the_limit_cycle_does_not_depend_on_the_surface_s_node_spacing():
    """The bottom-hole surface with 512 and 1024 nodes per blade passage instead of 2048
    (at 1 ms): the limit-cycle figures within 0.1 % (measured: at most 7e-6 relative): the
    surface is resolved."""
    ref = _limit_cycle(1e-3)
    for nodes in (512, 1024):
        got = _limit_cycle(1e-3, nodes=nodes)
        assert np.all(np.abs(got - ref) <= 1e-3 * np.abs(ref)), (nodes, got, ref)
