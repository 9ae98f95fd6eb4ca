"""The API's entry points given something other than a Problem (a path, the file's tables,
None) refuse it by name instead of failing on an attribute deep inside."""

import pytest

import recopt
from helpers import problem
from recopt.montecarlo import nominal_design
from recopt.optimizer import optimize_many

PATH = "problems/rpv_class1.toml"

CALLS = {
    "design": lambda x: recopt.design(x),
    "evaluate": lambda x: recopt.evaluate(x, 748.0, [0.7, 0.7, 0.7]),
    "stage_count_table": lambda x: recopt.stage_count_table(x),
    "optimize": lambda x: recopt.optimize(x, "altitude"),
    "optimize_stages": lambda x: recopt.optimize_stages(x, "altitude"),
    "envelope": lambda x: recopt.envelope(x, [("deployment.altitude", [5000.0])]),
    "nominal_design": lambda x: nominal_design(x),
}


@pytest.mark.parametrize("name", CALLS)
@pytest.mark.parametrize("given", [PATH, None, {"deployment": {}}], ids=["path", "None", "dict"])
def test_a_non_problem_is_refused_by_name(name, given):
    with pytest.raises(recopt.ProblemError, match=r"^problem = .*: a Problem: "
                                                  r"recopt\.load_problem\(path\)"):
        CALLS[name](given)


def test_optimize_many_names_the_entry_that_is_not_a_problem():
    p = problem("rpv_class1")
    with pytest.raises(recopt.ProblemError, match=r"^problems\[1\] = 'problems/x\.toml': "
                                                  r"a Problem"):
        optimize_many([p, "problems/x.toml"], "altitude")
