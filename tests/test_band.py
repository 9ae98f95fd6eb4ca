"""The Monte Carlo band's histograms, counted value by value."""

import math

import numpy as np
import pytest

from recopt.montecarlo import stats
from recopt.montecarlo.stats import Band


def _bin(value, lower, width, bins):
    """The bin of one value by the class's rule, on Python floats: underflow 0, bins 1..bins,
    overflow bins + 1; None for a value that is not finite."""
    scaled = (value - lower) / (width if width > 0.0 else 1.0)
    if not math.isfinite(scaled):
        return None
    return min(max(math.floor(scaled), -1), bins) + 1


@pytest.mark.parametrize("block", [1, 7, 1 << 18])
def test_counts_minimum_and_maximum_are_those_of_every_finite_value(monkeypatch, block):
    # values on bin edges, at the range's ends, outside it, NaN and +-inf, added in parts
    # and counted in blocks of rows of every size
    monkeypatch.setattr(stats, "_BLOCK_VALUES", block)
    rng = np.random.default_rng(5)
    points, bins = 9, 16
    lower = rng.normal(size=points)
    upper = lower + np.where(np.arange(points) == 3, 0.0, rng.random(points) * 3.0)
    width = (upper - lower) / bins
    values = rng.normal(size=(300, points)) * 2.0
    edges = lower + width * rng.integers(-2, bins + 3, size=values.shape)
    values = np.where(rng.random(values.shape) < 0.4, edges, values)
    for share, special in ((0.1, np.nan), (0.03, np.inf), (0.03, -np.inf)):
        values[rng.random(values.shape) < share] = special
    values[:, 5] = np.nan
    band = Band(lower, upper, bins)
    for part in np.array_split(values, 4):
        band.add(part)
    expected = np.zeros((points, bins + 2), dtype=np.int64)
    for row in values:
        for t, v in enumerate(row):
            b = _bin(float(v), float(lower[t]), float(width[t]), bins)
            if b is not None:
                expected[t, b] += 1
    assert band.flights == values.shape[0]
    assert np.array_equal(band.counts, expected)
    finite = np.where(np.isnan(values), np.nan, values)
    assert np.array_equal(band.minimum[:5], np.nanmin(finite[:, :5], axis=0))
    assert np.array_equal(band.maximum[:5], np.nanmax(finite[:, :5], axis=0))
    assert band.minimum[5] == np.inf and band.maximum[5] == -np.inf
