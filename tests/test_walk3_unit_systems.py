"""A result's output in a unit system that is not one: Design.to_dict("imperial"),
OptimizationResult.to_dict, SimulationResult.to_dict and .history, and
EnvelopeResult.in_units gave report numbers labelled "imperial" (or None). Each now
refuses it by name."""

import pytest

import recopt
from helpers import problem


@pytest.fixture(scope="module")
def results():
    p = problem("rpv_class1")
    d = recopt.design(p)
    r = recopt.optimize(p, "q0")
    s = recopt.simulate(r.design)
    env = recopt.envelope(p, [("deployment.altitude", [5000.0])], optimal=False)
    return {"Design.to_dict": d.to_dict, "OptimizationResult.to_dict": r.to_dict,
            "SimulationResult.to_dict": s.to_dict, "SimulationResult.history": s.history,
            "EnvelopeResult.in_units": env.in_units}


CALLS = ["Design.to_dict", "OptimizationResult.to_dict", "SimulationResult.to_dict",
         "SimulationResult.history", "EnvelopeResult.in_units"]


@pytest.mark.parametrize("call", CALLS)
@pytest.mark.parametrize("system", ["imperial", None, "SI"], ids=repr)
def test_an_unknown_unit_system_is_refused(results, call, system):
    key = "system" if call == "EnvelopeResult.in_units" else "units"
    with pytest.raises(recopt.ProblemError, match=rf"^{key} = .*: 'report' or 'si'$"):
        results[call](system)


@pytest.mark.parametrize("call", CALLS)
def test_the_two_systems_are_given(results, call):
    for system in ("report", "si"):
        assert results[call](system)
