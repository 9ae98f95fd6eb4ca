"""A design given by its hardware: ``[design] drag_areas = [...]`` with ``cutter_times``.

The closed form flies such a design exactly: each reefed stage lasts until its cutter
fires, so the q at its end is Eq. (43) after that duration (``staging.stage_q_after``)
and its equivalent alpha is Eq. (51) solved for alpha (``staging.stage_alpha_after``).
Checked against the forward equations (Eqs. 43, 45, 51, 55), against the LSODA
simulator and against the problem-file rules.
"""

import json
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from helpers import examples, problem, problem_path
from recopt import design
from recopt.cli import main
from recopt.core import staging
from recopt.problem import ProblemError, problem_from_dict
from recopt.simulator import simulate

AFFDL = problem_path("rpv_class1_affdl")
RHO, G = 0.001967, 32.2


def q_of_time_eq43(q_start, q_terminal, elapsed):
    """q from Eq. (43) as printed (staging.velocity), rho u^2 / 2."""
    u0, ut = math.sqrt(2 * q_start / RHO), math.sqrt(2 * q_terminal / RHO)
    return 0.5 * RHO * staging.velocity(elapsed, u0, ut, G) ** 2


stage = st.tuples(st.floats(20.0, 2000.0), st.floats(0.05, 0.98), st.floats(0.01, 20.0))


@pytest.mark.slow
@settings(max_examples=examples(200), deadline=None)
@given(stage, st.booleans())
def test_inversion_is_the_inverse_of_the_time_equations(case, accelerating):
    q_start, ratio, elapsed = case
    q_terminal = q_start / ratio if accelerating else q_start * ratio
    alpha = staging.stage_alpha_after(q_start, q_terminal, elapsed, RHO, G)
    q_end = staging.stage_q_after(q_start, q_terminal, elapsed, RHO, G)
    assert 0.0 <= alpha <= 1.0
    assume(1.0 - alpha > 1e-12)  # alpha rounds to 1 only for stages of ~30 time constants
    # Eq. (51) forward: a stage of this alpha lasts `elapsed` seconds. Alpha is 1 minus a
    # product of four rounded factors (each a few ulp), so it is exact to ~16 ulp of 1
    # (3.6e-15); Eq. (51)'s -ln(1 - alpha) amplifies that by 1/(1 - alpha): dt within
    # u_T/(2 g) 3.6e-15/(1 - alpha) beyond its own rounding; the altitude of Eq. (55)
    # within q_T/(rho g) times the same.
    dt = staging.stage_time(q_start, q_terminal, alpha, RHO, G)
    u_t = math.sqrt(2 * q_terminal / RHO)
    amplified = 3.6e-15 / (1.0 - alpha)
    assert dt == pytest.approx(elapsed, rel=1e-12, abs=u_t / (2 * G) * amplified)
    # Eq. (5) with that alpha gives the same q, and Eq. (43) as printed gives it too
    # (the printed form divides c e - 1, so its rounding is ~1e-13 for short stages)
    assert float(staging.disreef_q(q_start, q_terminal, alpha)) == pytest.approx(q_end, rel=1e-11)
    assert q_of_time_eq43(q_start, q_terminal, elapsed) == pytest.approx(q_end, rel=1e-10)
    # altitude: the bounded Eq. (45) against Eq. (45) as printed (staging.displacement);
    # both take u_T^2/g times the log of a number near 1 for short stages, exact to a few
    # ulp of 1: within u_T^2/g 1e-15. Against Eq. (55) of the alpha within the amplified
    # bound.
    u0 = math.sqrt(2 * q_start / RHO)
    dz = staging.stage_altitude_after(q_start, q_terminal, elapsed, RHO, G)
    assert staging.displacement(elapsed, u0, u_t, G) == pytest.approx(
        dz, rel=1e-12, abs=u_t**2 / G * 1e-15)
    assert staging.stage_altitude(q_terminal, alpha, RHO, G) == pytest.approx(
        dz, rel=1e-12, abs=q_terminal / (RHO * G) * amplified)


