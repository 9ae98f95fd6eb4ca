"""The one bisection of the package: where a monotone test changes sides on an interval.

Roots of monotone functions (an alpha or a q0 that reaches q_F exactly) and boundaries of
feasibility (the largest q0 whose design meets every constraint) are both the point where
a test that holds at one end of an interval stops holding. Every such search in recopt
calls :func:`bisect`; whole-number searches (the fewest stages) use the standard library's
``bisect.bisect_left`` over a ``range``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Bracket", "bisect", "MAX_ITERATIONS"]

#: bisection steps at the most: far more than the 64 halvings that reach adjacent floats
#: from any interval of finite floats
MAX_ITERATIONS = 200


@dataclass(frozen=True)
class Bracket:
    """The interval left by :func:`bisect`.

    Attributes
    ----------
    lo, hi : float
        The ends: the test holds at ``lo`` (or ``lo`` is the start's end), not at ``hi``.
    geometric : bool
        Whether the interval was halved at the geometric mean (positive ends).
    closed : bool
        Whether the stopping tolerance was met.
    undecided : float or None
        The trial point where the test gave no answer (None) and the search stopped.
    steps : int
        Trials made.
    """

    lo: float
    hi: float
    geometric: bool = False
    closed: bool = True
    undecided: float | None = None
    steps: int = 0

    @property
    def middle(self) -> float:
        """The midpoint of the bracket (arithmetic, or geometric for ``geometric=True``)."""
        return _middle(self.lo, self.hi, self.geometric)


def _middle(lo: float, hi: float, geometric: bool) -> float:
    return math.sqrt(lo * hi) if geometric else 0.5 * (lo + hi)


def bisect(test, lo: float, hi: float, *, xtol: float = 0.0, rtol: float = 0.0,
           geometric: bool = False, iterations: int = MAX_ITERATIONS,
           decided: tuple = (-math.inf, math.inf)) -> Bracket:
    """Narrow ``[lo, hi]`` around the point where a monotone ``test`` changes.

    Parameters
    ----------
    test : callable
        ``test(x)`` is True where ``x`` lies on ``lo``'s side, False on ``hi``'s side, and
        None where it cannot tell (the search then stops there). Called only inside the
        interval; the caller knows (or assumes) the verdicts at the ends.
    lo, hi : float
        The ends of the interval.
    xtol, rtol : float
        Stop when ``hi - lo <= max(xtol, rtol * |hi|)``; with ``geometric`` (positive
        ends), when ``hi / lo - 1 <= rtol``. Zero for both runs ``iterations`` steps, or
        until the ends are adjacent floats.
    geometric : bool
        Halve at the geometric mean ``sqrt(lo hi)`` instead of the arithmetic one.
    iterations : int
        Trials at the most.
    decided : (float, float)
        (a, b): ``test`` is known to be True at and below a and False at and above b, so
        trials there are not made (the same trials and result, fewer calls of ``test``).

    Returns
    -------
    Bracket
        The last ``lo`` and ``hi``, whether the tolerance was met, the undecided point.
    """
    below, above = decided
    steps = 0
    while steps < iterations:
        # the stopping test of _narrow written out (a root of Eq. 19 takes ~45 steps)
        if geometric:
            if hi / lo - 1.0 <= rtol:
                return Bracket(lo, hi, geometric, True, None, steps)
        else:
            width = rtol * abs(hi)
            if hi - lo <= (width if width > xtol else xtol):
                return Bracket(lo, hi, geometric, True, None, steps)
        mid = math.sqrt(lo * hi) if geometric else 0.5 * (lo + hi)
        if not lo < mid < hi:  # adjacent floats: no trial can narrow the bracket further
            break
        steps += 1
        side = True if mid <= below else False if mid >= above else test(mid)
        if side is None:
            return Bracket(lo, hi, geometric, False, mid, steps)
        if side:
            lo = mid
        else:
            hi = mid
    return Bracket(lo, hi, geometric, _narrow(lo, hi, xtol, rtol, geometric), None, steps)


def _narrow(lo, hi, xtol, rtol, geometric) -> bool:
    """Whether [lo, hi] meets :func:`bisect`'s stopping tolerance."""
    if geometric:
        return hi / lo - 1.0 <= rtol
    return hi - lo <= max(xtol, rtol * abs(hi))
