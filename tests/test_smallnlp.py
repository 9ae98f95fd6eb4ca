"""The in-process interior point of the small payload-drag / canopy structures
(recopt.optimizer.smallnlp): the default call's solver there, against IPOPT on the same NLP.

Reference: IPOPT (solver="ipopt") on the same single-shooting NLP, both stopping at ~1e-8 of
the scaled objective, so their optima agree to 1e-7 (observed: 2e-8 at most) where both
find the same local optimum; the default call's answer is also certified by the global
check (the DP), which compares at CERTIFY_RTOL.
"""

import random

import pytest

from helpers import problem, without_pair_bound
from recopt.optimizer import CERTIFY_RTOL, optimize, smallnlp

#: agreement of two solvers of one NLP, each to ~1e-8 of the scaled objective
_SOLVERS_RTOL = 1e-7


def _random_problems(count, seed=0):
    """(problem, N) pairs: the crew escape drogue (payload drag) and the RPV (existing
    canopy, some with payload drag) with random q0, weight, payload and canopy areas."""
    rng = random.Random(seed)
    out = []
    while len(out) < count:
        n = rng.randint(2, smallnlp.MAX_STAGES)
        if rng.random() < 0.5:
            p = problem("crew_escape").with_values(
                deployment_q=rng.uniform(700.0, 1500.0), payload_drag_area=rng.uniform(1.0, 9.0),
                weight=rng.uniform(300.0, 500.0), max_operating_stages=n)
        else:
            values = dict(deployment_q=rng.uniform(250.0, 500.0),
                          final_drag_area=rng.uniform(80.0, 130.0), max_operating_stages=n)
            if rng.random() < 0.5:
                values["payload_drag_area"] = rng.uniform(0.5, 5.0)
            p = problem("rpv_class1").with_values(**values)
        out.append((p, n))
    return out


@pytest.mark.parametrize("name, values, n", [
    ("rpv_class1", {"deployment_q": 360.0}, 3),  # the existing 100 ft^2 canopy last
    ("crew_escape", {}, 2),  # payload drag, DAR and final q active
])
@pytest.mark.parametrize("objective", ["altitude", "time", "weighted"])
def test_the_default_call_is_the_interior_point_and_agrees_with_ipopt(name, values, n,
                                                                      objective):
    p = problem(name).with_values(**values)
    ours = optimize(p, objective, stages=n)
    ipopt = optimize(p, objective, stages=n, solver="ipopt")
    assert ours.solver == "interior" and ours.success and ipopt.success, ours.message
    assert ours.value == pytest.approx(ipopt.value, rel=_SOLVERS_RTOL), \
        f"interior {ours.value!r} vs IPOPT {ipopt.value!r}"
    # the canopy bound answers altitude and time on the RPV (no payload drag), the
    # two-stage bound on the crew escape (N = 2), the DP the weighted objective
    by = "bound" if objective != "weighted" else "dp"
    assert ours.certified is True and ours.certified_by == by, ours.check.get("message")
    assert {a["key"] for a in ours.active} == {a["key"] for a in ipopt.active}
    for mine, theirs in zip(sorted(ours.active, key=lambda a: a["key"]),
                            sorted(ipopt.active, key=lambda a: a["key"])):
        if theirs["cost"] is not None:  # multipliers of the same NLP, to its tolerance
            assert mine["cost"] == pytest.approx(theirs["cost"], rel=1e-5), mine["key"]


@pytest.mark.slow
def test_random_small_structures_agree_with_ipopt():
    """On random payload-drag / canopy problems the default call answers as IPOPT does:
    the same status, the same optimum, certified; the interior point answers most."""
    answered = 0
    for p, n in _random_problems(40, seed=3):
        for objective in ("altitude", "time"):
            ours = optimize(p, objective, stages=n, diagnose=False)
            ipopt = optimize(p, objective, stages=n, diagnose=False, solver="ipopt")
            assert ours.status == ipopt.status, (p.deployment_q, n, ours.message)
            if not ipopt.success:
                continue
            answered += ours.solver == "interior"
            assert ours.value == pytest.approx(ipopt.value, rel=CERTIFY_RTOL), \
                (p.deployment_q, n, objective, ours.value, ipopt.value)
            assert ours.certified is True, ours.check.get("message")
    assert answered >= 30, f"the interior point answered only {answered} calls"


def test_an_answer_short_of_convergence_goes_to_fatrop(monkeypatch):
    """Nothing short of a converged answer meeting every row is returned: with rows judged
    against an impossible tolerance the call is FATROP's, with the same optimum."""
    p = problem("crew_escape")
    ours = optimize(p, "altitude", stages=2, check=False)
    monkeypatch.setattr(smallnlp, "ROW_TOLERANCE", -1.0)
    general = optimize(p, "altitude", stages=2, check=False)
    assert ours.solver == "interior" and general.solver == "fatrop"
    assert general.value == pytest.approx(ours.value, rel=_SOLVERS_RTOL)


