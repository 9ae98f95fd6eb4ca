"""The stage counts of Eq. (20) belong to the problem: a design made from alphas (an
optimum, an evaluation) reports the same ones as the procedure's design."""

import math

import recopt
from helpers import problem


def test_an_optimum_reports_the_problems_stage_counts():
    # crew escape, objective altitude: an optimum, not the baseline (the README's example)
    p = problem("crew_escape")
    r = recopt.optimize(p, "altitude")
    d = recopt.design(p)
    assert r.design is not r.baseline
    assert (r.design.required_stages, r.design.minimum_stages) == (d.required_stages,
                                                                   d.minimum_stages)
    assert math.isfinite(r.design.required_stages) and r.design.minimum_stages >= 1


def test_an_evaluation_reports_the_problems_stage_counts():
    p = problem("low_g")
    d = recopt.design(p)
    e = recopt.evaluate(p, d.q0, list(d.stages.alpha))
    assert (e.required_stages, e.minimum_stages) == (d.required_stages, d.minimum_stages)
    assert e.to_dict()["required_operating_stages"] == d.to_dict()["required_operating_stages"]
