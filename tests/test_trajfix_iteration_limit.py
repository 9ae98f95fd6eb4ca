"""A trajectory solve that stops at IPOPT's iteration limit at an optimum it had reached
(docs/trajectory.md, "Long fills").

The RPV with computed opening loads at ``[inflation] fill_constant = 300`` answered
``not_converged``: in the structure with all three stages cut mid-fill IPOPT reached the
optimum (primal infeasibility 7e-16, dual 5e-9, at its 68th iterate) and then, at the last
value of its barrier parameter, left it, the load rows of stage 2's flat peak being active
at several RK4 nodes with multipliers near 0 and the stage's fill share at its bound 1, and
stopped at its limit of 200 iterations. A solve that stops there (or in a failed
restoration) is now repeated once from the same start by the structure's solver that keeps
every bound exact (IPOPT's ``bound_relax_factor`` 0), which converges in 69 iterations.
Each answer here is flown again by ``recopt.simulate`` with the same inflation and every
limit re-checked in this file, apart from the optimizer's own verification.
"""

from __future__ import annotations

import warnings

import pytest

from helpers import problem
from recopt.trajopt import FEASIBILITY_RTOL, optimize_trajectory

COMPUTED = ["parachute.shock_factor=computed"]
#: the answer of ``recopt optimize problems/rpv_class1.toml --model trajectory --objective q0
#: --set parachute.shock_factor=computed --set inflation.fill_constant=300`` (2026-12-18),
#: whose three starts from other hardware returned it to 1.2e-12 [psf]; compared to 1e-6,
#: the multi-start's own test of agreement
RPV_COMPUTED_300_Q0 = 673.1218496


def reflown_violations(p, r) -> list:
    """Every limit of ``p`` that ``r``'s hardware, flown by recopt.simulate at ``r.q0``
    with the problem's own fill (``[inflation]``), breaks by more than FEASIBILITY_RTOL
    (relative), as text; with computed loads each stage's load is its simulated peak."""
    from recopt.problem import problem_from_dict
    from recopt.procedure import design
    from recopt.simulator import simulate

    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in p.raw.items()}
    data["deployment"]["dynamic_pressure"] = r.q0
    data["design"] = {"drag_areas": list(r.drag_areas), "cutter_times": list(r.cutter_times)}
    data["parachute"] = dict(data["parachute"], shock_factor=1.5)  # the hardware is given
    q = problem_from_dict(data)
    with warnings.catch_warnings():
        # the hardware's closed-form stage table may leave the closed form's domain; only
        # the flight is checked
        warnings.simplefilter("ignore")
        sim = simulate(design(q), final_q=q.final_q, inflation=p.inflation)
    tol, out = FEASIBILITY_RTOL, []
    if not sim.success:
        out.append(f"flight failed: {sim.message}")
    for k, st in enumerate(sim.stages):
        if st.peak_load > p.design_limit_load * (1 + tol):
            out.append(f"stage {k + 1} load {st.peak_load:.9g} > DLL {p.design_limit_load:g}")
    if sim.altitude_loss > p.max_altitude_loss * (1 + tol):
        out.append(f"altitude loss {sim.altitude_loss:.9g} > {p.max_altitude_loss:g}")
    if sim.final_altitude < p.final_altitude * (1 - tol):
        out.append(f"final altitude {sim.final_altitude:.9g} < {p.final_altitude:g}")
    if r.cutter_times[-1] > p.max_cutter_time * (1 + tol):
        out.append(f"cutter {r.cutter_times[-1]:.9g} > {p.max_cutter_time:g}")
    a = r.drag_areas
    if a[0] / a[-1] < p.min_drag_area_ratio * (1 - tol):
        out.append(f"DAR {a[0] / a[-1]:.6g} < {p.min_drag_area_ratio:g}")
    out += [f"drag area {i + 1} > {i + 2}" for i in range(len(a) - 1)
            if a[i] > a[i + 1] * (1 + tol)]
    return out


@pytest.mark.slow  # four trajectory NLPs with fills, built and solved
def test_the_rpv_with_computed_loads_at_fill_constant_300_converges_within_every_limit():
    p = problem("rpv_class1", COMPUTED + ["inflation.fill_constant=300"])
    r = optimize_trajectory(p, "q0", check=False)
    assert r.success and r.status == "optimal", r.message
    assert "(a second solve with every bound exact, after Maximum_Iterations_Exceeded)" \
        in str(r.message), r.message
    assert reflown_violations(p, r) == []
    assert r.q0 == pytest.approx(RPV_COMPUTED_300_Q0, rel=1e-6), r.q0
