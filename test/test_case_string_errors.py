"""Bad string and well-path input (issue 8): one-line CaseError (or DtError) naming the key.

Each case edits the text of the shipped case-4 file, so the YAML is what a user would write.
"""

import re

import pytest

from drill_twin.case import CaseError, case_path, load_case
from drill_twin.physics import DtError, Plant, check_dt

BASE = case_path("case4").read_text()


def _set(key, value_text, text=BASE):
    """Replace the value of ``key`` (keeping its comment), or add the key if it is absent."""
    new, n = re.subn(rf"^(\s+{key}:)[^\n#]*", rf"\g<1> {value_text}  ", text, flags=re.M)
    assert n <= 1, key
    return new if n else text + f"    {key}: {value_text}\n"


def _drop(key, text=BASE):
    new, n = re.subn(rf"^\s+{key}:[^\n]*\n", "", text, flags=re.M)
    assert n == 1, key
    return new


def _error(tmp_path, text) -> str:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(CaseError) as info:
        load_case(path)
    message = str(info.value)
    assert "\n" not in message, "the error must fit on one line"
    return message


def test_case4_loads_and_describes_its_string():
    case = load_case("case4")
    assert [s.name for s in case.sections] == ["5 in drill pipe", "5 in HWDP", "8 in collars"]
    assert [s.top_depth_m for s in case.sections] == [0.0, 4300.0, 4500.0]
    assert case.string_length_m == 4700.0
    assert case.well_path.inclination_deg(250.0) == 0.0
    assert case.well_path.inclination_deg(1050.0) == pytest.approx(30.0)
    assert case.well_path.inclination_deg(4700.0) == 60.0       # the last one holds below
    # buoyed weight per metre of the 5 in pipe: (7850 - 1200) g pi/4 (0.127^2 - 0.1086^2)
    assert case.sections[0].buoyed_weight_n_m == pytest.approx(222.04, abs=0.01)
    # the paper's models see the same string
    assert (case.pipe_length_m, case.hwdp_length_m, case.collar_length_m) == (4300.0, 200.0, 200.0)


def test_paper_cases_default_to_pipe_hwdp_collars():
    case = load_case("case2")
    assert [s.name for s in case.sections] == ["drill pipe", "HWDP", "collars"]
    assert [s.length_m for s in case.sections] == [2000.0, 110.0, 150.0]
    assert case.sections[0].impedance_nm_s_rad == case.pipe_impedance_nm_s_rad
    assert case.sections[0].wave_travel_time_s == case.wave_travel_time_s
    assert case.sections[1].inertia_kg_m2 + case.sections[2].inertia_kg_m2 == \
        pytest.approx(case.bha_inertia_kg_m2, rel=1e-14)
    assert case.well_path.vertical and case.string_damping_nm_s_rad_m == 0.0
    assert case.wall_static_friction_coefficient == case.mud_density_kg_m3 == 0.0


def test_unedited_copy_loads_equal(tmp_path):
    path = tmp_path / "copy.yaml"
    path.write_text(BASE)
    assert load_case(path) == load_case("case4")


@pytest.mark.parametrize("key, value", [
    ("section_outer_diameters_m", "[0.127, 0.2032]"),
    ("section_inner_diameters_m", "[0.1086, 0.0762, 0.07, 0.05]"),
    ("section_names", '["pipe", "collars"]'),
])
def test_section_arrays_of_different_lengths(tmp_path, key, value):
    msg = _error(tmp_path, _set(key, value))
    assert f"'{key}'" in msg and "'section_lengths_m' has 3" in msg


def test_survey_arrays_of_different_lengths(tmp_path):
    msg = _error(tmp_path, _set("survey_inclinations_deg", "[0.0, 60.0]"))
    assert "'survey_inclinations_deg'" in msg and "'survey_measured_depths_m' has 3" in msg


@pytest.mark.parametrize("key", ["section_lengths_m", "section_inner_diameters_m"])
def test_one_section_key_without_the_others(tmp_path, key):
    text = BASE
    for other in ("section_lengths_m", "section_outer_diameters_m",
                  "section_inner_diameters_m"):
        if other != key:
            text = _drop(other, text)
    msg = _error(tmp_path, text)
    assert "'section_outer_diameters_m'" in msg and "go together" in msg


def test_survey_depths_without_inclinations(tmp_path):
    msg = _error(tmp_path, _drop("survey_inclinations_deg"))
    assert "'survey_inclinations_deg' missing" in msg


@pytest.mark.parametrize("inner", ["0.3", "0.2032"])
def test_section_inner_diameter_not_below_outer(tmp_path, inner):
    msg = _error(tmp_path, _set("section_inner_diameters_m", f"[0.1086, 0.0762, {inner}]"))
    assert "'section_inner_diameters_m'[2]" in msg and "'section_outer_diameters_m'[2]" in msg
    assert "smaller" in msg


@pytest.mark.parametrize("value", ["[0.0, 0.0, 181.0]", "[0.0, -1.0, 60.0]"])
def test_inclination_outside_0_180(tmp_path, value):
    msg = _error(tmp_path, _set("survey_inclinations_deg", value))
    assert "'survey_inclinations_deg'[" in msg and "[0, 180]" in msg