def test_inversion_limits_and_backends():
    # no time elapsed: alpha 0, q unchanged; q_s = q_T: q stays, alpha -> 1 - E
    assert staging.stage_alpha_after(300.0, 100.0, 0.0, RHO, G) == 0.0
    assert staging.stage_q_after(300.0, 100.0, 0.0, RHO, G) == pytest.approx(300.0, rel=1e-15)
    e = math.exp(-2 * G * 3.0 / math.sqrt(2 * 100.0 / RHO))
    assert staging.stage_q_after(100.0, 100.0, 3.0, RHO, G) == pytest.approx(100.0, rel=1e-15)
    assert staging.stage_alpha_after(100.0, 100.0, 3.0, RHO, G) == pytest.approx(1 - e, rel=1e-14)
    # a very long stage ends at its terminal q, finite
    assert staging.stage_q_after(300.0, 100.0, 1e4, RHO, G) == pytest.approx(100.0, rel=1e-14)
    # numpy arrays and CasADi symbols: the same function, the same numbers
    qs, qt, dt = np.array([430.0, 246.5, 90.0]), np.array([167.3, 76.1, 120.0]), np.array(
        [5.6, 6.4, 2.0])
    arr = staging.stage_q_after(qs, qt, dt, RHO, G)
    floats = [staging.stage_q_after(a, b, c, RHO, G) for a, b, c in zip(qs, qt, dt)]
    np.testing.assert_allclose(arr, floats, rtol=1e-15)
    import casadi
    x = casadi.SX.sym("x", 3)
    fn = casadi.Function("f", [x], [staging.stage_q_after(x[0], x[1], x[2], RHO, G),
                                    staging.stage_alpha_after(x[0], x[1], x[2], RHO, G)])
    for a, b, c in zip(qs, qt, dt):
        q_sym, alpha_sym = (float(v) for v in fn([a, b, c]))
        assert q_sym == pytest.approx(staging.stage_q_after(a, b, c, RHO, G), rel=1e-14)
        assert alpha_sym == pytest.approx(staging.stage_alpha_after(a, b, c, RHO, G),
                                          rel=1e-14)


def test_affdl_final_design_flown_by_the_closed_form():
    # Report, Sec. IV.A end: q0 = 430 psf, 26.9 ft^2 for 5.6 s, 59.1 ft^2 for 6.4 s
    d = design(problem("rpv_class1_affdl"))
    assert d.method == "hardware"
    assert d.stages.t[:2] == pytest.approx([5.6, 12.0], rel=1e-12)
    assert d.stages.dt[:2] == pytest.approx([5.6, 6.4], rel=1e-12)
    assert d.final_q == pytest.approx(50.0, rel=1e-12)
    # loads X_S q_start (C_D S)_n: 1.5 x 430 x 26.9 = 17,350.5 lbf by hand, the other two
    # at the q the flight reaches
    s = d.stages
    assert s.load[0] == pytest.approx(1.5 * 430.0 * 26.9, rel=1e-15)
    for n in range(3):
        assert s.load[n] == pytest.approx(1.5 * s.q_start[n] * s.drag_area[n], rel=1e-15)
    # the verdicts as for any design: the closed form's vertical flight at constant
    # density overloads the two reefed stages of a design made for a 25 deg dive
    failed = {(c.name, c.stage) for c in d.constraints if not c.met}
    assert ("design_limit_load", 1) in failed and ("design_limit_load", 2) in failed
    assert ("design_limit_load", 3) not in failed and not d.feasible


def test_hardware_design_equals_the_simulated_flight():
    # LSODA at rtol 1e-10 flies the cutters at 5.6 and 12.0 s and the last stage to q_F;
    # the closed form must agree stage by stage (the simulator's tested accuracy, ~2e-10)
    d = design(problem("rpv_class1_affdl"))
    r = simulate(d, ground=None)  # the closed form flies on below the ground
    for n, st_ in enumerate(r.stages):
        assert st_.t_end == pytest.approx(d.stages.t[n], rel=1e-8)
        assert st_.q_end == pytest.approx(d.stages.q_disreef[n], rel=1e-8)
        assert st_.altitude_loss == pytest.approx(d.stages.z[n], rel=1e-8)


@settings(max_examples=examples(15), deadline=None)
@given(st.floats(150.0, 700.0), st.floats(0.15, 0.6), st.floats(0.4, 0.8),
       st.floats(1.0, 8.0), st.floats(1.0, 8.0))
