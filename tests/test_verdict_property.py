"""Property: on any well-formed problem the API answers, in bounded time, and a design it
calls feasible meets every limit when re-checked from its own stage table.

The re-check below is written from the report's equations in the velocity form (Eq. 1
for the load, Eq. 3 for q_T, Eq. 5 for q_DR, Eq. 51 in velocities for the time, Eq. 55
for the altitude), not by calling recopt's evaluation, so a wrong verdict cannot agree
with itself. Problems range over q0 1e-3..1e6 psf, DLL from below W_T X_S to far above,
X_S 1..3, q_F close to q0 and far below, DAR 1e-4..1, 1..50 stages, payload drag up to
ten times the first stage's canopy, every limit and every [design] key.
"""

from __future__ import annotations

import math
import os
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from helpers import examples
from recopt import design
from recopt.errors import RecoptError
from recopt.problem import problem_from_dict

RTOL = 1e-7  # the verdict's own slack is 1e-9; the re-check's arithmetic differs in order
DESIGN_SECONDS = 2.0  # bound of one design() call (a loaded machine; microseconds usual)
OPTIMIZE_SECONDS = 30.0
EXAMPLES = int(os.environ.get("RECOPT_PROPERTY_EXAMPLES", "60"))


def _log_uniform(lo, hi):
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0 ** e)


@st.composite
def problems(draw):
    q0 = draw(_log_uniform(1e-3, 1e6))
    weight = draw(_log_uniform(1.0, 1e5))
    xs = draw(st.floats(1.0, 3.0))
    dll = weight * xs * draw(st.one_of(st.floats(0.5, 1.0), st.floats(1.0, 1.001),
                                       _log_uniform(1.001, 100.0)))
    qf = q0 * draw(st.one_of(st.floats(0.999, 0.999999), _log_uniform(1e-4, 0.999)))
    first_area = dll / (q0 * xs)
    payload = draw(st.one_of(st.just(0.0), st.floats(0.0, 10.0).map(lambda f: f * first_area)))
    limits = {"design_limit_load": dll}
    optional = {
        "max_operating_stages": st.integers(1, 50),
        "max_parachute_stages": st.integers(1, 5),
        "min_drag_area_ratio": _log_uniform(1e-4, 1.0),
        "max_cutter_time": _log_uniform(1e-3, 1e3),
        "max_time": _log_uniform(1e-3, 1e4),
        "max_altitude_loss": _log_uniform(1.0, 1e7),
    }
    for key, strategy in optional.items():
        if draw(st.booleans()):
            limits[key] = draw(strategy)
    alt0 = draw(st.floats(1000.0, 60000.0))
    data = {
        "deployment": {"dynamic_pressure": q0, "weight": weight, "altitude": alt0},
        "final": {"dynamic_pressure": qf},
        "limits": limits,
        "parachute": {"shock_factor": xs, "payload_drag_area": payload},
        "atmosphere": {"density": draw(st.floats(1e-4, 0.0025)), "gravity": 32.2},
    }
    if draw(st.booleans()):
        data["final"]["altitude"] = draw(st.floats(0.0, alt0))
    n = draw(st.integers(1, 50))
    des = {}
    if draw(st.booleans()):
        des["operating_stages"] = n
    choice = draw(st.sampled_from(["none", "one", "list"]))
    if choice == "one":
        des["alpha"] = draw(st.floats(0.0, 0.9999))
    elif choice == "list":
        des["alpha"] = draw(st.lists(st.floats(0.0, 0.9999), min_size=n, max_size=n))
        des["operating_stages"] = n
    if draw(st.booleans()):
        des["last_alpha"] = draw(st.one_of(st.just("final"), st.floats(0.0, 0.9999)))
    areas = draw(st.sampled_from(["load", "load", "dar", "list"]))
    if areas == "list":
        k = des.get("operating_stages", n)
        des["drag_areas"] = sorted(draw(st.lists(
            st.floats(0.01, 100.0).map(lambda f: f * first_area), min_size=k, max_size=k)))
    elif areas == "dar":
        des["drag_areas"] = "dar"
    des["deployment_q"] = draw(st.sampled_from(["given", "given", "alpha", "final_drag_area"]))
    if des["deployment_q"] == "final_drag_area":
        data["parachute"]["final_drag_area"] = draw(st.floats(0.1, 100.0)) * first_area
    if draw(st.booleans()):
        k = des.get("operating_stages", n)
        cut = draw(st.integers(1, k))
        des["stages_per_parachute"] = [cut, k - cut] if k - cut else [k]
    data["design"] = des
    return data


def _chutes(parachute):
    out = {}
    for i, m in enumerate(parachute):
        out.setdefault(m, []).append(i)
    return [out[m] for m in sorted(out)]


