"""Benchmark: the whole ``recopt.optimize()`` call against a fair peer, whole call against
whole call, interleaved.

The fair peer is scipy's SLSQP given exact gradients and Jacobians: one CasADi Function
of the alphas (objective, its gradient, the constraints and their Jacobian, from the
same closed form ``recopt.core.staging.stage_sequence`` and the same scaled constraints as
``bench_optimize.constraints``), built once per case before timing, the way recopt
builds its solver once per structure, and compiled to C by the same means recopt's own
Functions are (:mod:`recopt.util.native`: the system's C compiler, checked against the
virtual machine): **exact SLSQP (C)**, the headline peer. Its call is SLSQP from the same
start (the optimizer's equal-alpha baseline) plus the feasibility check of its answer.
The same peer on CasADi's virtual machine (**exact SLSQP (VM)**) and the
finite-difference SLSQP of ``bench_optimize`` are further peer lines.

recopt lines: ``optimize(check=False)`` and the default ``optimize()`` (certificate
included), both warm (the cached solver and baseline, and their compiled code built and
swapped in: :func:`recopt.util.native.prepare`, then a few calls); where the batch interior point
applies (load-limited stages, no payload drag, no canopy: the low-g cases) also
``optimize_columns`` for the one problem (its whole call: solve, re-check, certificate) and
per design of a batch of ``BATCH`` copies of the case in one call.

Every repetition runs each method once, in a freshly shuffled (seeded) order, so a drift
in the machine's speed touches all of them alike and no method always runs right after
the same one; ratios are of medians in this one run.

Run:  .venv/bin/python benchmarks/bench_fair_peer.py [--repeat 30] [--quick]
      [--cases "low_g N=7,low_g N=8"] [--objectives time]
Writes benchmarks/results/fair_peer.md. Not a test: no pass/fail.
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

from _machine import Results  # noqa: E402
from bench_optimize import cases, closed_form, constraints, objective_of, solve_slsqp  # noqa: E402

#: the issue's targets for the whole default call
TARGET_RATIO = 5.0
TARGET_MEDIAN = 0.5e-3
#: problems per call of the batch line (copies of the case, each solved on its own)
BATCH = 1000


def exact_peer(problem, n, objective, spp, canopy, scale):
    """One CasADi Function alpha -> (f, grad f, g, jac g), built once (not timed)."""
    import casadi as ca

    a = ca.SX.sym("a", n)
    seq = closed_form(problem, [a[i] for i in range(n)], n, canopy)
    f = objective_of(seq, objective) / scale
    g = ca.vertcat(*[ca.SX(gi) if not isinstance(gi, ca.SX) else gi
                     for gi in constraints(problem, seq, n, spp, canopy)])
    return ca.Function("peer", [a], [f, ca.gradient(f, a), -g, -ca.jacobian(g, a)])


def compiled_peer(fun, a0):
    """``fun`` compiled to C (recopt.util.native), checked against the VM at ``a0``; None
    where there is no compiler or the build fails."""
    from recopt.util import native

    handle = native.Compiled(fun)
    if not handle.ready(wait=True):
        return None
    handle.tick([list(map(float, a0))])  # the check that swaps the compiled code in
    return handle.function if handle.state == "native" else None


def solve_exact(fun, n, a0, alpha_max):
    """SLSQP with the exact derivatives of ``fun``: the fair peer's whole call."""
    from scipy.optimize import minimize

    memo = {}

    def at(x):
        key = x.tobytes()
        if key not in memo:
            memo.clear()
            memo[key] = [v.full() for v in fun.call([x])]
        return memo[key]

    res = minimize(lambda x: at(x)[0][0, 0], np.asarray(a0, dtype=float),
                   jac=lambda x: at(x)[1].ravel(), method="SLSQP",
                   bounds=[(0.0, alpha_max)] * n,
                   constraints=[{"type": "ineq", "fun": lambda x: at(x)[2].ravel(),
                                 "jac": lambda x: at(x)[3]}],
                   options={"ftol": 1e-10, "maxiter": 500})
    ok = bool(res.success) and bool((at(res.x)[2] >= -1e-6).all())
    return float(at(res.x)[0][0, 0]), ok


