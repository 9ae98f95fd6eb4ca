"""``recopt optimize --robust P``: designs whose limits hold with probability >= P."""

import json

import pytest

from helpers import problem, problem_path
from recopt.cli import main
from recopt.montecarlo import run_montecarlo
from recopt.montecarlo.dispersions import read_dispersions
from recopt.montecarlo.robust import robust_optimize

RPV = problem_path("rpv_class1")
DISPERSIONS = {"cutter_time": 0.05, "drag_area": 0.03, "shock_factor": 0.05, "weight": 0.01}


@pytest.fixture(scope="module")
def robust():
    p = problem("rpv_class1")
    return p, robust_optimize(p, 0.99865, read_dispersions(DISPERSIONS), "q0", samples=20000,
                              seed=0, check="none")


def test_robust_design_holds_its_probability_in_its_own_monte_carlo(robust):
    p, r = robust
    assert r.success and r.status == "robust", r.message
    # a Monte Carlo of its own (another seed than the iterations' and the check's):
    # the loads exceed DLL in at most 1 - P = 0.135 % of the flights, within the Wilson
    # interval
    mc = run_montecarlo(r.design, read_dispersions(DISPERSIONS), samples=20000, seed=424242,
                        workers=0, end_q=p.final_q)
    lo, _ = mc.any_exceed["p_exceed_ci"]
    assert lo <= 1 - 0.99865, mc.any_exceed
    for name in ("max_altitude_loss", "final_altitude", "final_q"):
        assert mc.limits[name]["p_exceed_ci"][0] <= 1 - 0.99865, (name, mc.limits[name])
    assert r.check["met"] and r.check["p_exceed_ci"][0] <= r.check["target"]


def test_price_of_robustness_and_the_true_limits(robust):
    p, r = robust
    price = r.price()
    # the nominal optimum is the README's 374.47 psf (Sec. IV.A question); margins cost q0
    assert price["q0"]["nominal"] == pytest.approx(374.47, abs=0.01)
    assert price["q0"]["robust"] < price["q0"]["nominal"]
    # the robust design is evaluated against the true problem: feasible with margin
    assert r.design.problem is p and r.design.feasible
    assert max(r.design.stages.load) < p.design_limit_load
    # the fixed point: the last iteration's quantiles are at their limits (0.1 %)
    last = r.iterations[-1]["quantiles"]
    assert all(abs(q - 1.0) <= 1e-3 for q in last.values()), last
    assert len(r.iterations) <= 8


def test_robust_cli_json_and_bad_input(tmp_path, capsys):
    disp = tmp_path / "d.toml"
    disp.write_text("[dispersions]\ncutter_time = 0.05\nshock_factor = 0.03\n")
    code = main(["optimize", str(RPV), "--objective", "q0", "--robust", "0.99",
                 "--dispersions", str(disp), "--robust-samples", "5000", "--check", "none",
                 "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["robust"]["status"] == "robust"
    assert set(out["robust"]["price"]) == {"q0", "altitude_loss", "total_time"}
    assert out["design"]["q0"] < out["nominal"]["q0"]
    for argv in (["--robust", "1.5", "--dispersions", str(disp)],  # not a probability
                 ["--robust", "0.99"],  # no dispersions
                 ["--robust", "0.99", "--dispersions", str(disp), "--model", "trajectory"]):
        code = main(["optimize", str(RPV), "--objective", "q0", *argv])
        captured = capsys.readouterr()
        assert code == 2 and captured.out == "" and captured.err.count("\n") == 1, argv
        assert "--robust" in captured.err
