"""Derived constants against the paper's Table A-1 and docs/model.md (numbers from outside
the code: the paper, and the by-hand values in docs/model.md, Derived constants).

The table values are written here from the paper; the code computes them from geometry only.
"""

import math

import pytest

from drill_twin.case import load_case, shipped_cases

CASES = ("case1", "case2", "case3")
# Table A-1: K_dp [N m/rad]
TABLE_K_DP = {"case1": 1892.0, "case2": 473.0, "case3": 166.0}
# rounded as printed in (docs/model.md, Derived constants)
J_DP = {"case1": 46.6, "case2": 186.6, "case3": 531.7}
J_DS = {"case1": 346.5, "case2": 393.2, "case3": 508.2}
TAU = {"case1": 0.157, "case2": 0.628, "case3": 1.790}
J_MS, J_EB, XI, WAVE_SPEED = 2122.3, 331.0, 297.1, 3184.0


def _rel(a, b):
    return abs(a - b) / abs(b)


@pytest.mark.parametrize("name", CASES)
def test_pipe_stiffness_matches_table_a1(name):
    assert _rel(load_case(name).pipe_stiffness_nm_rad, TABLE_K_DP[name]) < 0.005


@pytest.mark.parametrize("name", CASES)
def test_inertias_impedance_and_travel_time_match_the_model_doc(name):
    c = load_case(name)
    # printed to one decimal: allow half a unit in the last digit (plus float slack)
    assert abs(c.drive_inertia_kg_m2 - J_MS) <= 0.051
    assert abs(c.pipe_inertia_kg_m2 - J_DP[name]) <= 0.051
    assert abs(c.lumped_bit_inertia_kg_m2 - J_DS[name]) <= 0.051
    assert abs(c.bha_inertia_kg_m2 - J_EB) <= 0.051
    assert abs(c.pipe_impedance_nm_s_rad - XI) <= 0.051
    assert abs(c.wave_speed_m_s - WAVE_SPEED) <= 0.51
    assert abs(c.wave_travel_time_s - TAU[name]) <= 0.00051


@pytest.mark.parametrize("name", CASES)
def test_lumped_bit_inertia_is_bha_plus_a_third_of_the_pipe(name):
    """Eq 4 vs Eq 27: J_ds = J_eb + J_dp/3 (the two models' bit-side lumps)."""
    c = load_case(name)
    assert c.lumped_bit_inertia_kg_m2 == pytest.approx(c.bha_inertia_kg_m2
                                                       + c.pipe_inertia_kg_m2 / 3.0, rel=1e-12)


@pytest.mark.parametrize("name", CASES)
def test_distributed_static_stiffness_equals_lumped(name):
    """Static limit of Eq 21: T = (xi/tau) twist, and xi/tau must be K_dp
    (docs/model.md, Distributed-lumped model)."""
    c = load_case(name)
    assert c.pipe_impedance_nm_s_rad / c.wave_travel_time_s == pytest.approx(
        c.pipe_stiffness_nm_rad, rel=1e-12)
    # and xi * tau is the pipe's inertia: the line carries J_dp
    assert c.pipe_impedance_nm_s_rad * c.wave_travel_time_s == pytest.approx(
        c.pipe_inertia_kg_m2, rel=1e-12)


def test_friction_torques_from_table_a1():
    c = load_case("case2")
    # R_b W_ob mu: 0.155575 m * 80 kN * 0.8 and * 0.5
    assert c.static_friction_torque_nm == pytest.approx(9956.8, abs=0.01)
    assert c.coulomb_friction_torque_nm == pytest.approx(6223.0, abs=0.01)


def test_shipped_cases_are_found_and_named():
    found = shipped_cases()
    assert {"case1_500m", "case2_2000m", "case3_5700m", "case4_deviated_4700m"} <= set(found)
    for alias, stem in (("case1", "case1_500m"), ("case2", "case2_2000m"),
                        ("case3", "case3_5700m"), ("case4", "case4_deviated_4700m")):
        assert load_case(alias) == load_case(stem) == load_case(found[stem])
        assert load_case(alias).case_name == stem


def test_case_files_write_doubles_as_doubles():
    """ROS 2 types a parameter from its YAML text: ``80000`` would be an integer, and so would
    ``[4300, 200]`` be an integer array. A list must be all strings or all doubles."""
    import yaml

    for path in shipped_cases().values():
        params = yaml.safe_load(path.read_text())["/**"]["ros__parameters"]
        for key, value in params.items():
            items = value if isinstance(value, list) else [value]
            assert items and all(type(v) is type(items[0]) for v in items), (path, key)
            assert all(isinstance(v, (str, float)) and not isinstance(v, bool)
                       for v in items), (path, key)


def test_with_changes_revalidates_and_keeps_the_original():
    c = load_case("case2")
    c2 = c.with_changes(weight_on_bit_n=60000)   # a Python int is taken as a double
    assert c2.weight_on_bit_n == 60000.0 and isinstance(c2.weight_on_bit_n, float)
    assert c2.static_friction_torque_nm == pytest.approx(c.static_friction_torque_nm * 0.75)
    assert c.weight_on_bit_n == 80000.0
    assert math.isclose(c2.pipe_stiffness_nm_rad, c.pipe_stiffness_nm_rad)