def interleaved(methods, repeat, seed=0):
    """Times of each method, run in turn ``repeat`` times: {name: [seconds]}, last outputs.

    Each repetition runs every method once, in an order shuffled anew (seeded), so that
    no method always runs right after the same one: the batch call's thousand-problem
    arrays leave the caches cold for whatever runs next, and a fixed order put that cost
    on one method in every repetition.
    """
    import random

    times = {name: [] for name in methods}
    out = {}
    order = list(methods)
    rng = random.Random(seed)
    for _ in range(repeat):
        rng.shuffle(order)
        for name in order:
            t0 = time.perf_counter()
            out[name] = methods[name]()
            times[name].append(time.perf_counter() - t0)
    return times, out


def run_case(label, problem, n, objective, repeat, opt):
    def ours(check):
        return opt.optimize(problem, objective, stages=n, check=check, diagnose=False)

    first = ours(True)
    if not first.success:
        print(f"skip {label} {objective}: {first.status}: {first.message}")
        return None
    spp = list(first.design.stages_per_parachute)
    canopy = problem.final_drag_area
    a0 = [float(a) for a in first.baseline.stages.alpha]
    scale = float(first.baseline_value) if math.isfinite(first.baseline_value) else 1.0
    fun = exact_peer(problem, n, objective, spp, canopy, scale)
    fun_c = compiled_peer(fun, a0)
    from recopt.globalcheck import dp_compiled
    from recopt.optimizer import optimize_columns
    from recopt.util import native

    data = dict(final_q=problem.final_q, weight=problem.weight,
                design_limit_load=problem.design_limit_load,
                shock_factor=problem.shock_factors(n), density=problem.density,
                gravity=problem.gravity, min_drag_area_ratio=problem.min_drag_area_ratio)
    single = optimize_columns(objective, spp, q0=problem.deployment_q, **data) \
        if canopy is None and problem.payload_drag_area == 0.0 else None
    batch = single is not None and single.status[0] == "optimal"
    methods = {
        "default": lambda: ours(True),
        "no_check": lambda: ours(False),
        "exact": lambda: solve_exact(fun_c or fun, n, a0, opt.ALPHA_MAX),
        "exact_vm": lambda: solve_exact(fun, n, a0, opt.ALPHA_MAX),
        "fd": lambda: solve_slsqp(problem, n, objective, spp, canopy, a0, scale, opt.ALPHA_MAX),
    }
    if batch:
        q0s = np.full(BATCH, problem.deployment_q)
        methods["interior"] = lambda: optimize_columns(objective, spp,
                                                       q0=problem.deployment_q, **data)
        methods["batch"] = lambda: optimize_columns(objective, spp, q0=q0s, **data)
    for fn in methods.values():  # warm: cached solver, baseline, first-call imports
        fn()
    for _ in range(dp_compiled.BUILD_AFTER):  # a long-running process: the DP's Function built
        ours(True)
    native.prepare(wait=True)  # every Function of this process compiled to C now
    for _ in range(3):  # the calls that check the compiled code and swap it in
        for fn in methods.values():
            fn()
    times, out = interleaved(methods, repeat)
    med = {k: statistics.median(v) for k, v in times.items()}
    if batch:
        med["batch"] /= BATCH  # per design
        ok = out["batch"]
        assert ((ok.status == "optimal") & (ok.certified == 1.0)).all(), "batch answer"
    value = out["default"].value
    peer = {"exact": out["exact"][0] * scale, "fd": out["fd"][0]}  # fd: physical units
    agree = {k: (abs(peer[k] - value) / abs(value) if out[k][1] else math.nan)
             for k in ("exact", "fd")}
    row = {"case": label, "objective": objective, "med": med, "agree": agree,
           "certified": out["default"].certified, "by": out["default"].certified_by,
           "peer_c": fun_c is not None}
    print(f"{label:24s} {objective:8s} default {med['default'] * 1e3:7.3f} ms  no check "
          f"{med['no_check'] * 1e3:7.3f} ms  exact SLSQP {'(C)' if fun_c else '(VM)'} "
          f"{med['exact'] * 1e3:7.3f} ms  (VM) {med['exact_vm'] * 1e3:7.3f} ms  "
          f"FD SLSQP {med['fd'] * 1e3:7.3f} ms  ratio {med['exact'] / med['default']:.2f}",
          flush=True)
    return row


