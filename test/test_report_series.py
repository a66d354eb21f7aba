"""Bounded accumulation for reports: thinning keeps an exact, evenly spaced subset."""

import numpy as np
import pytest

from drill_twin.report.series import Growing, Thinned


@pytest.mark.parametrize("batches", [[1000], [7] * 300, [1, 999, 3, 5000, 2]])
def test_thinned_keeps_every_step_th_sample_within_capacity(batches):
    thin, grow = Thinned(2, capacity=64), Growing(2, capacity=10)
    start = 0
    for n in batches:
        rows = np.column_stack([np.arange(start, start + n), -np.arange(start, start + n)])
        thin.add(rows)
        grow.add(rows)
        start += n
        assert thin.n <= 64
    total = sum(batches)
    assert thin.seen == total and grow.n == total
    np.testing.assert_array_equal(grow.data[:, 0], np.arange(total))
    want = np.arange(0, total, thin.step)
    np.testing.assert_array_equal(thin.data[:, 0], want)
    np.testing.assert_array_equal(thin.data[:, 1], -want)
    assert len(want) > 64 // 2          # it never thins more than needed


def test_thinned_needs_room_for_two_rows():
    with pytest.raises(ValueError):
        Thinned(1, capacity=1)
