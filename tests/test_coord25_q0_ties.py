"""Objective q0: of the designs at the largest q0, the one of least altitude loss, where it
keeps the q0 solve's margin of the last canopy's terminal q below q_F.

The largest q0 often leaves alphas free (an existing canopy that opens at the DLL: its
alpha only moves where the flight ends); the q0 solve then stops anywhere in that set.
"""

import pytest

from helpers import problem
from recopt.optimizer import optimize
from recopt.problem import problem_from_dict

# an ASPIRE-like supersonic test of one disk-gap-band canopy (the walkthrough's probe):
# its largest q0 is where the canopy's opening load reaches the DLL, whatever its alpha
_PROBE = {
    "deployment": {"dynamic_pressure": "932 Pa", "weight": "1200 lbf", "altitude": "124000 ft"},
    "final": {"dynamic_pressure": 1.0, "altitude": 0.0},
    "limits": {"design_limit_load": "70000 lbf", "max_operating_stages": 1},
    "parachute": {"shock_factor": 1.4, "final_drag_area": "225 m^2"},
    "atmosphere": {"density": "mean"},
}


def test_a_q0_optimum_loses_no_more_altitude_than_the_baseline_at_that_q0():
    r = optimize(problem_from_dict(_PROBE), "q0")
    assert r.success and r.certified
    # the baseline is a design at the same q0 (the equal-alpha one, q0 backed off to the
    # canopy's opening at the DLL), so the least altitude loss there is at most its own;
    # 1e-6: the re-evaluation's relative feasibility slack (FEASIBILITY_RTOL), beyond the
    # solvers' 1e-8 in q0
    assert r.baseline.q0 == pytest.approx(r.value, rel=1e-6)
    assert r.design.altitude_loss <= r.baseline.altitude_loss * (1 + 1e-6)
    assert any("less altitude than the q0 solve's" in n for n in r.design.notes), r.design.notes


def test_the_q0_design_is_the_certified_altitude_optimum_at_that_q0():
    p = problem("rpv_class1")
    r = optimize(p, "q0", stages=2)
    assert r.success and r.design.q0 == r.value
    # independently: the altitude optimum at q0 fixed there, globally checked
    at = optimize(p.with_values(deployment_q=r.value), "altitude", stages=2)
    assert at.success and at.certified
    # the solvers' tolerance, 1e-8 relative, on either side; 1e-6 as above
    assert r.design.altitude_loss == pytest.approx(at.value, rel=1e-6)
    assert r.design.feasible


def test_a_least_loss_design_that_spends_the_terminal_q_margin_is_not_taken():
    """The sounding-rocket dart of tests/test_walk4_robust_iterations.py: at its largest q0
    (5,620 psf) the least altitude loss (9,331 ft against the q0 solve's 11,887) ends on a
    last canopy of terminal q 0.969 psf, 3 % below q_F, where the q0 solve's design has
    more room; a Monte Carlo of the former has most flights never reach q_F."""
    import tomllib

    from test_walk4_robust_iterations import DART

    p = problem_from_dict(tomllib.loads(DART))
    r = optimize(p, "q0", check=False)
    tie = optimize(p.with_values(deployment_q=r.value), "altitude",
                   stages=r.design.operating_stages,
                   stages_per_parachute=r.design.stages_per_parachute, check=False)
    assert tie.success and tie.design.altitude_loss < r.design.altitude_loss
    assert tie.design.stages.q_terminal[-1] > r.design.stages.q_terminal[-1]
    assert not any("less altitude than the q0 solve's" in n for n in r.design.notes)
