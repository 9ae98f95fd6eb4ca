"""Benchmark of the trajectory optimizer (not a test): `python benchmarks/bench_trajopt.py`.

Measures, in one run on this machine, for the Class I RPV of Sec. IV.A (3 stages, the
existing 100 ft^2 canopy, objective q0, 25 deg dive, 1976 standard atmosphere):

* one `optimize_trajectory` call once its solver is built (target <= 200 ms median): the
  whole call (closed-form initial guess, its flight, IPOPT, the LSODA re-flight and the
  re-check) and IPOPT's own solve time;
* the closed-form optimizer `optimize(..., "q0")` on the same problem (its model is the
  vertical, constant-density closed form: a different, cheaper question);
* scipy SLSQP over the same hardware variables (q0, the two reefed drag areas, the two
  cutter times) with the flight integrated by `scipy.integrate.solve_ivp` (LSODA, rtol
  1e-10) and finite-difference gradients, from the same initial guess: the way a user
  would do it by hand;
* a 10-altitude envelope (`envelope(..., model="trajectory", dive_angle=25)`, 5,000 to
  23,000 ft, closed-form curves included), target <= 5 s, its trajectory points in this
  process and over 2 worker processes;
* the same optimization with the fill model (`fill_constant=8`) and with computed loads
  (`shock_factor = "computed"`, the `[inflation]` defaults), and the infeasible verdict of
  fixed hardware (the hardware tuned at 10,000 ft flown from 15,000 ft);
* whether FATROP takes the NLP (CasADi's structure detection on the same transcription).

Writes benchmarks/results/trajopt.md.
"""

from __future__ import annotations

import datetime
import math
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _machine import Results  # noqa: E402

from recopt.batch.envelope import envelope  # noqa: E402
from recopt.core import dynamics  # noqa: E402
from recopt.optimizer import optimize  # noqa: E402
from recopt.problem import load_problem, problem_from_dict  # noqa: E402
from recopt.trajopt import optimize_trajectory  # noqa: E402

DIVE, ATM = 25.0, "standard"


def timed(fn, repeat):
    fn()
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out), min(out)


