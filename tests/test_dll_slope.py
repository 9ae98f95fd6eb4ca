"""The optimum's slope in the design limit load, beside the rows' multiplier costs.

The DLL bounds each opening load and also sizes the load-limited drag areas (Eq. 16), so
no opening-load row's multiplier is d(objective*)/d(DLL): on the RPV (objective q0) the
stage-3 row's cost is 0.0094 psf per lbf while the optimum moves 0.0353 psf per lbf.
"""

import json

import pytest

import recopt
from helpers import cli
from recopt.optimizer.sensitivity import DLL_STEP, limit_load_slope

RPV = "problems/rpv_class1.toml"


def _q0_at(dll):
    p = recopt.load_problem(RPV, overrides=[f"limits.design_limit_load={dll}"])
    return recopt.optimize(p, "q0", check=False).value


def test_slope_matches_the_file_level_difference():
    p = recopt.load_problem(RPV)
    r = recopt.optimize(p, "q0", check=False)
    s = limit_load_slope(p, r)
    # independent of the module: the whole call from the problem file at DLL +- 1 %;
    # the two steps' central differences differ by O(h^2): 3e-6 relative measured
    # between h = 1e-2 and 1e-3, so 1e-4 bounds it with room for the solver's 1e-9
    h = 0.01 * p.design_limit_load
    file_slope = (_q0_at(p.design_limit_load + h) - _q0_at(p.design_limit_load - h)) / (2 * h)
    assert s["slope"] == pytest.approx(file_slope, rel=1e-4)
    assert s["step"] == pytest.approx(DLL_STEP * p.design_limit_load)
    # the stage-3 opening-load row's cost is that row's bound alone: a quarter of it
    row = next(a for a in r.active if a["key"] == "design_limit_load_3")
    assert row["cost"] < 0.5 * s["slope"]


def test_no_slope_without_an_optimum():
    p = recopt.load_problem(RPV)
    r = recopt.optimize(p, "altitude", check=False)  # the RPV cannot meet 7,000 ft at 748 psf
    assert not r.success
    assert limit_load_slope(p, r) is None


def test_cli_text_and_json_carry_the_slope():
    run = cli("optimize", RPV, "--objective", "q0", "--no-check", "--json")
    assert run.returncode == 0
    entry = json.loads(run.stdout)["design_limit_load_slope"]
    assert entry["unit"] == "psf per lbf"
    assert entry["slope"] == pytest.approx(0.5 * (entry["raising"] + entry["lowering"]))
    out = cli("optimize", RPV, "--objective", "q0", "--no-check").stdout
    assert "(this row's bound alone)" in out
    assert f"d objective / d DLL = {entry['slope']:+.4g} psf per lbf" in out
