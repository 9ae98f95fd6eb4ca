"""simulate(d, inflation=True, fill_constant=8, fill_exponent=2) flew the inflation
model's fills and ignored the two given, while its settings showed fill_constant 8 and
fill_exponent 2 beside the model's fill_constant = 14: the same flight as without them.
The CLI refuses the pair (--fill-constant beside an [inflation] table); so does simulate."""

import pytest

import recopt
from helpers import problem


@pytest.fixture(scope="module")
def rpv_design():
    return recopt.design(problem("rpv_class1"))


@pytest.mark.parametrize("kwargs, key", [({"fill_constant": 8.0}, "fill_constant"),
                                         ({"fill_exponent": 2.0}, "fill_exponent")],
                         ids=["constant", "exponent"])
def test_a_fill_beside_the_inflation_model_is_refused(rpv_design, kwargs, key):
    with pytest.raises(recopt.ProblemError, match=rf"^{key} = .*: not with inflation, whose "
                                                  r"model's fills are flown"):
        recopt.simulate(rpv_design, inflation=True, **kwargs)


def test_the_inflation_model_alone_is_flown(rpv_design):
    r = recopt.simulate(rpv_design, inflation=True, fill_constant=0)
    assert r.settings["inflation"] and r.settings["fill_constant"] is None
