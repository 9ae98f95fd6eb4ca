"""Statistics of a Monte Carlo run, accumulated chunk by chunk in bounded memory."""

from __future__ import annotations

import math

import numpy as np

from recopt.errors import ProblemError

__all__ = ["PERCENTILES", "Accumulator", "Band", "wilson_interval", "Z95"]

#: the percentiles reported [%]; 99.865 % is the one-sided 3-sigma level
PERCENTILES = (50.0, 90.0, 99.0, 99.865)
_KEYS = ("p50", "p90", "p99", "p99865")
Z95 = 1.959963984540054  #: two-sided 95 % normal quantile


def wilson_interval(successes: int, trials: int, z: float = Z95) -> tuple:
    """Wilson score interval of a binomial proportion (95 % by default).

    Notes
    -----
    E. B. Wilson (1927): (p + z^2/2n +- z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n);
    unlike the normal approximation it stays inside [0, 1] and is not empty at
    p = 0 or 1.
    """
    if not 0 <= successes <= max(trials, 0) or not z > 0:  # NaN too
        raise ProblemError("(successes, trials, z)", (successes, trials, z),
                           "successes from 0 to the trials, and z > 0")
    if trials <= 0:
        return (0.0, 1.0)
    p = successes / trials
    denom = 1.0 + z * z / trials
    center = (p + z * z / (2.0 * trials)) / denom
    half = z * math.sqrt(p * (1.0 - p) / trials + z * z / (4.0 * trials * trials)) / denom
    return (max(0.0, center - half), min(1.0, center + half))


class Accumulator:
    """Mean and percentiles of one quantity over all chunks.

    Exact (every value kept) up to ``exact_limit`` values; beyond that the values go
    into a histogram of ``bins`` bins over the range seen so far widened by half its
    span on each side, with the exact minimum and maximum kept, so memory stays
    bounded for any number of samples. NaN values are counted as missing; +inf values
    (the altitude loss or time of a flight that never reaches the end q) are counted as
    above every finite one: they take their ranks, so a percentile whose rank falls
    among them, and the mean, are +inf.
    """

    def __init__(self, exact_limit: int = 2_000_000, bins: int = 1 << 16):
        self.exact_limit, self.bins = exact_limit, bins
        self.values: list = []
        self.kept = 0
        self.count = 0
        self.missing = 0
        self.unbounded = 0  #: +inf values, above every finite one
        self.total = 0.0
        self.edges = None
        self.counts = None
        self.low = self.high = 0  # values outside the histogram's range
        self.minimum, self.maximum = math.inf, -math.inf

    def add(self, values) -> None:
        """Add the values of one chunk."""
        values = np.asarray(values, dtype=float).ravel()
        good = values[np.isfinite(values)]
        above = int(np.count_nonzero(values == np.inf))
        self.unbounded += above
        self.missing += values.size - good.size - above
        if good.size == 0:
            return
        self.count += good.size
        self.total += float(good.sum())
        self.minimum = min(self.minimum, float(good.min()))
        self.maximum = max(self.maximum, float(good.max()))
        if self.edges is None:
            self.values.append(good)
            self.kept += good.size
            if self.kept > self.exact_limit:
                self._to_histogram()
        else:
            self._bin(good)

    def _to_histogram(self) -> None:
        data = np.concatenate(self.values)
        lo, hi = float(data.min()), float(data.max())
        span = hi - lo if hi > lo else max(abs(hi), 1.0) * 1e-9
        self.edges = np.linspace(lo - 0.5 * span, hi + 0.5 * span, self.bins + 1)
        self.counts = np.zeros(self.bins, dtype=np.int64)
        self.values, self.kept = [], 0
        self._bin(data)

    def _bin(self, data) -> None:
        self.low += int(np.count_nonzero(data < self.edges[0]))
        self.high += int(np.count_nonzero(data > self.edges[-1]))
        inside = data[(data >= self.edges[0]) & (data <= self.edges[-1])]
        self.counts += np.histogram(inside, bins=self.edges)[0]

    @property
    def exact(self) -> bool:
        """True while every value is kept (exact percentiles)."""
        return self.edges is None

    @property
    def resolution(self) -> float:
        """Largest error of a percentile inside the histogram's range: one bin width.

        0 while exact. The rank is exact (counts are integers); only the value's place
        inside its bin is interpolated, so a percentile is within one bin width of the
        order statistic of its rank (values outside the range are counted; a percentile
        among them is the exact minimum or maximum).
        """
        return 0.0 if self.exact else float(self.edges[1] - self.edges[0])

    def percentile(self, q: float) -> float:
        """The ``q`` % percentile (numpy's linear interpolation when exact)."""
        ranked = self.count + self.unbounded
        if ranked == 0:
            return math.nan
        rank = q / 100.0 * (ranked - 1)
        if rank > self.count - 1:  # at or next to a +inf value
            return math.inf
        if self.exact:
            # the same rank among the finite values alone (they are the lowest)
            finite_q = q if not self.unbounded else 100.0 * rank / max(self.count - 1, 1)
            return float(np.percentile(np.concatenate(self.values), finite_q))
        if rank < self.low:
            return self.minimum
        cum = self.low + np.cumsum(self.counts)
        i = int(np.searchsorted(cum, rank, side="right"))
        if i >= self.bins:
            return self.maximum
        before = cum[i - 1] if i > 0 else self.low
        frac = (rank - before) / max(self.counts[i], 1)
        return float(self.edges[i] + frac * (self.edges[i + 1] - self.edges[i]))

    def summary(self) -> dict:
        """``mean``, ``p50``, ``p90``, ``p99``, ``p99865``; None where there is no value."""
        if self.count + self.unbounded == 0:
            return {"mean": None, **{k: None for k in _KEYS}}
        out = {"mean": math.inf if self.unbounded else self.total / self.count}
        if self.exact and not self.unbounded:  # one partition for every percentile
            values = np.percentile(np.concatenate(self.values), PERCENTILES)
        else:
            values = [self.percentile(q) for q in PERCENTILES]
        out.update({key: float(v) for key, v in zip(_KEYS, values)})
        return out


