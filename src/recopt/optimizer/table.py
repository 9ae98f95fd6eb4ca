"""The closed form's stage table at given alphas, by one cached CasADi Function.

:func:`recopt.procedure.evaluate` re-evaluates every optimum from its alphas before it is
judged. On a warm optimize call that evaluation on Python floats costs about as much as
the solve; here the same closed form (:func:`recopt.core.staging.stage_sequence`, traced
once per structure with its inputs as symbols) is evaluated by one Function call. It
depends only on the alphas it is given and the problem's data, never on the solver's
variables, so the re-evaluation stays independent of the solver.
"""

from __future__ import annotations

import functools

from recopt.core import staging
from recopt.optimizer.graph import BufferedCall
from recopt.util import buildcache

__all__ = ["COLUMNS", "stage_table", "table_function", "table_row", "table_columns"]

#: the StageSequence columns, in the order of the Function's output
COLUMNS = ("alpha", "drag_area", "q_start", "q_terminal", "q_disreef", "load",
           "load_limited_drag_area", "dt", "t", "dz", "z")
#: structures kept (least recently used dropped first)
_CACHE_SIZE = 64


class _Table:
    """One structure's Function through CasADi's buffer interface (:class:`BufferedCall`):
    its input is :func:`table_row`."""

    def __init__(self, stages: int, given: tuple):
        self.call = BufferedCall(table_function(stages, given))
        self.stages = stages
        self.given = given

    def __call__(self, problem, q0, alphas, drag_areas):
        flat = self.call(table_row(problem, q0, alphas, drag_areas))[0].tolist()
        return table_columns(flat, self.stages)


def table_function(stages: int, given: tuple):
    """The stage table's Function of N = ``stages`` stages (``given``: which drag areas are
    inputs), of the row :func:`table_row`; its output is every column of
    :data:`COLUMNS`, one after another."""
    # tracing the closed form costs many times loading its Function from the disk cache
    return buildcache.built("stage_table", (stages, given), lambda: _function(stages, given))


def table_row(problem, q0, alphas, drag_areas) -> list:
    """The input of :func:`table_function`: [q0, alphas, given drag areas, X_S per stage,
    W, DLL, rho, g, payload drag area]."""
    p = problem
    row = [float(q0), *alphas]
    if drag_areas is not None:
        row += [a for a in drag_areas if a is not None]
    row += p.shock_factors(len(alphas))
    row += [p.weight, p.design_limit_load, p.density, p.gravity, p.payload_drag_area]
    return row


def table_columns(flat, stages: int) -> staging.StageSequence:
    """The StageSequence of the flat output of :func:`table_function` (a list of floats)."""
    # positional: the fields of StageSequence are COLUMNS, in this order
    return staging.StageSequence(*map(flat.__getitem__, _column_slices(stages)))


@functools.lru_cache(maxsize=_CACHE_SIZE)
def _column_slices(stages: int) -> tuple:
    """The slice of each column of :data:`COLUMNS` in the flat table of N = ``stages``."""
    return tuple(slice(i, i + stages) for i in range(0, len(COLUMNS) * stages, stages))


def _function(n: int, given: tuple):
    """The stage table's Function of N = ``n`` stages (``given``: which drag areas are
    inputs): :func:`recopt.core.staging.stage_sequence` traced with its inputs as symbols."""
    import casadi as ca

    a = ca.SX.sym("alpha", n)
    areas = ca.SX.sym("area", sum(given))
    xs = ca.SX.sym("xs", n)
    q0, w, dll, rho, g, cds = (ca.SX.sym(k) for k in ("q0", "W", "DLL", "rho", "g", "cds"))
    it = iter(range(areas.numel()))
    drag = [areas[next(it)] if given[k] else None for k in range(n)]
    seq = staging.stage_sequence(q0, [a[k] for k in range(n)], w, dll,
                                 [xs[k] for k in range(n)], rho, g, cds,
                                 drag if any(given) else None)
    out = ca.vertcat(*[ca.vertcat(*getattr(seq, name)) for name in COLUMNS])
    inputs = ca.vertcat(q0, a, areas, xs, w, dll, rho, g, cds)
    return ca.Function("recopt_stage_table", [inputs], [out])


@functools.lru_cache(maxsize=_CACHE_SIZE)
def _table(stages: int, given: tuple) -> _Table:
    return _Table(stages, given)


def stage_table(problem, q0, alphas, drag_areas=None) -> staging.StageSequence:
    """``stage_sequence`` of the problem at ``q0`` [psf] and ``alphas``, columns as lists of
    floats (:func:`recopt.procedure.evaluate`'s ``table``).

    Parameters
    ----------
    problem : Problem
    q0 : float
    alphas : sequence of float
    drag_areas : sequence, optional
        Drag area of each stage [ft^2]; None entries take the load-limited maximum.
    """
    n = len(alphas)
    given = (False,) * n if drag_areas is None else tuple(a is not None for a in drag_areas)
    return _table(n, given)(problem, q0, alphas, drag_areas)
