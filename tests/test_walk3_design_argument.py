"""simulate and the Monte Carlo given something other than a Design (the optimizer's
result, the problem, None) refuse it by name instead of failing on an attribute."""

import pytest

import recopt
from helpers import problem
from recopt.montecarlo import nominal_from_design, run_montecarlo


class _NotADesign:
    """What an OptimizationResult looks like to a caller that forgot ``.design``."""

    success = True
    status = "optimal"


CALLS = {
    "simulate": lambda x: recopt.simulate(x),
    "run_montecarlo": lambda x: run_montecarlo(x, samples=10, workers=0),
    "nominal_from_design": lambda x: nominal_from_design(x),
}


@pytest.mark.parametrize("name", CALLS)
@pytest.mark.parametrize("given", [None, "problem", _NotADesign()], ids=["None", "problem",
                                                                         "result"])
def test_a_non_design_is_refused_by_name(name, given):
    if given == "problem":
        given = problem("rpv_class1")
    with pytest.raises(recopt.ProblemError, match=r"^design = .*: a Design: recopt\.design"
                                                  r"\(problem\), .*recopt\.optimize\(\.\.\.\)"
                                                  r"\.design$"):
        CALLS[name](given)