_BLOCK_VALUES = 1 << 18  # values a band counts in one step


class Band:
    """Percentiles of a quantity at every point of a fixed time grid, in bounded memory.

    Each time point has a histogram of ``bins`` equal bins over a range fixed in
    advance (``lower``, ``upper``: from a pilot run), an underflow and an overflow bin,
    and the exact minimum and maximum, so memory does not grow with the number of
    flights added. A percentile has an exact rank and is interpolated inside its bin:
    it is within that bin's width of the order statistic of its rank (the underflow bin
    spans [minimum, lower], the overflow bin [upper, maximum]). Where every value is
    equal the percentile is that value exactly. NaN (a flight not integrated there) is
    missing.
    """

    def __init__(self, lower, upper, bins: int = 2048):
        self.lower = np.asarray(lower, dtype=float)
        self.upper = np.asarray(upper, dtype=float)
        self.bins = bins
        points = self.lower.size
        self.counts = np.zeros((points, bins + 2), dtype=np.int64)
        self.minimum = np.full(points, np.inf)
        self.maximum = np.full(points, -np.inf)
        self.flights = 0

    @property
    def width(self):
        """Bin width of each time point (the resolution inside the range)."""
        return (self.upper - self.lower) / self.bins

    def add(self, values) -> None:
        """Add flights: ``values`` of shape (flights, time points)."""
        values = np.asarray(values, dtype=float)
        if values.shape[0] == 0:
            return
        self.flights += values.shape[0]
        self.minimum = np.fmin(self.minimum, np.fmin.reduce(values, axis=0, initial=np.inf))
        self.maximum = np.fmax(self.maximum, np.fmax.reduce(values, axis=0, initial=-np.inf))
        step = np.where(self.width > 0.0, self.width, 1.0)
        # each time point's first bin in the flat counts, past its underflow bin
        first = np.arange(values.shape[1]) * (self.bins + 2) + 1
        # blocks of rows, so that the temporaries stay small and in cache
        rows = max(1, _BLOCK_VALUES // max(values.shape[1], 1))
        for start in range(0, values.shape[0], rows):
            self._count(values[start:start + rows], step, first)

    def _count(self, values, step, first):
        """Count each finite value into its bin (underflow and overflow included):
        ``step`` is each time point's bin width (1 where it is 0), ``first`` the flat
        index of its bin 0."""
        with np.errstate(invalid="ignore"):
            scaled = values - self.lower
            scaled /= step
        good = np.isfinite(scaled)
        everywhere = good.all()
        if not everywhere:
            scaled[~good] = 0.0
        np.floor(scaled, out=scaled)
        np.clip(scaled, -1.0, self.bins, out=scaled)
        flat = scaled.astype(np.int64)
        flat += first[None, :]
        self.counts += np.bincount(flat.ravel() if everywhere else flat[good],
                                   minlength=self.counts.size).reshape(self.counts.shape)

    def merge(self, other: "Band") -> None:
        """Add another band's flights (same grid and ranges)."""
        self.counts += other.counts
        self.minimum = np.fmin(self.minimum, other.minimum)
        self.maximum = np.fmax(self.maximum, other.maximum)
        self.flights += other.flights

    def percentiles(self, qs):
        """(percentiles, resolution): arrays (len(qs), time points); NaN without values.

        ``resolution`` is the width of the bin each percentile was read from (0 where
        every value is equal).
        """
        n = self.counts.sum(axis=1)
        cum = np.cumsum(self.counts, axis=1)
        edges = np.concatenate([np.fmin(self.minimum, self.lower)[:, None],
                                self.lower[:, None] + self.width[:, None]
                                * np.arange(self.bins + 1)[None, :],
                                np.fmax(self.maximum, self.upper)[:, None]], axis=1)
        out = np.full((len(qs), n.size), np.nan)
        res = np.full_like(out, np.nan)
        rows = np.arange(n.size)
        for i, q in enumerate(qs):
            rank = q / 100.0 * (n - 1)  # numpy's linear interpolation, on the counts
            b = np.minimum((cum <= rank[:, None]).sum(axis=1), self.bins + 1)
            before = np.where(b > 0, cum[rows, np.maximum(b - 1, 0)], 0)
            frac = (rank - before + 0.5) / np.maximum(self.counts[rows, b], 1)
            lo, hi = edges[rows, b], edges[rows, b + 1]
            value = lo + np.clip(frac, 0.0, 1.0) * (hi - lo)
            value = np.clip(value, self.minimum, self.maximum)
            equal = self.minimum == self.maximum
            out[i] = np.where(n > 0, np.where(equal, self.minimum, value), np.nan)
            res[i] = np.where(n > 0, np.where(equal, 0.0, hi - lo), np.nan)
        return out, res
