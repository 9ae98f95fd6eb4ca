"""The closed form against an independent numerical integration of the equation of motion.

Independent method: Eq. (35), m du/dt = W_T - 1/2 rho u^2 ((C_D S)_n + (C_D S)_M/S), vertical,
constant density, step drag, integrated with scipy's DOP853 at rtol 1e-13 stage by stage
between the closed form's disreef times. Agreement required: 1e-8 relative in q, t and z.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from helpers import problem
from recopt import design, evaluate
from recopt.core import staging

RTOL = 1e-8


def solve_ivp(*args, **kwargs):
    """scipy's solve_ivp, imported on first use: scipy.integrate is most of this module's
    import, and every xdist worker imports every test module."""
    from scipy.integrate import solve_ivp

    return solve_ivp(*args, **kwargs)


def integrate(d):
    """q and z at each closed-form disreef time, by numerical integration."""
    p = d.problem
    rho, g, w = p.density, p.gravity, p.weight
    u = math.sqrt(2 * d.q0 / rho)
    z, t0 = 0.0, 0.0
    qs, zs = [], []
    for n in range(d.operating_stages):
        area = d.stages.drag_area[n] + p.payload_drag_area
        t1 = d.stages.t[n]

        def rhs(_t, y, area=area):
            return [g * (1.0 - 0.5 * rho * y[0] ** 2 * area / w), y[0]]

        sol = solve_ivp(rhs, (t0, t1), [u, z], method="DOP853", rtol=1e-13, atol=1e-12)
        assert sol.success
        u, z = sol.y[0, -1], sol.y[1, -1]
        qs.append(0.5 * rho * u * u)
        zs.append(z)
        t0 = t1
    return np.array(qs), np.array(zs)


def assert_matches(d):
    q_num, z_num = integrate(d)
    np.testing.assert_allclose(q_num, d.stages.q_disreef, rtol=RTOL,
                               err_msg="q at the closed-form disreef times")
    np.testing.assert_allclose(z_num, d.stages.z, rtol=RTOL, err_msg="z at disreef")
    np.testing.assert_allclose(np.diff(np.r_[0.0, z_num]), d.stages.dz, rtol=RTOL,
                               err_msg="dz per stage")


@pytest.mark.parametrize("name", ["rpv_class1.toml", "rpv_both_classes.toml", "low_g.toml",
                                  "crew_escape.toml"])
def test_bundled_designs_match_integration(name):
    assert_matches(design(problem(name)))


@settings(max_examples=25, deadline=None)
@given(
    q0=st.floats(200, 3000),
    weight=st.floats(100, 10000),
    dll_over_w=st.floats(2.0, 40.0),
    shock=st.floats(1.0, 2.0),
    payload=st.sampled_from([0.0, 0.5, 7.0]),
    alphas=st.lists(st.floats(0.05, 0.97), min_size=1, max_size=6),
)
def test_random_designs_match_integration(q0, weight, dll_over_w, shock, payload, alphas):
    from recopt.problem import Problem

    dll = weight * dll_over_w
    assume((dll / q0 - payload) > 0 and weight * shock < dll)
    p = Problem(deployment_q=q0, weight=weight, deployment_altitude=30000.0, final_q=1.0,
                design_limit_load=dll, density=0.0018, gravity=32.2, shock_factor=shock,
                payload_drag_area=payload)
    d = evaluate(p, q0, alphas)
    assert_matches(d)


def test_velocity_and_displacement_eq43_eq45():
    # Eq. (43) and (45) against the same integration, for a decelerating and an
    # accelerating start (u0 above and below u_T)
    g, ut = 32.2, 120.0
    for u0 in (600.0, 40.0):
        times = np.linspace(0.0, 8.0, 9)

        def rhs(_t, y):
            return [g * (1.0 - (y[0] / ut) ** 2), y[0]]

        sol = solve_ivp(rhs, (0, 8.0), [u0, 0.0], method="DOP853", rtol=1e-13, atol=1e-12,
                        t_eval=times)
        np.testing.assert_allclose(staging.velocity(times, u0, ut, g), sol.y[0], rtol=RTOL)
        np.testing.assert_allclose(staging.displacement(times[1:], u0, ut, g), sol.y[1, 1:],
                                   rtol=RTOL)


def test_ideal_limits_match_integration():
    # The N -> infinity limit: drag held at the load limit at every q. Integrate
    # dq/dz = -(rho g / W)(D - W) with D = DLL/X_S + q (CDS)_M (X_S - 1)/X_S, and
    # du/dt = -(g/W)(D - W), and compare with ideal_altitude_loss / ideal_time.
    for payload in (0.0, 7.0):
        w, dll, xs, rho, g, q0, qf = 400.0, 12000.0, 1.5, 0.002276, 32.2, 1200.0, 250.0

        def excess(q):
            return dll / xs - w + q * payload * (xs - 1.0) / xs

        def ev_z(_z, y):
            return y[0] - qf

        ev_z.terminal = True
        sol = solve_ivp(lambda _z, y: [-(rho * g / w) * excess(y[0])], (0, 1e6), [q0],
                        events=ev_z, rtol=1e-13, atol=1e-12, method="DOP853")
        z_num = sol.t_events[0][0]
        uf = math.sqrt(2 * qf / rho)

        def ev_t(_t, y):
            return y[0] - uf

        ev_t.terminal = True
        sol = solve_ivp(lambda _t, y: [-(g / w) * excess(0.5 * rho * y[0] ** 2)], (0, 1e4),
                        [math.sqrt(2 * q0 / rho)], events=ev_t, rtol=1e-13, atol=1e-12,
                        method="DOP853")
        t_num = sol.t_events[0][0]
        assert staging.ideal_altitude_loss(q0, qf, w, dll, xs, rho, g, payload) == pytest.approx(
            z_num, rel=RTOL)
        assert staging.ideal_time(q0, qf, w, dll, xs, rho, g, payload) == pytest.approx(
            t_num, rel=RTOL)


def test_ideal_time_when_the_canopy_alone_cannot_exceed_the_weight():
    # DLL/X_S < W_T with payload drag: the log form of ideal_time, against integration
    w, dll, xs, rho, g, q0, qf, payload = 400.0, 500.0, 1.5, 0.002276, 32.2, 1200.0, 250.0, 7.0
    a = dll / xs - w
    assert a < 0

    def excess(q):
        return a + q * payload * (xs - 1.0) / xs

    uf = math.sqrt(2 * qf / rho)

    def ev(_t, y):
        return y[0] - uf

    ev.terminal = True
    sol = solve_ivp(lambda _t, y: [-(g / w) * excess(0.5 * rho * y[0] ** 2)], (0, 1e4),
                    [math.sqrt(2 * q0 / rho)], events=ev, rtol=1e-13, atol=1e-12, method="DOP853")
    assert staging.ideal_time(q0, qf, w, dll, xs, rho, g, payload) == pytest.approx(
        sol.t_events[0][0], rel=RTOL)
