"""Review: the inflation's opening loads against its own equations integrated here.

README "Opening loads from the inflation": vertical, constant density, the drag area
S_prev + (C_k S_n - S_prev) (t/t_f)^j over the fill, then back to S_n over t_k, and
dV/dt = g - g q ((C_D S)(t) + (C_D S)_M/S) / W_T; the load is the peak of
q ((C_D S)(t) + (C_D S)_M/S). The reference integrates that speed equation with scipy's
LSODA at rtol 1e-12 and finds the peak by a bounded scalar search on the dense output
around the largest of 4,001 samples per piece (the interpolant's error is of the order of
the integrator's tolerance). The tolerance, 1e-7, is ten times the 1e-8 this README's 1e-6
accuracy claim leaves room for and a hundred times the largest gap measured on these
cases (5e-8 with sampled peaks only, 02:45 UTC).
"""

import math

import numpy as np
import pytest

from recopt.inflation import fill_opening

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


@pytest.mark.xfail(strict=True, reason="not fixed (solver numerics): 24 fixed RK4 steps per "
                   "fill lose the README's 1e-6 once g t_f / V_terminal exceeds about 2")
def test_long_fill_keeps_the_stated_accuracy():
    # the RPV's 100 ft^2 canopy opening from zero at q0 = 385 psf, filling over 30 s:
    # g t_f / V_t = 32.2 x 30 / 214 = 4.5; the marched peak is 4.5e-6 low (100 s: 1.7e-4,
    # 1,000 s: 9 %)
    speed = math.sqrt(2 * 385.0 / 0.001967)
    load, _, _ = fill_opening(speed, 10000.0, 0.0, 100.0, 30.0, 1.0, weight=4500.0, gravity=G,
                              density=0.001967)
    ref = reference_peak(speed, 0.0, 100.0, 30.0, 1.0, 4500.0, 0.001967)
    assert load == pytest.approx(ref, rel=1e-6)
