"""Optimal staging: per-stage alpha, drag areas and q0 as decision variables.

The report's Recommendation 4 (Sec. V) as a nonlinear program over the closed form of
:func:`recopt.core.staging.stage_sequence`, one cached CasADi solver per problem structure
with the data as parameters, every optimum re-evaluated and checked. The modules, one
concern each:

* :mod:`~recopt.optimizer.constants`: objectives, free variables, tolerances;
* :mod:`~recopt.optimizer.formulation`: structure, variables, constraints, data;
* :mod:`~recopt.optimizer.ipopt`, :mod:`~recopt.optimizer.fatrop`: the two solver paths;
* :mod:`~recopt.optimizer.baseline`: the report's equal-alpha design (start and yardstick);
* :mod:`~recopt.optimizer.engine`: one solve of a cached solver and its outcome;
* :mod:`~recopt.optimizer.kkt`: the duality-gap certificate in the convex coordinates;
* :mod:`~recopt.optimizer.interior`: many problems at once (:func:`optimize_many`), a
  vectorized interior point in those coordinates (:mod:`~recopt.optimizer.graph`: the
  CasADi graph run on numpy arrays);
* :mod:`~recopt.optimizer.certify`: the global checks (the certificate first);
* :mod:`~recopt.optimizer.diagnose`: what an infeasible problem would need;
* :mod:`~recopt.optimizer.sensitivity`: the optimum's slope in the design limit load;
* :mod:`~recopt.optimizer.result`: :class:`OptimizationResult`;
* :mod:`~recopt.optimizer.solve`: :func:`optimize`, :func:`optimize_stages`.

Only the constants are imported with the package (the CLI builds its choices from them);
the rest on first use.
"""

from recopt.optimizer.constants import (
    ALPHA_MAX,
    CERTIFY_RTOL,
    CHECK_MODES,
    DEFAULT_TIME_LIMIT,
    ENVELOPE_RTOL,
    FEASIBILITY_RTOL,
    FREE_VARIABLES,
    OBJECTIVE_KINDS,
    OBJECTIVES,
)

__all__ = [
    "OBJECTIVES",
    "OBJECTIVE_KINDS",
    "FREE_VARIABLES",
    "ALPHA_MAX",
    "FEASIBILITY_RTOL",
    "CHECK_MODES",
    "CERTIFY_RTOL",
    "ENVELOPE_RTOL",
    "DEFAULT_TIME_LIMIT",
    "OptimizationResult",
    "optimize",
    "optimize_stages",
    "optimize_many",
    "optimize_columns",
    "check_value",
    "baseline_design",
    "baseline_refs",
    "ideal_row",
    "clear_cache",
    "solver_cache_size",
]

#: public name -> the module that defines it (imported on first use)
_LAZY = {
    "OptimizationResult": "result", "baseline_refs": "result",
    "optimize": "solve", "optimize_stages": "solve", "ideal_row": "solve",
    "optimize_many": "interior", "optimize_columns": "interior",
    "check_value": "certify", "baseline_design": "baseline",
    "clear_cache": "engine", "solver_cache_size": "engine",
}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
