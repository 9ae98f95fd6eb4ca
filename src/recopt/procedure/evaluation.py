"""Evaluation of a fully specified design: its stage table, parachute stages and
constraints (:func:`evaluate`)."""

from __future__ import annotations

from itertools import chain

import numpy as np

from recopt.core import staging
from recopt.problem import Problem, ProblemError, check_problem
from recopt.procedure.result import Design
from recopt.procedure.verdicts import CONSTRAINT_RTOL, design_constraints
from recopt.util.finite import is_whole


def assign_parachute_stages(drag_areas, min_drag_area_ratio, stages_per_parachute=None,
                            max_parachute_stages=None) -> list:
    """Parachute stage (1-based) of each operating stage.

    With ``stages_per_parachute`` given, stages are assigned in order; otherwise as many
    consecutive stages as the DAR allows share a parachute (greedy, which gives the
    fewest parachute stages for increasing drag areas; Eqs. 25-33). If that needs more
    than ``max_parachute_stages``, the last allowed parachute stage takes all remaining
    operating stages (and the DAR check then reports the violation, as the report's
    single-parachute examples do).
    """
    n = len(drag_areas)
    if stages_per_parachute is not None:
        out = []
        for m, count in enumerate(stages_per_parachute, start=1):
            out += [m] * count
        return out
    if min_drag_area_ratio is None:
        return [1] * n
    out, m, first = [], 1, None
    for area in drag_areas:
        if first is None:
            first = area
        elif (area <= 0 or first / area < min_drag_area_ratio * (1 - CONSTRAINT_RTOL)
              or area < first):
            m += 1
            first = area
        out.append(m)
    if max_parachute_stages is not None and m > max_parachute_stages:
        out = [min(c, max_parachute_stages) for c in out]
    return out

#: the closed form on numpy floats without warnings: a stage that never disreefs is NaN,
#: which the constraints judge (a decorator costs half of a ``with np.errstate``)
_quiet_sequence = np.errstate(all="ignore")(staging.stage_sequence)
#: the columns of a StageSequence
_COLUMNS = ("alpha", "drag_area", "q_start", "q_terminal", "q_disreef", "load",
            "load_limited_drag_area", "dt", "t", "dz", "z")
#: the types of a table whose every entry is a Python float already
_FLOAT = {float}


def float_table(p, q0, alphas, drag_areas):
    """``stage_sequence`` of the problem ``p`` on floats, every column a list of floats
    (:func:`evaluate`'s default ``table``).

    Python floats first (a fraction of numpy scalars' cost per operation, the same IEEE
    754 arithmetic and the same logarithms and roots, :mod:`recopt.core.backend`); where
    that raises (a division by zero), numpy scalars, whose inf and NaN the constraints
    judge.
    """
    args = (alphas, p.weight, p.design_limit_load, p.shock_factors(len(alphas)), p.density,
            p.gravity, p.payload_drag_area, drag_areas)
    try:
        seq = _quiet_sequence(float(q0), *args)
    except ArithmeticError:  # the areas too: a zero one divides the weight by zero
        areas = None if drag_areas is None else [None if a is None else np.float64(a)
                                                 for a in drag_areas]
        seq = _quiet_sequence(np.float64(q0), *args[:-1], areas)
    columns = vars(seq)  # the columns (a StageSequence has no other fields)
    if set(map(type, chain.from_iterable(columns.values()))) != _FLOAT:
        for name in _COLUMNS:
            columns[name] = list(map(float, columns[name]))
    return seq


def _arguments(q0, alphas, drag_areas):
    """(q0, alphas, areas) of :func:`evaluate` as floats (None entries of the areas kept),
    or ProblemError naming the argument that is not a number, or not one per stage. A NaN
    is a number here: the constraints judge it (a solve that failed hands one on)."""
    try:
        q0 = float(q0)
    except (TypeError, ValueError):
        raise ProblemError("q0", q0, "a deployment dynamic pressure [psf]") from None
    try:
        alphas = list(map(float, alphas))
    except (TypeError, ValueError):
        raise ProblemError("alphas", alphas, "a sequence of numbers: the alpha of each "
                           "stage") from None
    if drag_areas is None:
        return q0, alphas, None
    try:
        areas = [None if a is None else float(a) for a in drag_areas]
    except (TypeError, ValueError):
        raise ProblemError("drag_areas", drag_areas, "a sequence of drag areas [ft^2] (None: "
                           "the load-limited one)") from None
    if len(areas) != len(alphas):
        raise ProblemError("drag_areas", drag_areas, f"one per stage: {len(alphas)}, as many "
                           "as the alphas")
    return q0, alphas, areas


def check_stages_per_parachute(stages_per_parachute, n, key, source=None) -> None:
    """ProblemError naming ``key`` unless ``stages_per_parachute`` is None or whole numbers
    >= 1 that add up to the ``n`` operating stages (a parachute stage of no operating
    stage has no canopy to judge)."""
    if stages_per_parachute is None:
        return
    counts = stages_per_parachute
    if isinstance(counts, (str, bytes)) or not all(
            is_whole(c) and c >= 1
            for c in _iterable(counts)):
        raise ProblemError(key, counts, "a list of whole numbers >= 1: the operating stages "
                           "of each parachute stage", source)
    if sum(counts) != n:
        raise ProblemError(key, list(counts), f"must add up to the {n} operating stages",
                           source)


def _iterable(value):
    try:
        return iter(value)
    except TypeError:
        return iter([None])  # not a list: refused as one whose entry is not a count


def evaluate(problem: Problem, q0, alphas, drag_areas=None, stages_per_parachute=None,
             notes=(), method="design", *, checked=True, table=None) -> Design:
    """Evaluate a fully specified design and check every constraint.

    Parameters
    ----------
    problem : Problem
    q0 : float
        Deployment dynamic pressure. [psf]
    alphas : sequence of float
        alpha of each stage.
    drag_areas : sequence, optional
        Drag area of each stage [ft^2]; None entries take the load-limited maximum.
    stages_per_parachute : sequence of int, optional
        N_m of each parachute stage; default by the DAR (greedy).
    checked : bool
        False: the stages only, without the constraints (for an iteration that evaluates
        designs only to size the next one).
    table : callable, optional
        ``table(problem, q0, alphas, drag_areas)``: the closed form's stage table with
        every column a list of floats, evaluated another way (the optimizer's compiled
        one, :func:`recopt.optimizer.table.stage_table`); default the closed form on floats.
    """
    p = check_problem(problem)
    q0, alphas, areas = _arguments(q0, alphas, drag_areas)
    n = len(alphas)
    seq = float_table(p, q0, alphas, areas) if table is None else table(p, q0, alphas, areas)
    check_stages_per_parachute(stages_per_parachute, n, "[design] stages_per_parachute",
                               p.source)
    chute = assign_parachute_stages(seq.drag_area, p.min_drag_area_ratio, stages_per_parachute,
                                    p.max_parachute_stages)
    d = Design(problem=p, q0=float(q0), stages=seq, parachute=chute, notes=list(notes),
               method=method)
    if checked:
        d.constraints = design_constraints(d)
    return d
