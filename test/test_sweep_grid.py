"""Range parsing (START:STOP:STEP, STOP included) and the critical/minimum rules."""

import pytest

from drill_twin.sweep import Level, RangeError, critical_speed, minimum_speed, parse_range


def test_range_includes_stop_and_has_exact_levels():
    levels = parse_range("8000:14000:50")
    assert len(levels) == 121
    assert levels[0] == 8000.0 and levels[-1] == 14000.0
    assert levels[1] - levels[0] == 50.0
    # decimal steps do not accumulate binary error
    assert parse_range("0.1:0.3:0.1") == (0.1, 0.2, 0.3)
    assert parse_range("9250") == (9250.0,)


@pytest.mark.parametrize("text, words", [
    ("14000:8000:50", "START must be below STOP"),
    ("8000:8000:50", "START must be below STOP"),
    ("8000:14000:0", "STEP must be > 0"),
    ("8000:14000:-50", "STEP must be > 0"),
    ("8000:14000:33", "not a whole number of STEP"),
    ("8000:14000", "expected START:STOP:STEP"),
    ("8000:abc:50", "not a number"),
    ("8000:inf:50", "must be finite"),
])
def test_bad_ranges_are_errors_that_say_what_is_wrong(text, words):
    with pytest.raises(RangeError, match=words):
        parse_range(text, "--torque-range", "N m")


def _levels(*spec):
    return [Level(t, v, r) for t, v, r in spec]


def test_critical_is_the_level_just_above_the_highest_stick_slip_torque():
    levels = _levels((9000, 0.0, "stopped"), (9100, 30.0, "stick_slip"), (9200, 52.0, "smooth"),
                     (9300, 40.0, "stick_slip"), (9400, 60.0, "smooth"), (9500, 61.0, "smooth"))
    crit = critical_speed(levels)
    assert (crit.speed_rpm, crit.torque_nm) == (60.0, 9400)   # not the smooth island at 9200
    assert crit.line("critical") == "critical speed: 60.00 rpm at 9400 N·m"
    mini = minimum_speed(levels)
    assert (mini.speed_rpm, mini.torque_nm) == (30.0, 9100)


def test_boundaries_outside_the_range_are_reported_not_invented():
    all_smooth = _levels((9000, 50.0, "smooth"), (9100, 52.0, "smooth"))
    assert not critical_speed(all_smooth).found
    assert "no level is stick_slip" in critical_speed(all_smooth).line("critical")
    assert "extend the range down" in minimum_speed(all_smooth).reason
    top_slips = _levels((9000, 50.0, "smooth"), (9100, 30.0, "stick_slip"))
    assert "extend the range up" in critical_speed(top_slips).reason
