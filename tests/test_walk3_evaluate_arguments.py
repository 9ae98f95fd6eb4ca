"""evaluate() from Python: an argument that is not a number, or not one per stage, is
refused by name (it raised TypeError, ValueError or, for zero drag areas and an infinite
q0, ZeroDivisionError), and a parachute stage of no operating stage is refused by
evaluate and optimize alike. A NaN or a zero area stays a number the constraints judge:
the design is infeasible and its JSON finite."""

import json
import warnings

import pytest

import recopt
from helpers import problem

ALPHAS = [0.77, 0.77, 0.9]


@pytest.fixture(scope="module")
def rpv():
    return problem("rpv_class1")


@pytest.mark.parametrize("args, key", [
    ((748.0, "abc"), "alphas"),
    ((748.0, 0.7), "alphas"),
    ((748.0, [0.7, None, 0.7]), "alphas"),
    (("fast", ALPHAS), "q0"),
    ((None, ALPHAS), "q0"),
    ((748.0, ALPHAS, [1.0, 2.0]), "drag_areas"),
    ((748.0, ALPHAS, ["big", 2.0, 3.0]), "drag_areas"),
    ((748.0, ALPHAS, 5.0), "drag_areas"),
], ids=repr)
def test_an_argument_that_is_not_numbers_per_stage_is_refused_by_name(rpv, args, key):
    with pytest.raises(recopt.ProblemError, match=rf"^{key} = "):
        recopt.evaluate(rpv, *args)


@pytest.mark.parametrize("args", [(float("inf"), ALPHAS), (748.0, ALPHAS, [0, 0, 0]),
                                  (748.0, ALPHAS, [0.0, 30.0, 60.0])], ids=repr)
def test_a_degenerate_design_is_judged_not_a_crash(rpv, args):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy warning either
        d = recopt.evaluate(rpv, *args)
    assert not d.feasible
    json.dumps(d.to_dict(), allow_nan=False)


@pytest.mark.parametrize("spp", [[3, 0], [0, 3], "3", [1.5, 1.5], [True, 2]], ids=repr)
def test_a_parachute_stage_of_no_operating_stage_is_refused(rpv, spp):
    match = r"stages_per_parachute = .*: a list of whole numbers >= 1"
    with pytest.raises(recopt.ProblemError, match=match):
        recopt.evaluate(rpv, 748.0, ALPHAS, stages_per_parachute=spp)
    with pytest.raises(recopt.ProblemError, match=match):
        recopt.optimize(rpv, "altitude", stages_per_parachute=spp)