def test_random_hardware_equals_the_simulated_flight(q0, r1, r2, t1, t2):
    p = problem("rpv_class1_affdl", [("deployment", "dynamic_pressure", q0),
                                     ("design", "drag_areas", [100.0 * r1 * r2, 100.0 * r2, 100.0]),
                                     ("design", "cutter_times", [t1, t1 + t2])])
    d = design(p)
    r = simulate(d, ground=None)  # the closed form flies on below the ground
    assert r.success
    for n, st_ in enumerate(r.stages):
        assert st_.q_end == pytest.approx(d.stages.q_disreef[n], rel=1e-8), n
        assert st_.altitude_loss == pytest.approx(d.stages.z[n], rel=1e-8), n
        assert st_.t_end == pytest.approx(d.stages.t[n], rel=1e-8), n


BASE = {
    "deployment": {"dynamic_pressure": 430.0, "weight": 4500.0, "altitude": 10000.0},
    "final": {"dynamic_pressure": 50.0, "altitude": 3000.0},
    "limits": {"design_limit_load": 16800.0},
    "parachute": {"shock_factor": 1.5},
    "atmosphere": {"density": 0.001967},
}


@pytest.mark.parametrize("design_table, key, says", [
    ({"cutter_times": [5.6, 12.0]}, "cutter_times", "needs [design] drag_areas"),
    ({"drag_areas": [26.9, 59.1, 100.0], "cutter_times": [5.6]}, "cutter_times",
     "2 for the 3 drag areas"),
    ({"drag_areas": [26.9, 59.1, 100.0], "cutter_times": [5.6, 5.0]}, "cutter_times",
     "increase"),
    ({"drag_areas": [26.9, 59.1, 100.0], "cutter_times": [-1.0, 5.0]}, "cutter_times",
     "positive"),
    ({"drag_areas": [26.9, 59.1, 100.0], "cutter_times": ["soon", 5.0]}, "cutter_times", ""),
    ({"drag_areas": [26.9, 59.1, 100.0], "cutter_times": 5.6}, "cutter_times", "a list"),
    ({"drag_areas": [26.9, 59.1, 100.0], "cutter_times": [5.6, 12.0], "alpha": 0.8},
     "alpha", "cutter times fix"),
    ({"drag_areas": [26.9, 59.1, 100.0], "cutter_times": [5.6, 12.0],
      "deployment_q": "alpha"}, "deployment_q", '"given"'),
])
def test_bad_hardware_keys(design_table, key, says):
    with pytest.raises(ProblemError) as info:
        problem_from_dict(dict(BASE, design=design_table))
    assert info.value.key == f"[design] {key}" and says in str(info.value)


def test_cutter_times_with_units_and_the_cli(tmp_path, capsys):
    data = dict(BASE, design={"drag_areas": [26.9, 59.1, 100.0],
                              "cutter_times": ["5600 ms", "0.2 min"]})
    assert problem_from_dict(data).design.cutter_times == pytest.approx((5.6, 12.0))
    code = main(["design", str(AFFDL), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 1 and out["method"] == "hardware"
    assert [s["t"] for s in out["stages"][:2]] == pytest.approx([5.6, 12.0], rel=1e-12)
    code = main(["design", str(AFFDL), "--set", "design.cutter_times=[12.0, 5.6]"])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""
    assert captured.err.count("\n") == 1 and "cutter_times" in captured.err


def test_last_stage_that_never_reaches_final_q_is_diagnosed():
    # W_T / q_F = 90 ft^2: an 80 ft^2 last stage settles at q_T = 56.25 psf > q_F
    p = problem("rpv_class1_affdl", ["design.drag_areas=[26.9, 59.1, 80.0]"])
    d = design(p)
    assert not d.feasible
    assert any("never reaches q_F" in line and "90.00 ft^2" in line for line in d.diagnosis)


def test_optimize_starts_from_the_hardware_design():
    from recopt.optimizer import optimize

    p = problem("rpv_class1_affdl")
    r = optimize(p, "q0", check=False)
    ref = optimize(problem("rpv_class1"), "q0", check=False)
    assert r.baseline.method == "hardware" and r.baseline.q0 == 430.0
    assert r.success and ref.success
    # the same problem (only [design] differs): the same optimum, to the solver's 1e-6
    assert r.value == pytest.approx(ref.value, rel=1e-6)
