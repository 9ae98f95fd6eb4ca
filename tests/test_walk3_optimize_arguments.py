"""optimize()'s arguments from Python: weights that are not two numbers, free = None,
solver_options that are not a dict raised bare TypeError / ValueError; an unknown
CasADi option a RuntimeError with a page of option names; final_canopy = "no" was
taken as True (bool of a string). Each is now refused by name."""

import pytest

import recopt
from helpers import problem


@pytest.fixture(scope="module")
def rpv():
    return problem("rpv_class1")


@pytest.mark.parametrize("kwargs, match", [
    ({"objective": "weighted", "weights": {"altitude": 1.0}},
     r"^--weights = \{'altitude': 1\.0\}: two numbers WT,WZ >= 0"),
    ({"objective": "weighted", "weights": ("a", "b")}, r"^--weights = .*: two numbers"),
    ({"free": None}, r"^--free = None: a comma list \(or a sequence\) of alpha"),
    ({"solver_options": "ipopt.max_iter=5"}, r"^solver_options = .*: a dict of CasADi/IPOPT"),
    ({"final_canopy": "no"}, r"^.*final_canopy = 'no': None \(the problem's\), True or False"),
], ids=["weights-dict", "weights-words", "free-None", "options-str", "canopy-str"])
def test_a_bad_argument_is_refused_by_name(rpv, kwargs, match):
    kwargs = {"objective": "q0", **kwargs}
    with pytest.raises(recopt.ProblemError, match=match):
        recopt.optimize(rpv, kwargs.pop("objective"), **kwargs)


def test_an_option_casadi_does_not_know_is_named(rpv):
    with pytest.raises(recopt.ProblemError, match=r"^solver_options = .*: CasADi knows no "
                                                  r"option 'no_such_option' of "):
        recopt.optimize(rpv, "q0", solver_options={"no_such_option": 1})
