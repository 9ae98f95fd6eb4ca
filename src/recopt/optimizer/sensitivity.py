"""How an optimum moves with the design limit load.

The DLL bounds every stage's opening load, and it also sizes each load-limited stage's drag
area (Eq. 16: the stage opens at the DLL). A multiplier of an opening-load row is what that
row's bound alone is worth; moving the DLL moves the bound and the drag areas together, so
d(objective*)/d(DLL) is none of the rows' costs. :func:`limit_load_slope` measures it by
solving the same structure again at DLL (1 +- h): the one-sided slopes, which differ where
the active set changes at this DLL.
"""

from __future__ import annotations

import math

from recopt.optimizer.constants import cost_unit
from recopt.units import Message, Quantity, convert, text

__all__ = ["DLL_STEP", "SLOPE_RTOL", "limit_load_slope", "slope_in", "slope_text"]

#: relative step h of DLL (1 +- h): the optimum's value is met to about 1e-9 relative, so
#: a slope carries about 1e-6 of rounding, and curvature adds O(h) to each one-sided slope
DLL_STEP = 1e-3
#: one-sided slopes closer than this (relative) are one slope: their mean, the central
#: difference
SLOPE_RTOL = 1e-2


def limit_load_slope(problem, result, rel_step: float = DLL_STEP, **kwargs) -> dict | None:
    """d(objective*)/d(DLL) of an optimum, from the optimum re-solved at DLL (1 +- h).

    Parameters
    ----------
    problem : Problem
        The problem ``result`` was solved for.
    result : OptimizationResult
        A successful :func:`recopt.optimizer.optimize` answer; its structure (N, the
        parachute stages, the free variables) is kept.
    rel_step : float
        h. [-]
    **kwargs
        The :func:`~recopt.optimizer.optimize` arguments of the call (``weights``,
        ``solver``, ``final_canopy``, ``time_limit``); it is re-solved unchecked.

    Returns
    -------
    dict or None
        ``raising`` and ``lowering``: the one-sided slopes (None where the re-solve found
        no optimum), ``slope``: their mean when they agree within :data:`SLOPE_RTOL`, else
        None, ``step``: h DLL [lbf], ``kind``: the objective's kind (the slope is in its
        unit per lbf). None when ``result`` is not a success, or when its global check
        found a better optimum than the solver's (``certified`` False): the re-solves,
        unchecked, would measure the slope of another design.
    """
    from recopt.optimizer.constants import OBJECTIVE_KINDS
    from recopt.optimizer.solve import optimize

    if not result.success or result.certified is False:
        return None
    dll = problem.design_limit_load
    step = rel_step * dll
    kwargs = {k: v for k, v in kwargs.items() if k not in ("check", "diagnose")}

    def value_at(load):
        r = optimize(problem.with_values(design_limit_load=load), result.objective,
                     result.free, stages=result.stages,
                     stages_per_parachute=list(result.design.stages_per_parachute),
                     check=False, diagnose=False, **kwargs)
        return r.value if r.success and math.isfinite(r.value) else None

    up, down = value_at(dll + step), value_at(dll - step)
    raising = None if up is None else (up - result.value) / step
    lowering = None if down is None else (result.value - down) / step
    slope = None
    if raising is not None and lowering is not None and \
            abs(raising - lowering) <= SLOPE_RTOL * max(abs(raising), abs(lowering)):
        slope = 0.5 * (raising + lowering)
    return {"raising": raising, "lowering": lowering, "slope": slope, "step": step,
            "kind": OBJECTIVE_KINDS[result.objective]}


def slope_in(slope, units: str = "report") -> dict | None:
    """A :func:`limit_load_slope` answer in ``units`` (the ``design_limit_load_slope`` JSON
    entry of ``recopt optimize``), its unit named."""
    if slope is None:
        return None
    per = convert(1.0, slope["kind"], units) / convert(1.0, "force", units)
    return {"slope": None if slope["slope"] is None else slope["slope"] * per,
            "raising": None if slope["raising"] is None else slope["raising"] * per,
            "lowering": None if slope["lowering"] is None else slope["lowering"] * per,
            "step": convert(slope["step"], "force", units),
            "unit": text(cost_unit(slope["kind"], "force"), units)}


def slope_text(slope, units: str = "report") -> str:
    """A :func:`limit_load_slope` answer as one line."""
    d = slope_in(slope, units)
    unit, step = d["unit"], text(Message("{s:.4g}", s=Quantity(slope["step"], "force")), units)

    def side(v):
        return "-" if v is None else f"{v:+.4g} {unit}"

    how = (f"the optimum re-solved at DLL +- {step}; the DLL also sizes the load-limited "
           "drag areas (Eq. 16), so this is no one row's cost")
    if d["slope"] is not None:
        return f"design limit load: d objective / d DLL = {side(d['slope'])} ({how})"
    return (f"design limit load: d objective / d DLL raising it {side(d['raising'])}, "
            f"lowering it {side(d['lowering'])} (the active constraints change here; {how})")
