"""recopt: parachute recovery-system design after AFFDL-TR-79-3007, and beyond it.

Quick use::

    import recopt
    problem = recopt.load_problem("problems/rpv_class1.toml")
    d = recopt.design(problem)
    d.table          # pandas DataFrame of the stage table (report units)
    d.feasible, d.violations, d.total_time, d.altitude_loss
    res = recopt.optimize(problem, "altitude")

The names below are loaded on first use (PEP 562), so ``import recopt`` imports no solver,
integrator or plotting library; the packages (:mod:`recopt.core`, :mod:`recopt.optimizer`,
:mod:`recopt.globalcheck`, :mod:`recopt.simulator`, :mod:`recopt.batch`, :mod:`recopt.output`,
:mod:`recopt.cli`) hold the rest.
"""

from recopt.util.lazy import lazy_api as _lazy_api

__version__ = "0.1.0"

# public name -> module that defines it
_API = {
    "Problem": "recopt.problem",
    "RecoptError": "recopt.errors",
    "ProblemError": "recopt.errors",
    "load_problem": "recopt.problem",
    "problem_from_dict": "recopt.problem",
    "Design": "recopt.procedure",
    "Constraint": "recopt.procedure",
    "design": "recopt.procedure",
    "evaluate": "recopt.procedure",
    "stage_count_table": "recopt.procedure",
    "OptimizationResult": "recopt.optimizer",
    "optimize": "recopt.optimizer",
    "optimize_stages": "recopt.optimizer",
    "SimulationResult": "recopt.simulator",
    "simulate": "recopt.simulator",
    "simulate_batch": "recopt.simulator",
    "run_batch": "recopt.batch",
    "envelope": "recopt.batch.envelope",
}

__all__ = [*_API, "__version__"]

#: the packages and modules reached as attributes (``recopt.optimizer.optimize_many``)
#: without their own import; not in ``__all__``, so ``from recopt import *`` imports none
_MODULES = ("core", "errors", "util", "units", "problem", "procedure", "records", "optimizer",
            "trajopt", "inflation", "globalcheck", "simulator", "batch", "montecarlo",
            "output", "cli")

__getattr__, __dir__ = _lazy_api(__name__, {**_API, **{m: f"{__name__}.{m}" for m in _MODULES}},
                                 globals())
