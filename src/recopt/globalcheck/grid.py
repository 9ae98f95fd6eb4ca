"""The ln q grid of the dynamic-programming check and the relaxation over it.

Nodes are log-spaced dynamic pressures between q_0 and q_F; a stage is an edge from a
higher node to a lower one. :func:`relax_layer` is one step of the shortest-path recursion,
:func:`backtrack_path` recovers the path, :func:`rounding_error` estimates what rounding a
continuous optimum to the grid costs.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

ALPHA_MAX = 1.0 - 1e-12  # a grid edge with alpha at or above this is infeasible


def ln_q_grid(q0, qf, grid):
    """(points, q nodes [psf] equally spaced in ln q from q_0 down to q_F exactly, step h)."""
    points = int(grid)
    q = np.exp(np.linspace(math.log(q0), math.log(qf), points))
    q[0], q[-1] = q0, qf
    return points, q, (math.log(q0) - math.log(qf)) / (points - 1)


def distinct_sorted(values):
    """The distinct values of a 1-D float array, ascending (as ``np.unique``, whose check
    for masked arrays imports ``numpy.ma`` on its first call)."""
    x = np.sort(np.asarray(values, dtype=float))
    keep = np.ones(x.shape, dtype=bool)
    keep[1:] = x[1:] != x[:-1]
    return x[keep]


def compositions(total, max_parts):
    for parts in range(1, min(total, max_parts) + 1):
        for cuts in itertools.combinations(range(1, total), parts - 1):
            bounds = (0,) + cuts + (total,)
            yield [bounds[i + 1] - bounds[i] for i in range(parts)]


def backtrack_path(args, end):
    """Nodes of the path (layer 0 .. L) that ends at ``end`` after len(args) layers."""
    nodes = [end]
    for arg in reversed(args):
        nodes.append(nodes[-1] - int(arg[nodes[-1]]))
    return nodes[::-1]


def relax_layer(values, column, width):
    """One DP layer: best[t] = min_k values[t - k] + cost(t - k, k); returns best, argk.

    ``column(k)`` gives the cost of a drop of k nodes from every departure node
    0 .. G - 1 - k (an array of length G - k). Of equal costs the smallest drop is kept.
    """
    points = len(values)
    best = np.full(points, np.inf)
    arg = np.zeros(points, dtype=np.int64)
    cand = np.empty(points)
    better = np.empty(points, dtype=bool)
    for k in range(min(width, points)):
        n = points - k
        np.add(values[:n], column(k), out=cand[:n])
        np.less(cand[:n], best[k:], out=better[:n])
        np.copyto(best[k:], cand[:n], where=better[:n])
        np.copyto(arg[k:], k, where=better[:n])
    return best, arg


def _matrix_column(matrix):
    # one drop's costs read contiguously (a column of the C-ordered matrix is strided)
    points = matrix.shape[0]
    by_drop = np.ascontiguousarray(matrix.T)
    return (lambda k: by_drop[k, : points - k]), matrix.shape[1]


#: largest points x width of a layer relaxed in one vectorized step (above it the layer is
#: relaxed drop by drop, which needs no (points, width) temporaries)
_VECTOR_ENTRIES = 400_000


def relax_matrix(values, matrix):
    """:func:`relax_layer` of the costs ``matrix[s, k]`` (departure s, drop k) in one step.

    Same result as the drop-by-drop loop: for each target the smallest drop of the least
    cost (argmin takes the first), inf and drop 0 where nothing reaches it.
    """
    points = len(values)
    width = min(matrix.shape[1], points)
    if points * width > _VECTOR_ENTRIES:
        col, _ = _matrix_column(matrix)
        return relax_layer(values, col, width)
    start = np.arange(points)[:, None] - np.arange(width)[None, :]
    inside = start >= 0
    safe = np.where(inside, start, 0)
    cand = np.where(inside, values[safe] + matrix[safe, np.arange(width)[None, :]], np.inf)
    arg = np.argmin(cand, axis=1)
    best = cand[np.arange(points), arg]
    return best, np.where(np.isfinite(best), arg, 0).astype(np.int64)


def rounding_error(fun, y, ref, step, d=1e-4):
    """Estimated cost of rounding the continuous optimum ``y`` to the grid of step ``step``.

    ``fun`` is the objective over the interior ln q nodes divided by ``ref``: see
    :func:`rounding_error_many`, which takes it for many points at once.
    """
    return rounding_error_many(lambda ys: np.array([fun(v) for v in ys]), y, ref, step, d)


def rounding_error_many(fun_many, y, ref, step, d=1e-4):
    """Estimated cost of rounding the continuous optimum ``y`` to the grid of step ``step``.

    ``fun_many`` maps points (K, m) of the interior ln q nodes to the objective divided by
    ``ref`` (K,). First-order term (nonzero next to an active constraint, where a
    feasible node may be h away) plus the second-order term (nearest-node rounding moves
    each interior node by at most h/2): ref (sum |g_i| h + (h/2)^2/2 sum |H_ij|), central
    differences of step d, all evaluated in one call. NaN when the differences are not
    finite or exceed 1e5 (a kink: no estimate).
    """
    y = np.asarray(y, dtype=float)
    m = len(y)
    eye = d * np.eye(m)
    pairs = [(i, j) for i in range(m) for j in range(i, m)]
    points = [y + eye[i] for i in range(m)] + [y - eye[i] for i in range(m)]
    for i, j in pairs:
        points += [y + eye[i] + eye[j], y + eye[i] - eye[j], y - eye[i] + eye[j],
                   y - eye[i] - eye[j]]
    values = fun_many(np.array(points).reshape(-1, m)) if points else np.zeros(0)
    g = (values[:m] - values[m:2 * m]) / (2 * d)
    hess = np.zeros((m, m))
    for k, (i, j) in enumerate(pairs):
        pp, pm, mp, mm = values[2 * m + 4 * k: 2 * m + 4 * k + 4]
        hess[i, j] = hess[j, i] = (pp - pm - mp + mm) / (4 * d * d)
    if m == 0:
        return 0.0
    if not (np.isfinite(g).all() and np.isfinite(hess).all()) or max(
            abs(g).max(), abs(hess).max()) > 1e5:
        return math.nan
    return ref * (np.abs(g).sum() * step + 0.5 * (step / 2) ** 2 * np.abs(hess).sum())


def parachute_blocks(counts) -> list:
    """(first, last) operating-stage index of each parachute stage of ``counts`` stages."""
    blocks, start = [], 0
    for c in counts or ():
        blocks.append((start, start + c - 1))
        start += c
    return blocks
