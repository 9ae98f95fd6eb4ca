"""Draw the dispersed inputs of one chunk of samples, reproducibly.

Every chunk and every dispersed quantity has its own random stream, the
``numpy.random.SeedSequence(seed, spawn_key=(chunk, quantity))``: a chunk's samples
depend only on the seed, the chunk's index and the chunk size, not on which process
or Dask worker draws them, nor on which other quantities are dispersed.
"""

from __future__ import annotations

import numpy as np

from recopt.errors import ProblemError
from recopt.montecarlo.dispersions import DISPERSION_KEYS, FAILURE_KEYS
from recopt.units import Message, Quantity

__all__ = ["draw", "INPUT_KEYS", "check_dispersions", "absolute_widths"]

#: the sample table's input columns, in the order of their random streams
INPUT_KEYS = tuple(DISPERSION_KEYS) + tuple(FAILURE_KEYS)
_STREAM = {key: i for i, key in enumerate(INPUT_KEYS)}
_POSITIVE = ("cutter_time", "drag_area", "shock_factor", "dynamic_pressure", "weight",
             "density")


def _nominal_values(nominal, key):
    """The nominal value(s) a dispersion scatters around (one per cutter / stage)."""
    return {
        "cutter_time": list(nominal.cutter_delays),
        "drag_area": list(nominal.drag_areas),
        "shock_factor": list(nominal.shock_factors),
        "dynamic_pressure": [nominal.q0],
        "weight": [nominal.weight],
        "altitude": [nominal.altitude],
        "density": [1.0],  # a factor on the model's density
        "dive_angle": [nominal.dive_angle],
    }[key]


def absolute_widths(nominal, dispersion):
    """Absolute widths (report units) of a dispersion, one per column."""
    values = _nominal_values(nominal, dispersion.name)
    if len(dispersion.width) not in (1, len(values)):
        what = "cutter" if dispersion.name == "cutter_time" else "stage"
        raise ProblemError(f"[dispersions] {dispersion.name}", dispersion.as_given,
                           f"one value, or one per {what} ({len(values)})")
    widths = dispersion.widths(len(values))
    if dispersion.name == "density":
        if not dispersion.relative:
            # an absolute density sigma [slug/ft^3] is a fraction of the nominal density
            widths = [w / nominal.density for w in widths]
        return values, widths
    if dispersion.relative:
        widths = [w * abs(v) for w, v in zip(widths, values)]
    return values, widths


def check_dispersions(nominal, dispersions) -> None:
    """ProblemError if a dispersion does not fit the design (count, sign, model), naming
    the file the dispersions came from."""
    if dispersions is None:
        return
    try:
        _check_fit(nominal, dispersions)
    except ProblemError as exc:
        if exc.source is not None or dispersions.source is None:
            raise
        raise ProblemError(exc.key, exc.value, exc.allowed, dispersions.source) from None


def _check_fit(nominal, dispersions) -> None:
    for d in dispersions.items.values():
        values, widths = absolute_widths(nominal, d)
        if d.name in _POSITIVE:
            for v, w in zip(values, widths):
                if v - d.bound * w <= 0.0:
                    # a density dispersion is a factor on the density: no unit
                    kind = "dimensionless" if d.name == "density" else DISPERSION_KEYS[d.name][0]
                    raise ProblemError(f"[dispersions] {d.name}", d.as_given, Message(
                        "the dispersion reaches {low:.4g} at its bound ({bound:g} x {w:.4g} "
                        "below the nominal {v:.4g}): it must stay positive",
                        low=Quantity(v - d.bound * w, kind), bound=d.bound,
                        w=Quantity(w, kind), v=Quantity(v, kind)))
        if d.name == "altitude" and _density_from_altitude(nominal):
            _check_altitudes(d, values, widths)
        if d.name == "dive_angle":
            _check_dive_angles(d, values, widths)
        if d.name == "dive_angle" and not d.is_zero and nominal.model == "closed-form":
            raise ProblemError("[dispersions] dive_angle", d.as_given,
                               "the closed form is vertical: a dive-angle dispersion needs "
                               "--model trajectory")
    if nominal.stages == 1 and any(dispersions.probability(k) > 0 or k in
                                   dispersions.enumerated for k in FAILURE_KEYS):
        raise ProblemError("[dispersions]", dispersions.to_dict(),
                           "a design of one stage has no reefing cutter to fail")


def _density_from_altitude(nominal) -> bool:
    """True if a sample's density is the standard atmosphere's at its altitude."""
    return nominal.density_model == "mean" or (nominal.model == "trajectory"
                                               and nominal.atmosphere == "standard")


