"""The small payload-drag / canopy structures' route of ``optimize()`` (solve._small_result)
against the general path it stands in for.

Reference: the general path (recopt.optimizer.solve._solve and _finish: the same
in-process interior point, its design re-evaluated with every constraint made, the global
check's first method that decides) of the same call. The route only skips work (its
result's fields made on first read, the constraints judged without their objects, the
DP's plan kept), so every field and the whole ``--json`` object are the general path's,
exactly: the same solver runs, the same stage table re-evaluates its design and the same
compiled DP chain certifies it. Only wall times differ (masked).
"""

from __future__ import annotations

import re

import pytest

from helpers import problem, without_pair_bound
from recopt.globalcheck import dp_compiled, dp_optimum
from recopt.optimizer import optimize
from recopt.optimizer import solve as solve_module
from recopt.optimizer.constants import ALPHA_MAX
from recopt.util import native

_MS = re.compile(r"\d+\.\d+ ms")


def _masked(result) -> dict:
    """``result.to_dict()`` without its wall times (the check's elapsed, the solve's ms in
    the design's notes, the solver's times)."""
    out = result.to_dict()
    out.get("check", {}).pop("elapsed", None)
    out.pop("solver_stats", None)
    out["notes"] = [_MS.sub("<ms>", n) for n in out.get("notes", [])]
    return out


def _general(monkeypatch, *args, **kwargs):
    """The general path's result of ``optimize(*args, **kwargs)`` (the route turned off)."""
    with monkeypatch.context() as m:
        m.setattr(solve_module, "_small_result", lambda *a: None)
        return optimize(*args, **kwargs)


def _answered(monkeypatch, *args, **kwargs):
    """(``optimize(*args, **kwargs)``, whether the route answered it)."""
    real, answers = solve_module._small_result, []

    def spy(*a):
        out = real(*a)
        answers.append(out is not None)
        return out

    with monkeypatch.context() as m:
        m.setattr(solve_module, "_small_result", spy)
        return optimize(*args, **kwargs), any(answers)


def _compiled_chain(p, n, objective, weights=None):
    """Build the DP's compiled chain for the structure and wait for its C code."""
    dp_optimum(p, n, objective, alpha_max=ALPHA_MAX, weights=weights, compiled="now")
    for fun in dp_compiled._CACHE.values():
        assert fun.native.ready(wait=True), fun.native.reason


_CASES = [("rpv_class1", {"deployment_q": 360.0}, 3), ("crew_escape", {}, 2),
          ("rpv_class1", {"deployment_q": 360.0, "payload_drag_area": 1.0}, 3),
          ("rpv_class1", {"deployment_q": 420.0, "max_operating_stages": 5}, 5),
          ("crew_escape", {"deployment_q": 1000.0, "max_operating_stages": 4}, 4)]


@pytest.mark.parametrize("name, values, n", _CASES)
@pytest.mark.parametrize("objective", ["altitude", "time", "weighted"])
def test_unchecked_calls_are_the_general_paths(monkeypatch, name, values, n, objective):
    p = problem(name).with_values(**values)
    fast, routed = _answered(monkeypatch, p, objective, stages=n, check=False, diagnose=False)
    ref = _general(monkeypatch, p, objective, stages=n, check=False, diagnose=False)
    assert fast.solver == "interior" and routed, "the route did not answer"
    assert _masked(fast) == _masked(ref)
    assert fast.design.constraints == ref.design.constraints


@pytest.mark.slow
@pytest.mark.parametrize("name, values, n, objective", [
    ("crew_escape", {}, 2, "altitude"),  # payload drag (a canopy: the canopy bound answers)
    ("crew_escape", {}, 2, "time"),
])
def test_checked_calls_are_the_general_paths_once_the_dp_is_compiled(monkeypatch, name,
                                                                     values, n, objective):
    if native.compiler() is None or not native.enabled():
        pytest.skip("no C compiler, or compiled code turned off")
    # the two-stage bound answers these first (from the first call): left out, the DP's
    # compiled chain does
    without_pair_bound(monkeypatch)
    p = problem(name).with_values(**values)
    first, routed = _answered(monkeypatch, p, objective, stages=n, diagnose=False)
    assert not routed  # before: the general path
    dp_compiled.clear_cache()
    _compiled_chain(p, n, objective)
    fast, routed = _answered(monkeypatch, p, objective, stages=n, diagnose=False)
    ref = _general(monkeypatch, p, objective, stages=n, diagnose=False)
    assert routed, "the route did not answer"
    assert fast.certified is True and fast.certified_by == "dp"
    assert _masked(fast) == _masked(ref)
    assert fast._context.design is fast.design
    # the numpy passes (the independent reference) certify the same value
    full = optimize(p, objective, stages=n, check="full", diagnose=False)
    assert full.certified is True and full.value == pytest.approx(fast.value, rel=1e-12)


@pytest.mark.parametrize("name, values, n", [
    ("rpv_class1", {"deployment_q": 360.0}, 3),  # the canopy bound
    ("crew_escape", {}, 2),  # the two-stage bound
])
@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_checked_calls_the_canopy_bound_answers_are_the_general_paths(monkeypatch, name,
                                                                      values, n, objective):
    # the proven bounds need no compiled code: the route answers from the first call
    p = problem(name).with_values(**values)
    fast, routed = _answered(monkeypatch, p, objective, stages=n, diagnose=False)
    ref = _general(monkeypatch, p, objective, stages=n, diagnose=False)
    assert routed, "the route did not answer"
    assert fast.certified is True and fast.certified_by == "bound"
    assert _masked(fast) == _masked(ref)
    assert fast._context.design is fast.design


def test_an_infeasible_structure_is_the_general_paths(monkeypatch):
    # no design of two stages meets the canopy's load with this payload: the route
    # answers nothing, and the general path says why
    p = problem("rpv_class1").with_values(deployment_q=400.0, payload_drag_area=2.0)
    r, routed = _answered(monkeypatch, p, "altitude", stages=2, check=False, diagnose=False)
    assert r.status == "infeasible" and not routed
    assert _masked(r) == _masked(_general(monkeypatch, p, "altitude", stages=2, check=False,
                                          diagnose=False))


def test_a_value_the_dp_does_not_certify_goes_to_the_general_path(monkeypatch):
    # the route answers only what the DP certifies: a DP bracket that excludes the value
    # sends the call to the general path, whose check then says so
    # (the name the route calls: solve's own, which patching certify's would not reach)
    p = problem("crew_escape")
    monkeypatch.setattr(solve_module, "compiled_dp_check", lambda *a: None)
    r, routed = _answered(monkeypatch, p, "altitude", stages=2, diagnose=False)
    assert not routed and r.certified is True
