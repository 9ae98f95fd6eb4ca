"""The ln q grid of the dynamic-programming check and the relaxation over it.

Nodes are log-spaced dynamic pressures between q_0 and q_F; a stage is an edge from a
higher node to a lower one. :func:`_relax` is one step of the shortest-path recursion,
:func:`_backtrack` recovers the path, :func:`_rounding_error` estimates what rounding a
continuous optimum to the grid costs.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

_ALPHA_MAX = 1.0 - 1e-12  # a grid edge with alpha at or above this is infeasible


def _grid(q0, qf, grid):
    """(points, q nodes [psf] equally spaced in ln q from q_0 down to q_F exactly, step h)."""
    points = int(grid)
    q = np.exp(np.linspace(math.log(q0), math.log(qf), points))
    q[0], q[-1] = q0, qf
    return points, q, (math.log(q0) - math.log(qf)) / (points - 1)


def _compositions(total, max_parts):
    for parts in range(1, min(total, max_parts) + 1):
        for cuts in itertools.combinations(range(1, total), parts - 1):
            bounds = (0,) + cuts + (total,)
            yield [bounds[i + 1] - bounds[i] for i in range(parts)]


def _backtrack(args, end):
    """Nodes of the path (layer 0 .. L) that ends at ``end`` after len(args) layers."""
    nodes = [end]
    for arg in reversed(args):
        nodes.append(nodes[-1] - int(arg[nodes[-1]]))
    return nodes[::-1]


def _relax(values, column, width):
    """One DP layer: best[t] = min_k values[t - k] + cost(t - k, k); returns best, argk.

    ``column(k)`` gives the cost of a drop of k nodes from every departure node
    0 .. G - 1 - k (an array of length G - k).
    """
    points = len(values)
    best = np.full(points, np.inf)
    arg = np.zeros(points, dtype=np.int64)
    for k in range(min(width, points)):
        c = column(k)
        if not np.isfinite(c).any():
            continue
        cand = values[: points - k] + c
        tgt = best[k:]
        better = cand < tgt
        if better.any():
            tgt[better] = cand[better]
            arg[k:][better] = k
    return best, arg


def _matrix_column(matrix):
    points = matrix.shape[0]
    return (lambda k: matrix[: points - k, k]), matrix.shape[1]


def _refined_grid(q, nodes, refine, width=2):
    """The grid plus nodes ``refine`` times denser within ``width`` steps of the path.

    Returns (nodes [psf], descending, q_0 and q_F kept exactly; the fine step in ln q).
    """
    x = np.log(q)
    step = (x[0] - x[-1]) / (len(q) - 1)
    fine = step / refine
    extra = [x[i] + fine * np.arange(-width * refine, width * refine + 1) for i in nodes[1:-1]]
    allx = np.concatenate([x] + extra)
    allx = allx[(allx <= x[0]) & (allx >= x[-1])]
    allx = np.unique(np.round(allx / (1e-9 * fine)) * (1e-9 * fine))[::-1]
    out = np.exp(allx)
    out[0], out[-1] = q[0], q[-1]
    return out, fine


def _rounding_error(fun, y, ref, step, d=1e-4):
    """Estimated cost of rounding the continuous optimum ``y`` to the grid of step ``step``.

    ``fun`` is the objective over the interior ln q nodes divided by ``ref``. First-order
    term (nonzero next to an active constraint, where a feasible node may be h away)
    plus the second-order term (nearest-node rounding moves each interior node by at
    most h/2): ref (sum |g_i| h + (h/2)^2/2 sum |H_ij|), central differences of step d.
    NaN when the differences are not finite or exceed 1e5 (a kink: no estimate).
    """
    m = len(y)
    g = np.zeros(m)
    hess = np.zeros((m, m))
    for i in range(m):
        ei = np.zeros(m)
        ei[i] = d
        g[i] = (fun(y + ei) - fun(y - ei)) / (2 * d)
        for j in range(i, m):
            ej = np.zeros(m)
            ej[j] = d
            hess[i, j] = hess[j, i] = (fun(y + ei + ej) - fun(y + ei - ej) - fun(y - ei + ej)
                                       + fun(y - ei - ej)) / (4 * d * d)
    if not (np.isfinite(g).all() and np.isfinite(hess).all()) or max(
            abs(g).max(), abs(hess).max()) > 1e5:
        return math.nan
    return ref * (np.abs(g).sum() * step + 0.5 * (step / 2) ** 2 * np.abs(hess).sum())


def _parachute_blocks(counts) -> list:
    """(first, last) operating-stage index of each parachute stage of ``counts`` stages."""
    blocks, start = [], 0
    for c in counts or ():
        blocks.append((start, start + c - 1))
        start += c
    return blocks