def slsqp_by_hand(p, start):
    """SLSQP over (q0, A1, A2, t1, t2), each flight by solve_ivp (LSODA)."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import minimize

    W, g, dll, xs, canopy = p.weight, p.gravity, p.design_limit_load, 1.5, p.final_drag_area
    alt0, theta = p.deployment_altitude, math.radians(DIVE)
    scale = np.array([start["q0"], *start["drag_areas"][:2], *start["cutter_times"]])
    flights = {}

    def rhs(area):
        def f(t, y):
            rho = float(dynamics.density(y[1], ATM, p.density))
            return dynamics.rates(y[1], y[2], y[3], area, rho, W, g)
        return f

    def q_of(y):
        return float(dynamics.dynamic_pressure(float(dynamics.density(y[1], ATM, p.density)),
                                               y[2]))

    def fly(x):
        key = tuple(x)
        if key in flights:
            return flights[key]
        q0, a1, a2, t1, t2 = x * scale
        rho0 = float(dynamics.density(alt0, ATM, p.density))
        y = np.array([0.0, alt0, math.sqrt(2 * max(q0, 1.0) / rho0), theta])
        opens, t = [], 0.0
        for area, t_end in ((a1, t1), (a2, t2)):
            opens.append(q_of(y))
            if t_end > t:
                y = solve_ivp(rhs(area), (t, t_end), y, method="LSODA", rtol=1e-10,
                              atol=1e-8).y[:, -1]
            t = max(t, t_end)
        opens.append(q_of(y))

        def hit(tt, yy):
            return q_of(yy) - p.final_q
        hit.terminal, hit.direction = True, -1
        sol = solve_ivp(rhs(canopy), (t, t + 600.0), y, method="LSODA", rtol=1e-10, atol=1e-8,
                        events=hit)
        out = {"opens": opens, "loss": alt0 - sol.y[1, -1], "areas": (a1, a2, canopy),
               "t": (t1, t2)}
        flights[key] = out
        return out

    def cons(x):
        f = fly(x)
        loads = [dll - q * xs * a for q, a in zip(f["opens"], f["areas"])]
        a1, a2, _ = f["areas"]
        t1, t2 = f["t"]
        return np.array(loads + [p.max_cutter_time - t2, t2 - t1, t1,
                                 p.max_altitude_loss - f["loss"], a2 - a1, canopy - a2,
                                 a1 - p.min_drag_area_ratio * canopy]) / scale[0]

    t0 = time.perf_counter()
    res = minimize(lambda x: -x[0], np.ones(5), method="SLSQP",
                   constraints=[{"type": "ineq", "fun": cons}],
                   options={"maxiter": 200, "ftol": 1e-12})
    elapsed = time.perf_counter() - t0
    return res, res.x[0] * scale[0], elapsed, len(flights)


def fatrop_takes_it() -> str:
    """Build the RPV's NLP with FATROP's structure detection; its verdict in one line."""
    import casadi as ca

    from recopt.trajopt import formulation

    captured = {}
    original = ca.nlpsol

    def capture(name, plugin, nlp, opts):
        import inspect

        if name != "trajopt":
            return original(name, plugin, nlp, opts)
        built = inspect.currentframe().f_back.f_locals["nlp"]  # formulation.build's _NLP
        captured["nlp"] = nlp
        captured["equality"] = [lo == hi for lo, hi in zip(built.lbg, built.ubg)]
        return original(name, plugin, nlp, opts)

    formulation.clear_cache()
    ca.nlpsol = capture
    try:
        p = load_problem(ROOT / "problems" / "rpv_class1.toml")
        optimize_trajectory(p, "q0", dive_angle=DIVE, atmosphere=ATM, check=False)
    finally:
        ca.nlpsol = original
    try:
        ca.nlpsol("fatrop_probe", "fatrop", captured["nlp"],
                  {"structure_detection": "auto", "equality": captured["equality"],
                   "print_time": False, "fatrop": {"print_level": 0, "max_iter": 200}})
    except RuntimeError as exc:
        last = [x for x in str(exc).splitlines() if "Fatrop" in x or "Assertion" in x]
        return ("refused by CasADi's FATROP interface (structure detection 'auto'): "
                + (last[-1].strip()[:160] if last else str(exc)[:160])
                + ". The hardware (q0, drag areas, stage durations) enters every interval "
                "and the cutter, time and growth constraints couple stages: FATROP needs them "
                "carried as states, stage-wise, so IPOPT stays.")
    return "accepted by CasADi's FATROP interface (not yet timed)"


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer rounds")
    args = parser.parse_args()
    repeat = 3 if args.quick else 9
    results = Results(__file__, "Trajectory optimizer (recopt.trajopt)")
    warnings.simplefilter("ignore")
    p = load_problem(ROOT / "problems" / "rpv_class1.toml")

    t0 = time.perf_counter()
    first = optimize_trajectory(p, "q0", dive_angle=DIVE, atmosphere=ATM, check=False)
    first_call = time.perf_counter() - t0
    assert first.success, first.message
    solves = []

    def one():
        r = optimize_trajectory(p, "q0", dive_angle=DIVE, atmosphere=ATM, check=False)
        solves.append(r.solve_time)
        return r

    whole, whole_best = timed(one, repeat)
    ipopt = statistics.median(solves)
    cf, cf_best = timed(lambda: optimize(p, "q0", free=("alpha", "drag_area", "q0"),
                                         check=False, diagnose=False), repeat)
    start = {"q0": first.initial["q0"], "drag_areas": first.initial["drag_areas"],
             "cutter_times": first.initial["cutter_times"]}
    res, q_slsqp, t_slsqp, flights = slsqp_by_hand(p, start)

    altitudes = [float(a) for a in np.linspace(5000.0, 23000.0, 10)]
    envelope(p, [("deployment.altitude", altitudes[:1])], model="trajectory", dive_angle=DIVE)
    t_env, ok = {}, {}
    for workers in (1, 2):
        t0 = time.perf_counter()
        env = envelope(p, [("deployment.altitude", altitudes)], model="trajectory",
                       dive_angle=DIVE, workers=workers)
        t_env[workers] = time.perf_counter() - t0
        ok[workers] = sum(r["trajectory_status"] == "optimal" for r in env.rows)

    fill_first = optimize_trajectory(p, "q0", dive_angle=DIVE, atmosphere=ATM,
                                     fill_constant=8.0, check=False)
    t_fill, _ = timed(lambda: optimize_trajectory(p, "q0", dive_angle=DIVE, atmosphere=ATM,
                                                  fill_constant=8.0, check=False), repeat)
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in p.raw.items()}
    data["parachute"]["shock_factor"] = "computed"
    pc = problem_from_dict(data)
    comp_first = optimize_trajectory(pc, "q0", dive_angle=DIVE, atmosphere=ATM, check=False)
    t_comp, _ = timed(lambda: optimize_trajectory(pc, "q0", dive_angle=DIVE, atmosphere=ATM,
                                                  check=False), repeat)
    tuned = optimize_trajectory(p, "q0", dive_angle=DIVE, atmosphere=ATM, final_canopy=False,
                                check=False)
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in p.raw.items()}
    data["deployment"]["altitude"] = 15000.0
    data["design"] = {"drag_areas": tuned.drag_areas, "cutter_times": tuned.cutter_times}
    pf = problem_from_dict(data)
    infeasible = optimize_trajectory(pf, "q0", "q0", dive_angle=DIVE, atmosphere=ATM,
                                     final_canopy=False, check=False)
    t_inf, _ = timed(lambda: optimize_trajectory(pf, "q0", "q0", dive_angle=DIVE,
                                                 atmosphere=ATM, final_canopy=False,
                                                 check=False), repeat)
    fatrop = fatrop_takes_it()

    lines = [
        f"Run {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M UTC}.", "",
        "Problem: problems/rpv_class1.toml, objective q0, 3 stages with the existing 100 ft^2 "
        f"canopy, dive angle {DIVE:g} deg, {ATM} atmosphere, step drag.", "",
        "| what | median | best | result |", "|---|---|---|---|",
        f"| `optimize_trajectory`, first call (builds the solver) | {first_call * 1e3:.0f} ms "
        f"| | q0 = {first.q0:.3f} psf |",
        f"| `optimize_trajectory`, solver built: the whole call (target <= 200 ms) | "
        f"{whole * 1e3:.1f} ms | {whole_best * 1e3:.1f} ms | re-flight agreement "
        f"{first.verification['agreement']:.1e} |",
        f"| of which IPOPT's solve | {ipopt * 1e3:.1f} ms | | {first.iterations} iterations |",
        f"| closed-form `optimize(..., 'q0')` (vertical, constant density: another question) | "
        f"{cf * 1e3:.2f} ms | {cf_best * 1e3:.2f} ms | |",
        f"| SLSQP + solve_ivp (LSODA) by hand, same hardware variables and start | "
        f"{t_slsqp * 1e3:.0f} ms (one run) | | q0 = {q_slsqp:.3f} psf, {res.message}, "
        f"{res.nit} iterations, {flights} flights |",
        f"| 10-altitude envelope ({altitudes[0]:,.0f}-{altitudes[-1]:,.0f} ft, closed-form "
        f"curves included; target <= 5 s), trajectory points in this process | "
        f"{t_env[1]:.2f} s (one run) | | {ok[1]} of 10 points optimal |",
        f"| the same, trajectory points over 2 worker processes | {t_env[2]:.2f} s (one run) | "
        f"| {ok[2]} of 10 points optimal |",
        f"| `optimize_trajectory` with the fill model, `fill_constant=8` (solver built) | "
        f"{t_fill * 1e3:.1f} ms | | q0 = {fill_first.q0:.3f} psf, {fill_first.status} |",
        f"| `optimize_trajectory` with computed loads (`[inflation]` defaults, solver built) | "
        f"{t_comp * 1e3:.1f} ms | | q0 = {comp_first.q0:.3f} psf, {comp_first.status} |",
        f"| fixed hardware that cannot meet the limits (tuned at 10,000 ft, flown from "
        f"15,000 ft) | {t_inf * 1e3:.1f} ms | | {infeasible.status}, {infeasible.iterations} "
        f"iterations |", "",
        f"FATROP: {fatrop}", "",
        f"SLSQP / whole trajectory call: {t_slsqp / whole:.0f}x (within this run). The "
        f"trajectory call / the closed-form optimizer: {whole / cf:.0f}x.", ""]
    results.write(lines)


if __name__ == "__main__":
    main()
