"""The constraint rows judged from a structure's template (recopt.procedure.verdicts.Judged)
give exactly the Constraint objects and the verdict of building every row and judging it
(the reference below: constraint_rows, one Constraint per row, meets_constraints), on any
design, feasible or not, with values that are not finite numbers; a design whose
constraints are deferred reads, copies and pickles them as an eager one."""

from __future__ import annotations

import copy
import math
import pickle

from hypothesis import given, settings
from hypothesis import strategies as st

from helpers import examples, problem
from recopt import design
from recopt.optimizer.constants import FEASIBILITY_RTOL
from recopt.optimizer.result import meets_constraints
from recopt.procedure import evaluate
from recopt.procedure.verdicts import (
    Constraint,
    Judged,
    constraint_rows,
    unbounded_verdict,
    undefined_stage,
)
from recopt.util.finite import is_finite

PROBLEMS = {
    "low_g": problem("low_g"),
    "low_g_no_final_altitude": problem("low_g").with_values(final_altitude=None),
    "crew_escape": problem("crew_escape"),
    "rpv_class1": problem("rpv_class1"),
    # every limit constraint_rows knows, so that every kind of row is judged
    "limits": problem("rpv_class1").with_values(max_cutter_time=3.0, max_time=40.0,
                                               max_altitude_loss=9000.0,
                                               max_operating_stages=4,
                                               max_parachute_stages=2),
}


def reference(d) -> list:
    """The constraints as they were built before the template: one per row, the verdict
    of a value that is not a finite number from undefined_stage."""
    out = [Constraint(*row) for row in constraint_rows(d, d.problem)]
    unbounded = None
    for c in out:
        if not is_finite(c.value):
            if unbounded is None:
                s = d.stages
                unbounded = unbounded_verdict(undefined_stage(s.alpha, s.q_terminal,
                                                              s.q_disreef, s.drag_area))
            c.unbounded = unbounded
    return out


def fields(constraints) -> list:
    """Every field of every constraint; NaN made comparable."""
    def same(v):
        return "nan" if isinstance(v, float) and math.isnan(v) else v
    return [{k: same(v) for k, v in vars(c).items()} for c in constraints]


@st.composite
def designs(draw):
    name = draw(st.sampled_from(sorted(PROBLEMS)))
    p = PROBLEMS[name]
    if draw(st.booleans()):  # the report's design, its alphas moved across the slack
        # (the report's designs of these two meet every constraint)
        p = PROBLEMS[draw(st.sampled_from([name, "low_g_no_final_altitude", "crew_escape"]))]
        base = design(p)
        scale = 1.0 + draw(st.sampled_from([0.0, 1e-12, -1e-12, 5e-7, -5e-7, 3e-6, -3e-6]))
        return evaluate(p, base.q0, [a * scale for a in base.stages.alpha], None,
                        base.stages_per_parachute)
    n = draw(st.integers(1, 6))
    alphas = draw(st.lists(st.one_of(st.floats(-0.2, 1.2), st.sampled_from([0.0, 1.0])),
                           min_size=n, max_size=n))
    areas = None
    if draw(st.booleans()):
        # (a given area of exactly 0 divides by zero in the closed form, which the
        # problem file's checks keep out)
        areas = draw(st.lists(st.one_of(st.none(), st.floats(0.01, 400.0),
                                        st.floats(-5.0, -0.01), st.just(math.nan)),
                              min_size=n, max_size=n))
    cuts = sorted(draw(st.sets(st.integers(1, n - 1), max_size=n - 1))) if n > 1 else []
    spp = [b - a for a, b in zip([0, *cuts], [*cuts, n])] if draw(st.booleans()) else None
    return evaluate(p, p.deployment_q, alphas, areas, spp)


@settings(max_examples=examples(300), deadline=None)
@given(designs())
def test_judged_rows_are_the_reference_constraints_and_verdict(d):
    want = reference(d)
    judged = Judged(d)
    assert fields(judged.constraints()) == fields(want)
    assert fields(d.constraints) == fields(want)  # evaluate builds them through it
    for rtol in (FEASIBILITY_RTOL, 0.0, 1e-3):
        d.constraints = want
        assert judged.meets(rtol) == meets_constraints(d, rtol), (rtol, d.stages.alpha)


@settings(max_examples=examples(50), deadline=None)
@given(designs())
def test_deferred_constraints_read_copy_and_pickle_as_eager_ones(d):
    want = fields(d.constraints)
    for make in (lambda x: x, copy.deepcopy, lambda x: pickle.loads(pickle.dumps(x))):
        lazy = evaluate(d.problem, d.q0, d.stages.alpha, None, d.stages_per_parachute,
                        checked=False)
        lazy.stages = d.stages  # the same table (areas included) as the eager design's
        lazy.defer_constraints(Judged(lazy))
        assert fields(make(lazy).constraints) == want
        assert lazy.feasible == d.feasible


def _row(c):
    return (c.name, c.value, c.limit, c.sense, c.met, str(c))


def test_a_deferred_design_reads_copies_and_pickles_as_a_checked_one():
    # design(checked="deferred") (the optimizer's baseline) makes its constraints and its
    # diagnosis on first read: the same as the checked design's, in a copy, in a pickle
    # and in the optimizer's cached baseline (each copy of which makes its own list)
    from recopt.optimizer.baseline import baseline_design, clear_baselines

    for name in ("low_g", "low_g_no_final_altitude", "limits"):
        p = PROBLEMS[name].with_report_procedure()
        checked = design(p)
        n = checked.operating_stages
        for d in (design(p, checked="deferred"),
                  copy.deepcopy(design(p, checked="deferred")),
                  pickle.loads(pickle.dumps(design(p, checked="deferred")))):
            assert [_row(c) for c in d.constraints] == [_row(c) for c in checked.constraints]
            assert [str(x) for x in d.diagnosis] == [str(x) for x in checked.diagnosis], name
            assert d.feasible == checked.feasible
        clear_baselines()
        first = baseline_design(PROBLEMS[name], n)
        first.diagnosis.append("a caller's own line")
        again = baseline_design(PROBLEMS[name], n)
        assert [str(x) for x in again.diagnosis] == [str(x) for x in checked.diagnosis]
        assert [_row(c) for c in again.constraints] == [_row(c) for c in checked.constraints]