def test_an_infeasible_problem_is_answered_as_before():
    """A time limit below the ideal N -> infinity time (Sec. IV.B, a true lower bound):
    whatever the interior point returns, the call is infeasible, as FATROP's is."""
    p = problem("crew_escape").with_values(max_time=0.5)
    ours = optimize(p, "altitude", stages=2, diagnose=False)
    fatrop = optimize(p, "altitude", stages=2, diagnose=False, solver="fatrop")
    assert ours.status == fatrop.status == "infeasible" and not ours.success


@pytest.mark.parametrize("objective, n", [("cutter_time", 2), ("q0", 2), ("altitude", 7)])
def test_other_structures_are_not_solved_here(objective, n):
    """An epigraph variable (cutter_time), a free q0, or N above MAX_STAGES: the general
    path."""
    p = problem("crew_escape").with_values(max_operating_stages=None)
    r = optimize(p, objective, stages=n, check=False, diagnose=False)
    assert r.solver != "interior"


def test_multistart_after_the_interior_point_runs_fatrop(monkeypatch):
    """Where no global method decides (the DP and the two-stage bound made inapplicable
    here), the multi-start
    evidence re-solves the structure from its starts by FATROP (the interior point starts
    from the baseline only), and finds nothing better than the interior point's optimum."""
    from recopt.optimizer import certify

    monkeypatch.setattr(certify, "dp_check", lambda *args, **kwargs: (None, "n/a", None))
    without_pair_bound(monkeypatch)
    r = optimize(problem("crew_escape"), "altitude", stages=2, diagnose=False)
    assert r.solver == "interior" and r.success
    assert r.check["name"] == "multistart" and r.certified is None, r.check
    assert r.check["method"].startswith("multi-start FATROP"), r.check["method"]
    assert r.check["converged_starts"] >= 1
    assert r.check["value"] == pytest.approx(r.value, rel=CERTIFY_RTOL)


@pytest.mark.slow  # 4 x 20 solves
def test_calls_from_several_threads_get_their_own_answers():
    """The interior point's Functions are called through buffers one set per thread
    (recopt.optimizer.graph.BufferedCall): four threads get the answers of the same calls
    made one after another (the same Functions, so equal to the last bit)."""
    import concurrent.futures

    base = problem("crew_escape")
    problems = [base.with_values(weight=base.weight * (0.95 + 0.005 * i)) for i in range(20)]

    def answer(p):
        r = optimize(p, "altitude", stages=2, check=False, diagnose=False)
        return r.solver, r.status, tuple(r.design.stages.alpha)

    want = [answer(p) for p in problems]
    assert all(w[0] == "interior" and w[1] == "optimal" for w in want), want

    def wrong(_):
        return sum(answer(p) != w for p, w in zip(problems, want))

    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        assert list(pool.map(wrong, range(4))) == [0] * 4


@pytest.mark.parametrize("q0, n", [(300.0, 3), (200.0, 2)])
# each objective builds its own programs and IPOPT solver (about a CPU second): the quick
# loop keeps the time objective's cases
@pytest.mark.parametrize("objective", [pytest.param("altitude", marks=pytest.mark.slow), "time",
                                       pytest.param("weighted", marks=pytest.mark.slow)])
def test_an_active_cutter_limit_is_solved_here_and_agrees_with_ipopt(q0, n, objective):
    """No payload drag, no canopy, a cutter limit (the compiled convex program does not take
    it): the interior point answers, with the limit active (0.9 of the cutter time of the
    optimum without it), as IPOPT does on the same NLP."""
    free = problem("rpv_class1").with_values(final_drag_area=None, deployment_q=q0,
                                             max_cutter_time=None)
    unlimited = optimize(free, objective, stages=n, check=False, diagnose=False)
    p = free.with_values(max_cutter_time=0.9 * unlimited.design.cutter_time)
    ours = optimize(p, objective, stages=n, diagnose=False)
    ipopt = optimize(p, objective, stages=n, diagnose=False, solver="ipopt")
    assert ours.solver == "interior" and ours.success and ipopt.success, ours.message
    assert ours.value == pytest.approx(ipopt.value, rel=_SOLVERS_RTOL), \
        f"interior {ours.value!r} vs IPOPT {ipopt.value!r}"
    assert "max_cutter_time_1" in {a["key"] for a in ours.active}
    assert {a["key"] for a in ours.active} == {a["key"] for a in ipopt.active}
    assert ours.certified is ipopt.certified, (ours.check.get("message"),
                                               ipopt.check.get("message"))