def report(rows, repeat) -> list:
    lines = [f"Measured in one run on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; "
             f"{repeat} interleaved repetitions per case (each method once per repetition), "
             "medians. Whole calls: **default** `optimize()` (certificate included), "
             "**no check** `optimize(check=False)`, **exact SLSQP** (gradients and Jacobian "
             "from one prebuilt CasADi Function, same closed form, constraints and start; "
             "(C): that Function compiled to C by `recopt.util.native`, as recopt's own "
             "are, the ratios' peer; (VM): on CasADi's virtual machine), "
             "**FD SLSQP** (2-point finite differences).", "",
             "| case | objective | default [ms] | no check [ms] | exact SLSQP (C) [ms] "
             "| exact SLSQP (VM) [ms] "
             "| FD SLSQP [ms] | exact / default | exact / no check | FD / default "
             "| certified | agree exact | agree FD | interior, one problem [ms] "
             "| exact / interior | interior, per design of a batch [ms] | exact / batch |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        m = r["med"]
        lines.append(
            f"| {r['case']} | {r['objective']} | {m['default'] * 1e3:.3f} | "
            f"{m['no_check'] * 1e3:.3f} | {m['exact'] * 1e3:.3f}{'' if r['peer_c'] else ' (VM)'} | "
            f"{m['exact_vm'] * 1e3:.3f} | {m['fd'] * 1e3:.3f} | "
            f"{m['exact'] / m['default']:.2f} | {m['exact'] / m['no_check']:.2f} | "
            f"{m['fd'] / m['default']:.2f} | {r['certified']} ({r['by'] or '-'}) | "
            f"{r['agree']['exact']:.1e} | {r['agree']['fd']:.1e} | "
            + (f"{m['interior'] * 1e3:.3f} | {m['exact'] / m['interior']:.2f} | "
               f"{m['batch'] * 1e3:.4f} | {m['exact'] / m['batch']:.0f} |"
               if "batch" in m else "- | - | - | - |"))
    if rows:
        ratio = [r["med"]["exact"] / r["med"]["default"] for r in rows]
        met = [r for r in rows if r["med"]["exact"] / r["med"]["default"] >= TARGET_RATIO]
        small = [r for r in rows if int(r["case"].split("N=")[1].split()[0]) <= 6]
        fast = [r for r in small if r["med"]["default"] <= TARGET_MEDIAN]
        lines += ["", "## Summary", "",
                  f"* exact SLSQP / default call: median {statistics.median(ratio):.2f}x, "
                  f"smallest {min(ratio):.2f}x; >= {TARGET_RATIO:g}x in {len(met)} of "
                  f"{len(rows)} cases.",
                  f"* default call <= {TARGET_MEDIAN * 1e3:g} ms for N <= 6: {len(fast)} of "
                  f"{len(small)} cases."]
        inner = [r for r in rows if "batch" in r["med"]]
        if inner:
            per = [r["med"]["exact"] / r["med"]["batch"] for r in inner]
            one = [r["med"]["exact"] / r["med"]["interior"] for r in inner]
            lines += [f"* batch interior point (`optimize_columns`, {BATCH} problems per call), "
                      f"exact SLSQP per call / batch per design: {min(per):.0f}x to "
                      f"{max(per):.0f}x over {len(inner)} cases; for one problem "
                      f"(`optimize_columns` whole call) {min(one):.2f}x to {max(one):.2f}x."]
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=30, help="interleaved repetitions per case")
    ap.add_argument("--quick", action="store_true", help="5 repetitions (run_all.py --quick)")
    ap.add_argument("--cases", default=None,
                    help="only these cases: a comma list of labels (e.g. 'low_g N=7,low_g "
                         "N=8'); default every case")
    ap.add_argument("--objectives", default="altitude,time",
                    help="comma list of objectives (default altitude,time)")
    args = ap.parse_args(argv)
    repeat = 5 if args.quick else args.repeat

    from recopt import optimizer as opt

    results = Results(__file__, "The whole optimize() call against a fair peer")
    rows = []
    wanted = None if args.cases is None else {c.strip() for c in args.cases.split(",")}
    for label, problem, n in cases():
        if wanted is not None and label not in wanted:
            continue
        for objective in args.objectives.split(","):
            row = run_case(label, problem, n, objective, repeat, opt)
            if row is not None:
                rows.append(row)
    print()
    results.write(report(rows, repeat))
    return 0


if __name__ == "__main__":
    sys.exit(main())