def _check_dive_angles(d, values, widths) -> None:
    """ProblemError if dispersed dive angles reach below level at their bound (a draw
    past vertical is mirrored, 180 - theta, so a nominal at most 90 deg that stays above
    level at its lower bound does at its upper bound too)."""
    from recopt.simulator.inputs import DIVE_ANGLE_RANGE

    low = DIVE_ANGLE_RANGE[0]
    for v, w in zip(values, widths):
        if v - d.bound * w < low:
            raise ProblemError("[dispersions] dive_angle", d.as_given, Message(
                "the dispersion reaches {lo:.4g} at its bound ({bound:g} x {w:.4g} below the "
                "nominal {v:.4g}): it must stay at or above {low:g} (level; a climb is not "
                "flown)", lo=Quantity(v - d.bound * w, "angle"), bound=d.bound,
                w=Quantity(w, "angle"), v=Quantity(v, "angle"), low=Quantity(low, "angle")))


def _check_altitudes(d, values, widths) -> None:
    """ProblemError if dispersed altitudes leave the standard atmosphere's tables."""
    from recopt.core.atmosphere import ALTITUDE_RANGE

    low, high = ALTITUDE_RANGE
    for v, w in zip(values, widths):
        if v - d.bound * w < low or v + d.bound * w > high:
            raise ProblemError("[dispersions] altitude", d.as_given, Message(
                "the dispersion reaches {lo:.6g~} to {hi:.6g} at its bound ({bound:g} x "
                "{w:.4g} about the nominal {v:.4g}), and the density comes from the standard "
                "atmosphere, which covers {low:,.0f~} to {high:,.0f}",
                lo=Quantity(v - d.bound * w, "length"), hi=Quantity(v + d.bound * w, "length"),
                bound=d.bound, w=Quantity(w, "length"), v=Quantity(v, "length"),
                low=Quantity(low, "length"), high=Quantity(high, "length")))


def _standard(rng, dispersion, shape):
    """Standard variates: normal truncated at ``truncate`` sigma, or uniform on [-1, 1].

    The truncated normal by rejection: out-of-range draws are drawn again (at 3 sigma
    0.27 % of them per round; at the smallest truncation allowed, 0.1 sigma, 92 %, so 400
    rounds leave a draw unaccepted with probability below 1e-14).
    """
    if dispersion.distribution == "uniform":
        return 2.0 * rng.random(shape) - 1.0
    z = rng.standard_normal(shape)
    bad = np.abs(z) > dispersion.truncate
    for _ in range(400):
        count = int(np.count_nonzero(bad))
        if count == 0:
            return z
        z[bad] = rng.standard_normal(count)
        bad = np.abs(z) > dispersion.truncate
    raise RuntimeError("truncated normal: rejection did not finish")  # pragma: no cover


def _rng(seed, chunk, key):
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(chunk, _STREAM[key])))


def draw(nominal, dispersions, seed: int, chunk: int, count: int, forced=None) -> dict:
    """The inputs of ``count`` samples of chunk ``chunk``.

    Parameters
    ----------
    nominal : recopt.montecarlo.flight.Nominal
    dispersions : recopt.montecarlo.dispersions.Dispersions or None
    seed : int
        The run's seed.
    chunk : int
        Index of the chunk (its streams).
    count : int
        Samples in the chunk.
    forced : (str, int), optional
        A failure case flown in every sample: ("stage_skipped" or "cutter_never_fires",
        cutter index, 0-based).

    Returns
    -------
    dict
        ``dynamic_pressure``, ``weight``, ``altitude``, ``dive_angle`` [psf, lbf, ft, deg]
        and ``density`` (a factor on the model's density) of shape (count,);
        ``drag_area``, ``shock_factor`` (count, N); ``cutter_time`` [s],
        ``stage_skipped``, ``cutter_never_fires`` (bool) of shape (count, N - 1).
    """
    n_stages = nominal.stages
    out = {}
    for key in DISPERSION_KEYS:
        values = np.asarray(_nominal_values(nominal, key), dtype=float)
        d = None if dispersions is None else dispersions.get(key)
        shape = (count, len(values))
        if d is None or d.is_zero:
            column = np.broadcast_to(values, shape).copy()
        else:
            _, widths = absolute_widths(nominal, d)
            z = _standard(_rng(seed, chunk, key), d, shape)
            column = values + np.asarray(widths) * z
        if key == "dive_angle":
            # a dive past vertical, theta > 90, is the dive at 180 - theta the other way:
            # the same sin(theta), so the same descent and q, with the horizontal speed
            # reversed (no wind); clamping it at 90 would pile a symmetric scatter about
            # a vertical nominal onto the vertical
            column = np.where(column > 90.0, 180.0 - column, column)
        out[key] = column if key in ("cutter_time", "drag_area", "shock_factor") \
            else column[:, 0]
    for key in FAILURE_KEYS:
        p = 0.0 if dispersions is None else dispersions.probability(key)
        shape = (count, n_stages - 1)
        flags = np.zeros(shape, dtype=bool)
        if p > 0.0:
            flags = _rng(seed, chunk, key).random(shape) < p
        if forced is not None and forced[0] == key:
            flags[:, forced[1]] = True
        out[key] = flags
    return out
