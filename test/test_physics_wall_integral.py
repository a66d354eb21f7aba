"""The multi_section string's wall integral (integral of sin(inclination) dx over each half
sub-line, the midpoint rule at 16 points) is one compiled pass,
:func:`drill_twin.physics.models.multi_section_lines._wall_rows`. It must give the numbers of
the numpy expression it replaced bit for bit (written out here, as an independent reference):
on the shipped deviated well, on random surveys and stretches, beyond the survey's ends, and
when a layout reuses the rows that did not move."""

import numpy as np
import pytest

from drill_twin.case import load_case
from drill_twin.case.string import WellPath
from drill_twin.physics.models import multi_section_lines as lines

POINTS = 16


def _numpy_rule(well: WellPath, top: np.ndarray, length: np.ndarray) -> np.ndarray:
    """The midpoint rule as numpy computes it: all rows at once."""
    fractions = (np.arange(POINTS) + 0.5) / POINTS
    x = top[:, None] + fractions[None, :] * length[:, None]
    sines = np.sin(np.radians(np.interp(x, np.asarray(well.measured_depths_m, float),
                                        np.asarray(well.inclinations_deg, float))))
    return np.add.reduce(sines, axis=1) / POINTS * length


class _Case:                      # what _wall_rows reads of a case
    def __init__(self, well):
        self.well_path = well


def _compiled(well, top, length):
    lines._LAST_WALL.pop(well, None)
    return lines._wall_rows(_Case(well), top, length)


def test_the_shipped_deviated_well_alike_bit_for_bit():
    case = load_case("case4")
    layout = lines.sub_lines(case, 1e-3)
    n = layout.n_lines
    top = np.concatenate([layout.top_m, layout.top_m + 0.5 * layout.length_m])
    length = np.concatenate([0.5 * layout.length_m] * 2)
    want = _numpy_rule(case.well_path, top, length)
    assert np.count_nonzero(want) > n      # the well is deviated: most rows are not zero
    assert np.array_equal(_compiled(case.well_path, top, length), want)


@pytest.mark.parametrize("seed", range(6))
def test_random_surveys_and_stretches_alike_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    stations = int(rng.integers(2, 40))
    depths = np.cumsum(rng.uniform(1.0, 400.0, stations))
    well = WellPath(tuple(float(d) for d in depths),
                    tuple(float(a) for a in rng.uniform(0.0, 95.0, stations)))
    top = rng.uniform(-50.0, depths[-1] + 200.0, 500)        # some beyond either end
    length = rng.uniform(1e-3, 300.0, 500)
    assert np.array_equal(_compiled(well, top, length), _numpy_rule(well, top, length))


def test_rows_that_did_not_move_keep_their_value_and_moved_ones_are_new():
    case = load_case("case4")
    well = case.well_path
    top = np.linspace(0.0, 4600.0, 96)
    length = np.full(96, 48.0)
    first = _compiled(well, top, length)
    moved_top = top.copy()
    moved_top[60:] += 0.0017                  # drilling ahead: the rows below the tail move
    moved_length = length.copy()
    moved_length[59] += 0.0017
    lines._LAST_WALL[well] = (top, length, first.copy())
    again = lines._wall_rows(case, moved_top, moved_length)
    assert np.array_equal(again, _numpy_rule(well, moved_top, moved_length))
    assert np.array_equal(again[:59], first[:59])
    assert not np.array_equal(again[59:], first[59:])
    # a stale value kept for a row that moved would show: plant one and see it replaced
    lines._LAST_WALL[well] = (top, length, np.full(96, -1.0))
    planted = lines._wall_rows(case, moved_top, moved_length)
    assert np.all(planted[:59] == -1.0) and np.array_equal(planted[59:], again[59:])
