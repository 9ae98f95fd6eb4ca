"""The branch and bound that the exact bounds share (:mod:`~recopt.globalcheck.canopy`,
:mod:`~recopt.globalcheck.pair`): intervals of one scalar divided until the proven lower
bound of each reaches the goal."""

from __future__ import annotations

import math

__all__ = ["branch_and_bound"]


def branch_and_bound(intervals, node, goal, max_nodes):
    """(bound, nodes): the least proven lower bound over ``intervals``, and the intervals
    examined.

    ``node(a, b)`` gives ``(low, children)``: a proven lower bound of the objective over
    [a, b], and the subintervals to examine in its place when ``low`` is below ``goal``
    (the last one first). ``bound`` is -inf where an interval is still below the goal after
    ``max_nodes`` intervals, or is too narrow to divide: round-off decides no further, so
    nothing is proven.
    """
    pending = list(intervals)
    bound, nodes = math.inf, 0
    while pending:
        a, b = pending.pop()
        if b <= a:
            continue
        nodes += 1
        if nodes > max_nodes:
            return -math.inf, nodes - 1
        low, children = node(a, b)
        if low >= goal:
            bound = low if low < bound else bound  # min(bound, low), without its call
            continue
        if b - a <= 1e-12 * b:
            return -math.inf, nodes
        pending += children
    return bound, nodes
