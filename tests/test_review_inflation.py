"""Review: the inflation's opening loads against its own equations integrated here.

docs/inflation.md, "Opening loads from the inflation": vertical, constant density, the drag area
S_prev + (C_k S_n - S_prev) (t/t_f)^j over the fill, then back to S_n over t_k, and
dV/dt = g - g q ((C_D S)(t) + (C_D S)_M/S) / W_T; the load is the peak of
q ((C_D S)(t) + (C_D S)_M/S). The reference integrates that speed equation with scipy's
LSODA at rtol 1e-12 and finds the peak by a bounded scalar search on the dense output
around the largest of 4,001 samples per piece (the interpolant's error is of the order of
the integrator's tolerance). The tolerance, 1e-7, is ten times the 1e-8 that the 1e-6
accuracy claim of docs/inflation.md leaves room for and a hundred times the largest gap
measured on these cases (5e-8 with sampled peaks only, 02:45 UTC).
"""

import math

import numpy as np
import pytest

from helpers import cli, problem_path
from recopt.errors import ProblemError
from recopt.inflation import fill_opening, marching

G = 32.2


def reference_peak(speed, previous, steady, fill_time, exponent, weight, density,
                   payload=0.0, overinflation=1.0, overinflation_time=0.0):
    from scipy.integrate import solve_ivp
    from scipy.optimize import minimize_scalar

    def area(t):
        if t <= fill_time:
            return previous + (overinflation * steady - previous) * (t / fill_time) ** exponent
        if overinflation_time > 0.0 and t <= fill_time + overinflation_time:
            return steady * (overinflation + (1.0 - overinflation)
                             * (t - fill_time) / overinflation_time)
        return steady

    mass = weight / G
    pieces = [(0.0, fill_time)]
    if overinflation > 1.0 and overinflation_time > 0.0:
        pieces.append((fill_time, fill_time + overinflation_time))
    v, best = speed, 0.0
    for a, b in pieces:
        sol = solve_ivp(lambda t, y: [G - 0.5 * density * y[0] ** 2 * (area(t) + payload) / mass],
                        (a, b), [v], method="LSODA", rtol=1e-12, atol=1e-10, dense_output=True)

        def force(t, sol=sol):
            return 0.5 * density * sol.sol(t)[0] ** 2 * (area(t) + payload)

        ts = np.linspace(a, b, 4001)
        forces = 0.5 * density * sol.sol(ts)[0] ** 2 * (np.vectorize(area)(ts) + payload)
        k = int(np.argmax(forces))
        lo, hi = ts[max(k - 1, 0)], ts[min(k + 1, ts.size - 1)]
        refined = minimize_scalar(lambda t: -force(t), bounds=(lo, hi), method="bounded",
                                  options={"xatol": 1e-12 * (b - a)})
        best = max(best, forces[k], -refined.fun)
        v = sol.y[0, -1]
    return best


def _cases(count):
    rng = np.random.default_rng(20261218)
    for _ in range(count):
        steady = rng.uniform(5.0, 150.0)
        overinflation = float(rng.choice([1.0, 1.3]))
        yield dict(speed=rng.uniform(200.0, 900.0), steady=steady,
                   previous=steady * rng.uniform(0.0, 0.8) if rng.random() < 0.5 else 0.0,
                   fill_time=rng.uniform(0.05, 3.0), exponent=float(rng.choice([0.5, 1, 2, 3])),
                   weight=rng.uniform(300.0, 8000.0), density=rng.uniform(0.0012, 0.0024),
                   payload=float(rng.choice([0.0, 7.0])), overinflation=overinflation,
                   overinflation_time=float(rng.choice([0.0, 0.2])) if overinflation > 1 else 0.0)


@pytest.mark.parametrize("case", list(_cases(12)), ids=lambda c: f"tf{c['fill_time']:.2f}")
def test_fill_peak_against_its_equations_integrated_here(case):
    c = dict(case)
    load, _, _ = fill_opening(c.pop("speed"), 5000.0, c.pop("previous"), c.pop("steady"),
                              c.pop("fill_time"), c.pop("exponent"), weight=c.pop("weight"),
                              gravity=G, density=c.pop("density"),
                              payload_drag_area=c.pop("payload"),
                              overinflation=c.pop("overinflation"),
                              overinflation_time=c.pop("overinflation_time"))
    ref = reference_peak(**case)
    assert load == pytest.approx(ref, rel=1e-7), f"expected {ref:.10g} within 1e-7, got {load:.10g}"


