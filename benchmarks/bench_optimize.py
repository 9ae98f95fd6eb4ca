"""Benchmark: recopt.optimizer's default path (solver=None: FATROP where it applies, else
IPOPT), its reused IPOPT and FATROP solvers, a fresh casadi.Opti per solve and scipy
SLSQP with finite-difference gradients, on the same closed form and the same
constraints, measured in one run; the summary says per case which of the issue's
targets (median solve <= 2 ms for N <= 10, >= 10x SLSQP) the default path meets.

Run:  .venv/bin/python benchmarks/bench_optimize.py [--repeat 30] [--quick]
Writes benchmarks/results/optimize.md and prints the table. Not a test: no pass/fail.

Cases (all feasible, so every method answers the same question):
  low_g N = 4..10 (Sec. IV.B physics without its ALT_F, which no design meets; N = 2, 3
  cannot reach q_F at all, Eq. 20), rpv_class1 N = 3 at q0 = 360 psf (the file's 748 psf
  is infeasible: Sec. IV.A backs q0 off; 360 psf is inside the envelope found by
  `recopt optimize --objective q0`), crew_escape N = 2 (payload drag, DAR-limited canopy);
  objectives altitude and time.

Every method starts from the optimizer's own initial guess (the equal-alpha baseline)
with alpha as the variables in [0, ALPHA_MAX]. The recopt solver uses w = -ln(1 - alpha)
internally; Opti and SLSQP use alpha directly.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(HERE))

from _machine import LIBRARIES, Results  # noqa: E402

from recopt.core import staging  # noqa: E402
from recopt.problem import load_problem  # noqa: E402


def cases():
    low_g = load_problem(ROOT / "problems" / "low_g.toml").with_values(final_altitude=None)
    out = [(f"low_g N={n}", low_g, n) for n in range(4, 11)]
    rpv = load_problem(ROOT / "problems" / "rpv_class1.toml").with_values(deployment_q=360.0)
    out.append(("rpv_class1 N=3 q0=360", rpv, 3))
    crew = load_problem(ROOT / "problems" / "crew_escape.toml")
    out.append(("crew_escape N=2", crew, 2))
    return out


# ---------------------------------------------------------------------------
# The same closed form and constraints for Opti (CasADi MX) and SLSQP (floats)
# ---------------------------------------------------------------------------


def closed_form(problem, alphas, n, canopy):
    p = problem
    areas = None
    if canopy is not None:
        areas = [None] * (n - 1) + [canopy]
    return staging.stage_sequence(p.deployment_q, alphas, p.weight, p.design_limit_load,
                                  p.shock_factors(n), p.density, p.gravity, p.payload_drag_area,
                                  areas)


def constraints(problem, seq, n, spp, canopy):
    """Scaled constraints g <= 0 (the optimizer's list: q_F, canopy load, area growth and
    DAR within each parachute stage, cutter delay, t_N, z_N limits)."""
    p = problem
    g = [seq.q_disreef[-1] / p.final_q - 1.0]
    if canopy is not None:
        g.append(seq.load[-1] / p.design_limit_load - 1.0)
        g.append(seq.q_terminal[-1] / seq.q_start[-1] - 1.0)
    start = 0
    for count in spp:
        ks = list(range(start, start + count))
        a = seq.drag_area
        for i, j in zip(ks[:-1], ks[1:]):
            g.append(1.0 - a[j] / a[i])
        if count > 1 and p.min_drag_area_ratio is not None:
            g.append(p.min_drag_area_ratio - a[ks[0]] / a[ks[-1]])
        if count > 1 and p.max_cutter_time is not None:
            t0 = seq.t[ks[0] - 1] if ks[0] > 0 else 0.0
            g.append((seq.t[ks[-2]] - t0) / p.max_cutter_time - 1.0)
        start += count
    if p.max_time is not None:
        g.append(seq.t[-1] / p.max_time - 1.0)
    zlims = [v for v in (p.max_altitude_loss, None if p.final_altitude is None
                         else p.deployment_altitude - p.final_altitude) if v is not None]
    if zlims:
        g.append(seq.z[-1] / min(zlims) - 1.0)
    return g


def objective_of(seq, objective):
    return seq.z[-1] if objective == "altitude" else seq.t[-1]


def solve_opti(problem, n, objective, spp, canopy, a0, scale, alpha_max):
    """Build a casadi.Opti from scratch and solve it (the cost of not reusing a solver)."""
    import casadi as ca

    opti = ca.Opti()
    a = opti.variable(n)
    alphas = [a[i] for i in range(n)]
    seq = closed_form(problem, alphas, n, canopy)
    opti.minimize(objective_of(seq, objective) / scale)
    for gi in constraints(problem, seq, n, spp, canopy):
        if isinstance(gi, ca.MX) and not gi.is_constant():
            opti.subject_to(gi <= 0)
        elif float(gi) > 1e-9:  # a constraint of the data alone (e.g. DAR of q0 and canopy)
            return math.nan, False
    opti.subject_to(opti.bounded(0.0, a, alpha_max))
    opti.set_initial(a, a0)
    opti.solver("ipopt", {"print_time": False},
                {"print_level": 0, "sb": "yes", "tol": 1e-8, "max_iter": 200})
    try:
        sol = opti.solve()
    except RuntimeError:
        return math.nan, False
    x = [float(v) for v in np.atleast_1d(sol.value(a))]
    return float(objective_of(closed_form(problem, x, n, canopy), objective)), True


def solve_slsqp(problem, n, objective, spp, canopy, a0, scale, alpha_max):
    """scipy SLSQP with 2-point finite-difference gradients on the numpy closed form."""
    from scipy.optimize import minimize

    def f(x):
        return float(objective_of(closed_form(problem, list(x), n, canopy), objective)) / scale

    def g(x):
        seq = closed_form(problem, list(x), n, canopy)
        return -np.array([float(v) for v in constraints(problem, seq, n, spp, canopy)])

    with np.errstate(all="ignore"):
        res = minimize(f, np.asarray(a0, dtype=float), method="SLSQP",
                       bounds=[(0.0, alpha_max)] * n, constraints=[{"type": "ineq", "fun": g}],
                       options={"ftol": 1e-10, "maxiter": 500})
    ok = bool(res.success) and bool((g(res.x) >= -1e-6).all())
    return f(res.x) * scale, ok


def global_checks(problem, n, objective, spp, value):
    """Time and agreement of the two independent global methods, where they apply."""
    from recopt.globalcheck import convex, dp_optimum

    out = {}
    t0 = time.perf_counter()
    dp = dp_optimum(problem, n, objective, stages_per_parachute=spp)
    out["dp_time"] = time.perf_counter() - t0
    out["dp_agree"] = abs(dp.value - value) / abs(value) if dp.success else math.nan
    out["dp_gap"] = dp.gap / abs(value) if dp.success else math.nan
    out["dp_note"] = "" if dp.success else dp.message.split(":")[0]
    t0 = time.perf_counter()
    cv = convex.convex_optimum(problem, n, objective, stages_per_parachute=spp)
    out["cvx_time"] = time.perf_counter() - t0
    out["cvx_agree"] = abs(cv.value - value) / abs(value) if cv.success else math.nan
    out["cvx_note"] = "" if cv.success else cv.status
    return out


# ---------------------------------------------------------------------------


def timed(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return times, out


def p90(xs):
    return float(np.percentile(xs, 90))


#: the libraries of this benchmark (shared list plus the convex check's)
BENCH_LIBRARIES = LIBRARIES + (("cvxpy", "cvxpy"), ("clarabel", "Clarabel"))
#: the issue's speed targets: median solve <= 2 ms for N <= 10, >= 10x faster than SLSQP
TARGET_SOLVE = 2e-3
TARGET_RATIO = 10.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=30, help="solves per case for recopt")
    ap.add_argument("--repeat-slow", type=int, default=7, help="solves per case, Opti/SLSQP")
    ap.add_argument("--quick", action="store_true",
                    help="5 solves per case for recopt, 2 for Opti/SLSQP (run_all.py --quick)")
    args = ap.parse_args(argv)
    if args.quick:
        args.repeat, args.repeat_slow = 5, 2

    from recopt import optimizer as opt

    results = Results(__file__, "Optimizer speed", libraries=BENCH_LIBRARIES)
    rows = []
    for label, problem, n in cases():
        for objective in ("altitude", "time"):
            def ours(solver="ipopt", check=False):
                return opt.optimize(problem, objective, stages=n, check=check, diagnose=False,
                                    solver=solver)
            first = ours()  # builds (or fetches) the cached solver
            if not first.success:
                print(f"skip {label} {objective}: {first.status}: {first.message}")
                continue
            wall, last = timed(ours, args.repeat)
            solve = [r.solve_time for r in [ours() for _ in range(args.repeat)]]
            value = last.value
            spp = list(first.design.stages_per_parachute)
            canopy = problem.final_drag_area  # the optimizer's default final_canopy
            a0 = [float(a) for a in first.baseline.stages.alpha]
            scale = float(first.baseline_value) if math.isfinite(first.baseline_value) else 1.0
            fat = {"median": math.nan, "p90": math.nan, "note": ""}
            try:
                ours("fatrop")
                fsolve = [ours("fatrop").solve_time for _ in range(args.repeat)]
                fr = ours("fatrop")
                used = getattr(fr, "solver", "fatrop")
                fat = {"median": statistics.median(fsolve), "p90": p90(fsolve),
                       "note": (("" if fr.success else fr.status)
                                + ("" if used == "fatrop" else f"{used} fallback")),
                       "agree": abs(fr.value - value) / abs(value) if fr.success else math.nan}
            except Exception as exc:  # noqa: BLE001 - report, do not stop the run
                fat["note"] = f"error: {str(exc).splitlines()[-1][:200]}"
            # the default path (solver=None: what `recopt optimize` and batch runs use)
            ours(None)
            d_wall, d_res = timed(lambda: ours(None), args.repeat)
            d_solve = [ours(None).solve_time for _ in range(args.repeat)]
            default = {"median": statistics.median(d_solve), "p90": p90(d_solve),
                       "call": statistics.median(d_wall), "solver": d_res.solver,
                       "agree": (abs(d_res.value - value) / abs(value) if d_res.success
                                 else math.nan)}
            t0 = time.perf_counter()
            checked = ours(None, check=True)
            default["check_time"] = time.perf_counter() - t0 - checked.solve_time
            default["check"] = (checked.check.get("name") or "-", checked.certified,
                                checked.check.get("elapsed", math.nan))
            t_opti, (v_opti, ok_opti) = timed(
                lambda: solve_opti(problem, n, objective, spp, canopy, a0, scale, opt.ALPHA_MAX),
                args.repeat_slow)
            t_sl, (v_sl, ok_sl) = timed(
                lambda: solve_slsqp(problem, n, objective, spp, canopy, a0, scale, opt.ALPHA_MAX),
                args.repeat_slow)
            row = {
                "case": label, "objective": objective, "value": value,
                "iter": first.iterations,
                "solve_med": statistics.median(solve), "solve_p90": p90(solve),
                "call_med": statistics.median(wall), "call_p90": p90(wall),
                "fatrop": fat, "default": default,
                "opti_med": statistics.median(t_opti), "opti_p90": p90(t_opti),
                "opti_agree": abs(v_opti - value) / abs(value) if ok_opti else math.nan,
                "slsqp_med": statistics.median(t_sl), "slsqp_p90": p90(t_sl),
                "slsqp_agree": abs(v_sl - value) / abs(value) if ok_sl else math.nan,
                "slsqp_ok": ok_sl, "opti_ok": ok_opti,
            }
            row["checks"] = global_checks(problem, n, objective, spp, value)
            rows.append(row)
            print(f"{label:24s} {objective:8s} solve {row['solve_med'] * 1e3:7.3f} ms  "
                  f"default ({default['solver']}) {default['median'] * 1e3:7.3f} ms  "
                  f"SLSQP {row['slsqp_med'] * 1e3:8.2f} ms  Opti {row['opti_med'] * 1e3:8.2f} ms",
                  flush=True)
    print()
    results.write(report(rows, args))
    return 0


def _ms(x):
    return "n/a" if not math.isfinite(x) else f"{x * 1e3:.3f}"


def _ratio(a, b):
    return "n/a" if not (math.isfinite(a) and math.isfinite(b)) else f"{a / b:.1f}"


def _rel(x):
    return "fail" if not math.isfinite(x) else f"{x:.1e}"


def _yes(ok):
    return "yes" if ok else "**no**"


def report(rows, args) -> list:
    lines = [f"Measured in one run on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
             f"{args.repeat} solves per case for recopt, {args.repeat_slow} for Opti and SLSQP.",
             "",
             "* **default**: `optimize(..., solver=None)`, the path `recopt optimize` and batch "
             "runs take (the compiled interior point, `recopt.optimizer.compiled`, where the "
             "convex program has linear rows only; else FATROP where it applies, else IPOPT; "
             "the solver used in brackets).",
             "* **solve**: the reused IPOPT `nlpsol` call of `recopt.optimizer` (one cached solver "
             "per problem structure, data as parameters; `OptimizationResult.solve_time`).",
             "* **call**: the whole `optimize(..., check=False, diagnose=False)` call (baseline "
             "design, solve, closed-form re-evaluation of every constraint).",
             "* **fatrop**: the same cached structure with `solver=\"fatrop\"`.",
             "* **Opti**: a fresh `casadi.Opti` built and solved per call (IPOPT, same closed "
             "form via `recopt.core.staging` on MX, same constraints, same start).",
             "* **SLSQP**: `scipy.optimize.minimize(method=\"SLSQP\")`, 2-point finite-"
             "difference gradients, numpy closed form, same constraints and start.",
             "* **agree**: |value - recopt IPOPT value| / recopt IPOPT value (\"fail\": no "
             "converged feasible answer).",
             "",
             "| case | objective | iters | default med [ms] | SLSQP / default "
             "| solve med / p90 [ms] | call med [ms] | fatrop med [ms] "
             "| Opti med / p90 [ms] | SLSQP med / p90 [ms] | SLSQP / solve | SLSQP / call "
             "| SLSQP / fatrop | Opti / solve | agree fatrop | agree Opti | agree SLSQP |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    errors = set()
    for r in rows:
        fat, dft = r["fatrop"], r["default"]
        if math.isfinite(fat["median"]):
            fat_txt = _ms(fat["median"]) + (f" ({fat['note']})" if fat["note"] else "")
        else:
            fat_txt = "error" if fat["note"].startswith("error") else (fat["note"] or "n/a")
            if fat["note"].startswith("error"):
                errors.add(fat["note"])
        lines.append(
            f"| {r['case']} | {r['objective']} | {r['iter']} | {_ms(dft['median'])} "
            f"({dft['solver']}) | {_ratio(r['slsqp_med'], dft['median'])} | "
            f"{_ms(r['solve_med'])} / "
            f"{_ms(r['solve_p90'])} | {_ms(r['call_med'])} | {fat_txt} | {_ms(r['opti_med'])} / "
            f"{_ms(r['opti_p90'])} | {_ms(r['slsqp_med'])} / {_ms(r['slsqp_p90'])} | "
            f"{r['slsqp_med'] / r['solve_med']:.1f} | {r['slsqp_med'] / r['call_med']:.1f} | "
            f"{_ratio(r['slsqp_med'], fat['median'])} | "
            f"{r['opti_med'] / r['solve_med']:.1f} | {_rel(fat.get('agree', math.nan))} | "
            f"{_rel(r['opti_agree'])} | {_rel(r['slsqp_agree'])} |")
    lines += ["", "## The default path against the targets", "",
              f"Targets of the issue: median solve <= {TARGET_SOLVE * 1e3:g} ms for N <= 10, "
              f"and >= {TARGET_RATIO:g}x faster than SLSQP on the same problem (same run). "
              "Judged per case on the default path's solve (the solver call); the whole "
              "`optimize()` call, which adds the baseline design and the closed-form "
              "re-evaluation, is shown beside it.", "",
              "| case | objective | solver | solve med / p90 [ms] | call med [ms] "
              "| SLSQP med [ms] | SLSQP / solve | SLSQP / call | solve <= 2 ms | >= 10x SLSQP "
              "| agree |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        d = r["default"]
        lines.append(
            f"| {r['case']} | {r['objective']} | {d['solver']} | {_ms(d['median'])} / "
            f"{_ms(d['p90'])} | {_ms(d['call'])} | {_ms(r['slsqp_med'])} | "
            f"{_ratio(r['slsqp_med'], d['median'])} | {_ratio(r['slsqp_med'], d['call'])} | "
            f"{_yes(d['median'] <= TARGET_SOLVE)} | "
            f"{_yes(r['slsqp_med'] / d['median'] >= TARGET_RATIO)} | {_rel(d['agree'])} |")
    lines += ["", "## Global checks (one run each)", "",
              "DP: `recopt.globalcheck.dp_optimum` (3000 ln q nodes, with its SLSQP polish); "
              "convex: `recopt.globalcheck.convex.convex_optimum` (cvxpy + Clarabel, "
              "exponential cone; the first call includes cvxpy's import; load-limited stages "
              "without payload drag or canopy). **optimize check**: what "
              "`optimize(..., check=True)` (the CLI "
              "default) ran on the default path: the certifying method (convex, dp; "
              "multistart is evidence, not a certificate), certified, its time (the first "
              "convex check includes cvxpy's import).", "",
              "| case | objective | DP [ms] | DP agree | DP bracket / value | convex [ms] "
              "| convex agree | optimize check | certified | check [ms] |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        c = r["checks"]
        name, cert, elapsed = r["default"]["check"]
        dp_a = _rel(c["dp_agree"]) if math.isfinite(c["dp_agree"]) else c["dp_note"][:40]
        cv_a = _rel(c["cvx_agree"]) if math.isfinite(c["cvx_agree"]) else c["cvx_note"]
        lines.append(f"| {r['case']} | {r['objective']} | {c['dp_time'] * 1e3:.0f} | {dp_a} | "
                     f"{_rel(c['dp_gap'])} | {c['cvx_time'] * 1e3:.0f} | {cv_a} | {name} | "
                     f"{cert} | {elapsed * 1e3:.0f} |")
    if rows:
        small = [r for r in rows]
        solve_all = statistics.median([r["solve_med"] for r in small])
        worst = max(r["solve_med"] for r in small)
        ratio_s = statistics.median([r["slsqp_med"] / r["solve_med"] for r in small])
        ratio_c = statistics.median([r["slsqp_med"] / r["call_med"] for r in small])
        ratio_min = min(r["slsqp_med"] / r["solve_med"] for r in small)
        ratio_o = statistics.median([r["opti_med"] / r["solve_med"] for r in small])
        fats = [r for r in small if math.isfinite(r["fatrop"]["median"])
                and "fallback" not in r["fatrop"]["note"]]
        fat_lines = []
        if fats:
            fat_med = statistics.median([r["fatrop"]["median"] for r in fats])
            fat_worst = max(r["fatrop"]["median"] for r in fats)
            fat_ratio = [r["slsqp_med"] / r["fatrop"]["median"] for r in fats]
            fat_lines = [f"* fatrop (same cached structure): median solve {fat_med * 1e3:.3f} ms, "
                         f"slowest case {fat_worst * 1e3:.3f} ms; SLSQP / fatrop median "
                         f"{statistics.median(fat_ratio):.1f}x, smallest {min(fat_ratio):.1f}x; "
                         f"{len(fats)} of {len(small)} cases (the others: the optimizer fell "
                         "back to IPOPT, see the column)."]
        dft = [r["default"] for r in small]
        d_ratio = [r["slsqp_med"] / r["default"]["median"] for r in small]
        fast = [f"{r['case']} {r['objective']}" for r in small
                if r["default"]["median"] <= TARGET_SOLVE]
        ten = [f"{r['case']} {r['objective']}" for r in small
               if r["slsqp_med"] / r["default"]["median"] >= TARGET_RATIO]
        missed_ten = [f"{r['case']} {r['objective']} "
                      f"({r['slsqp_med'] / r['default']['median']:.1f}x; SLSQP "
                      f"{r['slsqp_med'] * 1e3:.2f} ms)"
                      for r in small if r["slsqp_med"] / r["default"]["median"] < TARGET_RATIO]
        missed_fast = [f"{r['case']} {r['objective']} ({r['default']['median'] * 1e3:.3f} ms)"
                       for r in small if r["default"]["median"] > TARGET_SOLVE]
        solvers = sorted({d["solver"] for d in dft})
        lines += ["", "## Summary", "",
                  f"* **default path** (solver=None; used {', '.join(solvers)}): median solve "
                  f"{statistics.median([d['median'] for d in dft]) * 1e3:.3f} ms, slowest case "
                  f"{max(d['median'] for d in dft) * 1e3:.3f} ms; SLSQP / default median "
                  f"{statistics.median(d_ratio):.1f}x, smallest {min(d_ratio):.1f}x.",
                  f"* target solve <= {TARGET_SOLVE * 1e3:g} ms (N <= 10): met by the default path "
                  f"in {len(fast)} of {len(small)} cases"
                  + (f"; missed: {', '.join(missed_fast)}." if missed_fast else " (all)."),
                  f"* target >= {TARGET_RATIO:g}x SLSQP: met by the default path in {len(ten)} of "
                  f"{len(small)} cases"
                  + (f"; missed: {', '.join(missed_ten)}." if missed_ten else " (all)."),
                  f"* the whole default `optimize()` call (baseline design and closed-form "
                  f"re-evaluation included): median "
                  f"{statistics.median([d['call'] for d in dft]) * 1e3:.3f} ms, <= "
                  f"{TARGET_SOLVE * 1e3:g} ms in "
                  f"{sum(d['call'] <= TARGET_SOLVE for d in dft)} of {len(small)} cases, >= "
                  f"{TARGET_RATIO:g}x SLSQP in "
                  f"{sum(r['slsqp_med'] / r['default']['call'] >= TARGET_RATIO for r in small)}"
                  f" of {len(small)}.",
                  f"* IPOPT (`solver=\"ipopt\"`): median over cases of the median reused-solver "
                  f"solve {solve_all * 1e3:.3f} ms; slowest case {worst * 1e3:.3f} ms.",
                  f"* SLSQP / reused IPOPT solve: median {ratio_s:.1f}x, smallest {ratio_min:.1f}x"
                  f"; SLSQP / whole optimize() call (IPOPT): median {ratio_c:.1f}x.",
                  f"* fresh Opti per solve / reused solve: median {ratio_o:.1f}x.",
                  ] + fat_lines + (["* fatrop errors: " + "; ".join(sorted(errors))]
                                   if errors else [])
    return lines


if __name__ == "__main__":
    sys.exit(main())