def recheck(d) -> list:
    """Every limit of ``d.problem`` violated by ``d``'s own stage table (empty if none)."""
    p = d.problem
    rows = d.rows()
    bad = []
    if not rows:
        return ["a feasible design without stages"]
    rho, g, w, pay, dll = p.density, p.gravity, p.weight, p.payload_drag_area, p.design_limit_load
    shocks = p.shock_factors(len(rows))
    q, t, z = d.q0, 0.0, 0.0
    times = []
    for k, r in enumerate(rows):
        a, area = r["alpha"], r["drag_area"]
        values = [v for key, v in r.items() if key not in ("cutter_delay", "stage", "parachute")]
        if not all(isinstance(v, float) and math.isfinite(v) for v in values):
            bad.append(f"stage {k + 1}: a value that is not a finite number")
            break
        if not area > 0.0:
            bad.append(f"stage {k + 1}: drag area {area} not above 0")
        if not 0.0 <= a < 1.0:
            bad.append(f"stage {k + 1}: alpha {a} outside [0, 1)")
            break
        if not math.isclose(r["q_start"], q, rel_tol=1e-9):
            bad.append(f"stage {k + 1}: opens at {r['q_start']} psf, not at {q}")
        load = q * (shocks[k] * area + pay)  # Eq. (1), Appendix
        if load > dll * (1 + RTOL):
            bad.append(f"stage {k + 1}: load {load} > DLL {dll}")
        qt = w / (area + pay)  # Eq. (3)
        qdr = (1 - a) * q + a * qt  # Eq. (5)
        us, ut, ud = (math.sqrt(2 * x / rho) for x in (q, qt, qdr))
        # Eq. (51): dt = u_T/(2g) ln[(u_s - u_T)(u_DR + u_T) / ((u_s + u_T)(u_DR - u_T))]
        # (absolute values: the same for a stage that speeds up, q_T above its opening q)
        dt = ut / (2 * g) * (math.log(abs(us - ut) / (us + ut))
                             + math.log((ud + ut) / abs(ud - ut))) \
            if a > 0 and abs(us - ut) > 1e-12 * us and ud != ut else 0.0
        dz = qt / (rho * g) * -math.log1p(-a)  # Eq. (55)
        t, z, q = t + dt, z + dz, qdr
        times.append(t)
    if bad:
        return bad
    if q > p.final_q * (1 + RTOL):
        bad.append(f"q_DRN {q} > q_F {p.final_q}")
    if p.max_operating_stages is not None and len(rows) > p.max_operating_stages:
        bad.append(f"N = {len(rows)} > {p.max_operating_stages}")
    chutes = _chutes([r["parachute"] for r in rows])
    if p.max_parachute_stages is not None and len(chutes) > p.max_parachute_stages:
        bad.append(f"M = {len(chutes)} > {p.max_parachute_stages}")
    start = 0.0
    for ks in chutes:
        areas = [rows[k]["drag_area"] for k in ks]
        if any(b < a * (1 - RTOL) for a, b in zip(areas, areas[1:])):
            bad.append(f"drag areas shrink within a parachute stage: {areas}")
        if p.min_drag_area_ratio is not None and len(ks) > 1 and \
                areas[0] / areas[-1] < p.min_drag_area_ratio * (1 - RTOL):
            bad.append(f"DAR {areas[0] / areas[-1]} < {p.min_drag_area_ratio}")
        if p.max_cutter_time is not None and len(ks) > 1:
            delay = times[ks[-2]] - start
            if delay > p.max_cutter_time * (1 + RTOL) + 1e-12:
                bad.append(f"cutter delay {delay} s > {p.max_cutter_time} s")
        start = times[ks[-1]]
    if p.max_time is not None and t > p.max_time * (1 + RTOL) + 1e-12:
        bad.append(f"t_N {t} s > {p.max_time} s")
    if p.max_altitude_loss is not None and z > p.max_altitude_loss * (1 + RTOL):
        bad.append(f"z_N {z} ft > {p.max_altitude_loss} ft")
    if p.final_altitude is not None and \
            p.deployment_altitude - z < p.final_altitude - RTOL * max(1.0, p.final_altitude):
        bad.append(f"ALT_0 - z_N {p.deployment_altitude - z} ft < {p.final_altitude} ft")
    return bad


def check_one(data, optimize_too=False):
    """Run design (and optimize); return (outcome, details) for the counts."""
    try:
        p = problem_from_dict(data, source="hypothesis")
    except RecoptError:
        return "input error", None
    t0 = time.perf_counter()
    try:
        d = design(p)
    except RecoptError:
        return "input error", None
    elapsed = time.perf_counter() - t0
    assert elapsed < DESIGN_SECONDS, f"design() took {elapsed:.2f} s"
    outcome = "infeasible"
    if d.feasible:
        bad = recheck(d)
        assert not bad, (bad, data)
        outcome = "feasible"
    if optimize_too and 0 < d.operating_stages <= 6:
        from recopt.optimizer import optimize

        t0 = time.perf_counter()
        try:
            r = optimize(p, "altitude", stages=d.operating_stages, check=False, diagnose=False)
        except RecoptError:
            return outcome, None
        elapsed = time.perf_counter() - t0
        assert elapsed < OPTIMIZE_SECONDS, f"optimize() took {elapsed:.2f} s"
        if r.success:
            bad = recheck(r.design)
            assert not bad, (bad, data)
    return outcome, d


@pytest.mark.slow
@settings(max_examples=examples(EXAMPLES), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(problems())
def test_any_problem_gets_an_answer_and_feasible_means_feasible(data):
    check_one(data)


@pytest.mark.slow
@settings(max_examples=examples(max(EXAMPLES // 6, 5)), deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(problems())
def test_optimize_answers_and_its_optimum_is_feasible(data):
    check_one(data, optimize_too=True)