# the RPV's 100 ft^2 canopy opening from zero at q0 = 385 psf: V_t = 214 ft/s, so
# g t_f / V_t = 0.15 t_f; 24 fixed steps were 2.7e-7 low at 10 s, 4.5e-6 at 30 s, 1.7e-4 at
# 100 s and 9 % at 1,000 s
RPV_SPEED = math.sqrt(2 * 385.0 / 0.001967)
RPV_FLIGHT = (4500.0, G, 0.001967, 0.0)


def _rpv_fill(fill_time):
    return fill_opening(RPV_SPEED, 10000.0, 0.0, 100.0, fill_time, 1.0, weight=4500.0,
                        gravity=G, density=0.001967)[0]


@pytest.mark.parametrize("fill_time", [
    10.0, pytest.param(30.0, marks=pytest.mark.slow), pytest.param(100.0, marks=pytest.mark.slow),
    # the longest fill of this canopy that is marched (more is refused, below)
    pytest.param(marching.longest(100.0, 1.0, RPV_FLIGHT), marks=pytest.mark.slow)])
def test_long_fill_keeps_the_stated_accuracy(fill_time):
    ref = reference_peak(RPV_SPEED, 0.0, 100.0, fill_time, 1.0, 4500.0, 0.001967)
    load = _rpv_fill(fill_time)
    assert load == pytest.approx(ref, rel=1e-7), f"expected {ref:.10g} within 1e-7, got {load:.10g}"


@pytest.mark.slow
def test_long_ramp_down_keeps_the_stated_accuracy():
    # the ramp-down after a 1.3 over-inflation, 40 s long (g t_k / V_t = 6.9 at C_k S_n)
    case = dict(speed=RPV_SPEED, previous=0.0, steady=100.0, fill_time=0.5, exponent=1.0,
                weight=4500.0, density=0.001967, overinflation=1.3, overinflation_time=40.0)
    c = dict(case)
    load, _, _ = fill_opening(c.pop("speed"), 10000.0, c.pop("previous"), c.pop("steady"),
                              c.pop("fill_time"), c.pop("exponent"), gravity=G, **c)
    ref = reference_peak(**case)
    assert load == pytest.approx(ref, rel=1e-7), f"expected {ref:.10g} within 1e-7, got {load:.10g}"


def test_fill_longer_than_its_steps_is_refused():
    # 1,536 steps of at most 1/32 of g / V_t: 48 V_t / g, V_t = sqrt(2 W / (rho S)) = 213.9
    # ft/s, so 318.86 s (the message's 6 digits); 1e-8: kappa is read from the simulator's
    # rates as g minus dV/dt at V = 1, a difference 7e-6 of g that keeps about 9 digits
    longest = 48.0 * math.sqrt(2.0 * 4500.0 / (0.001967 * 100.0)) / G
    assert marching.longest(100.0, 1.0, RPV_FLIGHT) == pytest.approx(longest, rel=1e-8)
    with pytest.raises(ProblemError, match=r"^fill_time = .*at most 318\.863 s") as err:
        _rpv_fill(longest * 1.001)
    assert "allowed" in str(err.value)


def test_problem_with_a_fill_too_long_is_bad_input():
    # n = 1e5 makes the RPV's first fill last about 1,600 s: one line naming the key, its
    # value and what is allowed, exit 2, nothing on stdout
    out = cli("design", str(problem_path("rpv_class1")), "--set",
              'parachute.shock_factor="computed"', "--set", "inflation.fill_constant=100000")
    assert out.returncode == 2 and out.stdout == "", (out.returncode, out.stdout)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "[inflation] fill_constant = 100000.0" in lines[0], lines
    assert "a shorter one is allowed" in lines[0], lines


@pytest.mark.slow
@pytest.mark.parametrize("exponent", [0.1, 9.791, 10.0])
def test_fill_exponents_far_from_one_keep_the_stated_accuracy(exponent):
    # the drag area's sigma^(p-1+pj) of degree 9-10: on 24 steps Simpson's rule of the steps
    # left 7.9e-6 (j = 10) and 2.6e-5 (j = 9.791, t_f = 3.2 s) in random fills
    ref = reference_peak(RPV_SPEED, 0.0, 100.0, 3.2, exponent, 4500.0, 0.001967)
    load = fill_opening(RPV_SPEED, 10000.0, 0.0, 100.0, 3.2, exponent, weight=4500.0,
                        gravity=G, density=0.001967)[0]
    assert load == pytest.approx(ref, rel=1e-7), f"expected {ref:.10g} within 1e-7, got {load:.10g}"
