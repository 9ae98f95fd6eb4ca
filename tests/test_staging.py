"""The closed form's own invariants, and one implementation for floats, arrays and CasADi."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from recopt.core import staging

ARGS = dict(weight=4500.0, design_limit_load=16800.0, shock_factor=1.5, density=0.001967,
            gravity=32.2)


def _seq(q0, alphas, payload=0.0, areas=None):
    return staging.stage_sequence(q0, alphas, ARGS["weight"], ARGS["design_limit_load"],
                                  ARGS["shock_factor"], ARGS["density"], ARGS["gravity"],
                                  payload, areas)


def test_equal_alpha_forms_agree_with_the_sequence():
    # Eqs. (13)-(15), (59), (61) are the equal-alpha special case of stage_sequence
    q0, a, n = 700.0, 0.8, 4
    s = _seq(q0, [a] * n)
    w, xs, dll, rho, g = (ARGS[k] for k in ("weight", "shock_factor", "design_limit_load",
                                            "density", "gravity"))
    for k in range(1, n + 1):
        assert s.drag_area[k - 1] == pytest.approx(
            staging.equal_alpha_drag_area(k, q0, a, w, xs, dll), rel=1e-12)
        assert s.q_terminal[k - 1] == pytest.approx(
            staging.equal_alpha_terminal_q(k, q0, a, w, xs, dll), rel=1e-12)
        assert s.q_disreef[k - 1] == pytest.approx(
            staging.equal_alpha_disreef_q(k, q0, a, w, xs, dll), rel=1e-12)
    assert s.t[-1] == pytest.approx(staging.equal_alpha_total_time(n, q0, a, w, xs, dll, rho, g),
                                    rel=1e-12)
    assert s.z[-1] == pytest.approx(
        staging.equal_alpha_altitude_loss(n, q0, a, w, xs, dll, rho, g), rel=1e-12)
    # Eq. (21) from the last drag area gives the same N as Eq. (20) from q_F
    qf = s.q_disreef[-1]
    assert staging.operating_stages(q0, qf, a, w, xs, dll) == pytest.approx(n, rel=1e-12)
    assert staging.operating_stages_from_drag_area(q0, s.drag_area[-1], a, w, xs, dll) == \
        pytest.approx(n, rel=1e-12)
    # Eq. (24): DAR of the N stages; Eq. (33b) = Eq. (33a)
    assert staging.drag_area_ratio(n, a, w, xs, dll) == pytest.approx(
        s.drag_area[0] / s.drag_area[-1], rel=1e-12)
    assert staging.min_parachute_stages_from_drag_area(q0, s.drag_area[-1], 0.22, a, w, xs,
                                                       dll) == pytest.approx(
        staging.min_parachute_stages_from_q(q0, qf, 0.22, a, w, xs, dll), rel=1e-12)
    assert staging.min_parachute_stages(n, 0.22, a, w, xs, dll) == pytest.approx(
        staging.min_parachute_stages_from_q(q0, qf, 0.22, a, w, xs, dll), rel=1e-12)
    # every load-limited stage opens exactly at the design limit load
    np.testing.assert_allclose(s.load, dll, rtol=1e-12)


def test_payload_recursion_reduces_to_sections_ii_iii():
    # the Appendix's K_n with (CDS)_M/S = 0 is the bracket of Eqs. (6)-(18)
    for a in (0.3, 0.9):
        assert staging.decay_factor(a, 900.0, 4500, 16800, 1.5, 0.0) == pytest.approx(
            staging.decay_ratio(a, 4500, 1.5, 16800), rel=1e-14)
    n, products = staging.payload_operating_stages(748, 50, 1.0, 4500, 16800, 1.5, 0.0)
    assert n == 3 and products[-1] == pytest.approx((4500 * 1.5 / 16800) ** 3, rel=1e-12)


def test_float_array_and_casadi_give_the_same_numbers():
    import casadi as ca
    alphas = [0.7, 0.8, 0.9]
    ref = _seq(500.0, alphas, payload=2.0)
    # numpy: many q0 at once
    arr = _seq(np.array([500.0, 600.0]), alphas, payload=2.0)
    assert arr.z[-1][0] == pytest.approx(ref.z[-1], rel=1e-14)
    # CasADi SX
    q = ca.SX.sym("q")
    a = ca.SX.sym("a", 3)
    sym = _seq(q, [a[0], a[1], a[2]], payload=2.0)
    f = ca.Function("f", [q, a], [sym.z[-1], sym.t[-1], sym.q_disreef[-1]])
    z, t, qd = (float(v) for v in f(500.0, alphas))
    assert z == pytest.approx(ref.z[-1], rel=1e-12)
    assert t == pytest.approx(ref.t[-1], rel=1e-12)
    assert qd == pytest.approx(ref.q_disreef[-1], rel=1e-12)


@settings(max_examples=60, deadline=None)
@given(q=st.floats(50, 3000), area=st.floats(1, 200), extra=st.floats(0.01, 100),
       payload=st.floats(0, 10))
def test_more_drag_area_never_raises_terminal_q(q, area, extra, payload):
    assert staging.terminal_q(4500, area + extra, payload) < staging.terminal_q(4500, area, payload)


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(q0=st.floats(100, 3000), alphas=st.lists(st.floats(0.0, 0.99), min_size=1, max_size=8),
       payload=st.floats(0, 5))
def test_stage_sequence_invariants(q0, alphas, payload):
    assume(ARGS["design_limit_load"] / q0 > payload)
    s = _seq(q0, alphas, payload)
    for n in range(s.stages):
        # the disreef q lies between the start q and the terminal q (alpha in [0, 1))
        lo, hi = sorted((s.q_terminal[n], s.q_start[n]))
        assert lo - 1e-9 * hi <= s.q_disreef[n] <= hi * (1 + 1e-12)
        assert s.dt[n] >= -1e-12 and s.dz[n] >= -1e-9
    # no design can beat the ideal N -> infinity limit
    z_ideal = staging.ideal_altitude_loss(q0, s.q_disreef[-1], ARGS["weight"],
                                          ARGS["design_limit_load"], ARGS["shock_factor"],
                                          ARGS["density"], ARGS["gravity"], payload)
    t_ideal = staging.ideal_time(q0, s.q_disreef[-1], ARGS["weight"], ARGS["design_limit_load"],
                                 ARGS["shock_factor"], ARGS["density"], ARGS["gravity"], payload)
    # slack: q0 - q_F loses digits by cancellation when the alphas are tiny, an absolute
    # error of about 1e-16 q0 in q, i.e. 1e-16 q0/(rho g) in z and 1e-16 sqrt(q0/rho)/g in t
    z_slack = 1e-12 * q0 / (ARGS["density"] * ARGS["gravity"])
    t_slack = 1e-12 * (q0 / ARGS["density"]) ** 0.5 / ARGS["gravity"]
    assert s.z[-1] >= z_ideal * (1 - 1e-9) - z_slack
    assert s.t[-1] >= t_ideal * (1 - 1e-9) - t_slack


def test_ideal_limit_with_payload_tends_to_the_report_formula():
    # the payload-drag generalisation is continuous at (CDS)_M/S -> 0
    args = (1200.0, 250.0, 400.0, 12000.0, 1.5, 0.002276, 32.2)
    assert staging.ideal_altitude_loss(*args, 1e-7) == pytest.approx(
        staging.ideal_altitude_loss(*args, 0.0), rel=1e-6)
    assert staging.ideal_time(*args, 1e-7) == pytest.approx(staging.ideal_time(*args, 0.0),
                                                            rel=1e-6)