@pytest.mark.parametrize("value", ["[0.0, 1600.0, 1600.0]", "[0.0, 1600.0, 500.0]"])
def test_survey_depths_not_increasing(tmp_path, value):
    msg = _error(tmp_path, _set("survey_measured_depths_m", value))
    assert "'survey_measured_depths_m' must increase" in msg


@pytest.mark.parametrize("key", ["string_damping_nm_s_rad_m", "mud_density_kg_m3",
                                 "wall_static_friction_coefficient",
                                 "wall_coulomb_friction_coefficient"])
def test_negative_coefficients(tmp_path, key):
    msg = _error(tmp_path, _set(key, "-0.1"))
    assert f"'{key}'" in msg and "must be in [0," in msg and "-0.1" in msg


@pytest.mark.parametrize("key, value", [("section_lengths_m", "[4300.0, 0.0, 200.0]"),
                                        ("section_outer_diameters_m", "[0.127, -0.1, 0.2]"),
                                        ("bit_inertia_kg_m2", "-1.0"),
                                        ("friction_node_spacing_m", "-10.0")])
def test_non_positive_lengths_and_inertia(tmp_path, key, value):
    msg = _error(tmp_path, _set(key, value))
    assert f"'{key}'" in msg and "must be in [" in msg and value.strip("[]").split(", ")[
        1 if "[" in value else 0] in msg


def test_integer_array_gets_the_write_a_double_hint(tmp_path):
    msg = _error(tmp_path, _set("section_lengths_m", "[4300, 200, 200]"))
    assert "'section_lengths_m'" in msg and "4300.0" in msg and "integer" in msg


@pytest.mark.parametrize("key, value", [("section_lengths_m", "4300.0"),
                                        ("section_lengths_m", '["a", "b", "c"]'),
                                        ("section_names", "[1.0, 2.0, 3.0]"),
                                        ("survey_inclinations_deg", "[0.0, .nan, 60.0]")])
def test_wrong_array_types(tmp_path, key, value):
    msg = _error(tmp_path, _set(key, value))
    assert f"'{key}'" in msg


def test_mud_heavier_than_steel(tmp_path):
    msg = _error(tmp_path, _set("mud_density_kg_m3", "2900.0", _set("density_kg_m3", "2800.0")))
    assert "'mud_density_kg_m3'" in msg and "'density_kg_m3'" in msg


def test_wall_coulomb_above_static(tmp_path):
    msg = _error(tmp_path, _set("wall_coulomb_friction_coefficient", "0.3"))
    assert "'wall_coulomb_friction_coefficient'" in msg
    assert "'wall_static_friction_coefficient'" in msg


def test_section_names_alone_name_the_default_sections():
    case = load_case("case2").with_changes(section_names=["DP", "HW", "DC"])
    assert [s.name for s in case.sections] == ["DP", "HW", "DC"]
    with pytest.raises(CaseError, match="'section_names' has 2 entries but the default"):
        load_case("case2").with_changes(section_names=["DP", "DC"])


def test_with_changes_takes_python_ints_and_numpy_arrays_in_arrays():
    import numpy as np

    case = load_case("case4").with_changes(section_lengths_m=np.array([4000, 200, 200]))
    assert case.section_lengths_m == (4000.0, 200.0, 200.0)
    assert all(isinstance(v, float) for v in case.section_lengths_m)


def test_dt_above_the_shortest_sub_line_names_the_section_and_the_limit():
    case = load_case("case4").with_changes(
        section_names=["pipe", "HWDP", "jar", "collars"],
        section_lengths_m=[4300.0, 200.0, 2.0, 198.0],
        section_outer_diameters_m=[0.127, 0.127, 0.1651, 0.2032],
        section_inner_diameters_m=[0.1086, 0.0762, 0.0572, 0.0714375])
    tau = 2.0 / case.wave_speed_m_s          # 0.63 ms
    check_dt(case, "multi_section", 0.9 * tau)
    with pytest.raises(DtError) as info:
        Plant(case, "multi_section", 1e-3)
    msg = str(info.value)
    assert "\n" not in msg and "section 'jar'" in msg and "2 m" in msg
    assert f"{tau:.4g} s" in msg and "at most" in msg


def test_a_new_pipe_length_drills_ahead_in_both_descriptions():
    """Scenarios drill ahead by changing pipe_length_m; case 4's top section is that pipe."""
    case = load_case("case4")
    deeper = case.with_changes(pipe_length_m=4350.0)
    assert deeper.section_lengths_m == (4350.0, 200.0, 200.0)
    assert deeper.string_length_m == 4750.0
    assert case.with_top_section_length(4350.0) == deeper
    # a top section that is not the pipe (its length differs) is left alone
    other = case.with_changes(section_lengths_m=[4000.0, 300.0, 200.0, 200.0],
                              section_outer_diameters_m=[0.127, 0.127, 0.127, 0.2032],
                              section_inner_diameters_m=[0.1086, 0.1086, 0.0762, 0.0714375],
                              section_names=["DP top", "DP", "HWDP", "DC"])
    assert other.with_changes(pipe_length_m=4350.0).section_lengths_m[0] == 4000.0
